"""Blackboard values that several leaves read, with their defaults before anyone wrote them."""

from __future__ import annotations

import numpy as np
import py_trees

from behaviours import keys


def robot_trail(bb: py_trees.blackboard.Client) -> np.ndarray | None:
    """ROBOT_PATH as (N, 2) [m], map frame, or None before the first pose (`bb` must have
    read access to it)."""
    if bb.exists(keys.ROBOT_PATH):
        return np.asarray(bb.get(keys.ROBOT_PATH), dtype=np.float64).reshape(-1, 2)
    return None


def squeezing(bb: py_trees.blackboard.Client) -> bool:
    """EXPLORE_SQUEEZE: whether the goal is reachable only along the robot's trail (False
    before the first selection)."""
    return bool(bb.get(keys.EXPLORE_SQUEEZE)) if bb.exists(keys.EXPLORE_SQUEEZE) else False
