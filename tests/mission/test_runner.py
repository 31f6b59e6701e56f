"""The runner's loop: how it ends and what it measures."""

from __future__ import annotations

import time
from collections.abc import Callable

import py_trees
from py_trees.common import Status

from mission.runner import run_tree


def _tree_done_after(ticks: int) -> py_trees.trees.BehaviourTree:
    queue = [Status.RUNNING] * (ticks - 1) + [Status.SUCCESS]
    root = py_trees.behaviours.StatusQueue(name="mission", queue=queue, eventually=Status.SUCCESS)
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup()
    return tree


def _backend(work: Callable[[], None]) -> tuple[Callable[[float], None], Callable[[], float]]:
    clock = [0.0]

    def step(dt_s: float) -> None:
        work()
        clock[0] += dt_s

    return step, lambda: clock[0]


def _busy(seconds: float) -> Callable[[], None]:
    def work() -> None:
        end = time.process_time() + seconds
        while time.process_time() < end:
            pass

    return work


def test_the_outcome_counts_the_cpu_time_apart_from_the_wall_time() -> None:
    py_trees.blackboard.Blackboard.clear()
    step, now = _backend(_busy(0.03))
    busy = run_tree(_tree_done_after(4), step, now, 0.2, 100.0)
    assert busy.termination_reason == "no_frontiers" and busy.ticks == 4
    assert busy.cpu_time_s >= 0.09  # three steps of 30 ms of work
    step, now = _backend(lambda: time.sleep(0.03))
    idle = run_tree(_tree_done_after(4), step, now, 0.2, 100.0)
    assert idle.wall_time_s >= 0.09 and idle.cpu_time_s < 0.5 * idle.wall_time_s
