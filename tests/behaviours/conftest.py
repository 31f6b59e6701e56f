"""Behaviour tests start from an empty blackboard."""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
import pytest


@pytest.fixture(autouse=True)
def clear_blackboard() -> Iterator[None]:
    py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=100)
    yield
    py_trees.blackboard.Blackboard.clear()
    py_trees.blackboard.Blackboard.disable_activity_stream()
