"""Ticking the mission tree on a backend until the mission ends, with stage timing.

The runner owns the loop: tick the tree, then let the backend advance (simulated time in the
simulator), until the tree succeeds, the time limit passes, or an error ends it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import py_trees
from py_trees.common import Status

from behaviours import keys

TERMINATION_REASONS = ("no_frontiers", "all_blacklisted", "time_limit", "error")

STAGES = {
    "Select frontier": "select_frontier",
    "Plan A* path": "plan_path",
    "Drive": "drive",
    "Capture 8 views": "capture",
    "Segment rooms": "segment",
    "Stitch": "stitch",
    "Classify": "classify",
    "Annotate map": "annotate",
    "Record place": "record",
}
"""Leaf name → stage name in the report."""


class StageTimer(py_trees.visitors.VisitorBase):
    """Wall-clock seconds each named leaf spends per execution (initialise to completion).

    The tree's tick is a generator that yields each node after it ticked, children before
    parents, so the time between two yields is the yielded leaf's own work.
    """

    def __init__(self) -> None:
        super().__init__(full=False)
        self.durations: dict[str, list[float]] = {name: [] for name in STAGES.values()}
        self._open: dict[str, float] = {}
        self._last = time.perf_counter()

    def initialise(self) -> None:
        self._last = time.perf_counter()

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        now = time.perf_counter()
        spent, self._last = now - self._last, now
        stage = STAGES.get(behaviour.name)
        if stage is None or behaviour.children:
            return
        self._open[stage] = self._open.get(stage, 0.0) + spent
        if behaviour.status in (Status.SUCCESS, Status.FAILURE):
            self.durations[stage].append(self._open.pop(stage))


@dataclass
class RunOutcome:
    """How a run ended. wall_time_s [s]: the loop's wall-clock time; cpu_time_s [s]: the CPU
    time the process spent meanwhile, all its threads together (on a shared machine the
    wall time follows the machine's load, the CPU time much less)."""

    termination_reason: str
    sim_time_s: float
    wall_time_s: float
    cpu_time_s: float
    ticks: int
    error: str = ""
    stage_seconds: dict[str, list[float]] = field(default_factory=dict)


def run_tree(
    tree: py_trees.trees.BehaviourTree,
    step: Callable[[float], None],
    now_s: Callable[[], float],
    dt_s: float,
    max_sim_time_s: float,
    on_tick: Callable[[py_trees.trees.BehaviourTree], None] | None = None,
) -> RunOutcome:
    """Tick `tree` and `step(dt_s)` the backend until the mission ends.

    The tree must be set up. Ends with the tree's MISSION_TERMINATION when the root
    succeeds, "time_limit" when the backend clock passes `max_sim_time_s`, and "error" (with
    the message) when a tick raises; KeyboardInterrupt propagates after nothing is lost
    (the recorder has already written every finished place).
    """
    timer = StageTimer()
    tree.visitors.append(timer)
    bb = py_trees.blackboard.Client(name="runner")
    bb.register_key(key=keys.MISSION_TERMINATION, access=py_trees.common.Access.READ)
    started, started_cpu = time.perf_counter(), time.process_time()
    ticks = 0
    reason, error = "time_limit", ""
    try:
        while now_s() < max_sim_time_s:
            tree.tick()
            ticks += 1
            if on_tick is not None:
                on_tick(tree)
            if tree.root.status == Status.SUCCESS:
                reason = (
                    bb.get(keys.MISSION_TERMINATION)
                    if bb.exists(keys.MISSION_TERMINATION)
                    else "no_frontiers"
                )
                break
            if tree.root.status == Status.FAILURE:
                tip = tree.root.tip()
                reason = "error"
                error = f"the mission tree failed: {tip.feedback_message if tip else ''}"
                break
            step(dt_s)
    except (ValueError, RuntimeError, OSError) as err:
        reason, error = "error", f"{type(err).__name__}: {err}"
    finally:
        tree.visitors.remove(timer)
    return RunOutcome(
        termination_reason=reason,
        sim_time_s=now_s(),
        wall_time_s=time.perf_counter() - started,
        cpu_time_s=time.process_time() - started_cpu,
        ticks=ticks,
        error=error,
        stage_seconds=timer.durations,
    )
