"""Running a mission on the embedded simulator: world, backend, classifier, tree, outputs,
progress, report. The command line (`run`) is a thin shell over `run_sim_mission`."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import py_trees

from behaviours import keys
from behaviours.early_views import EarlyViewClassifier
from behaviours.ports import RobotPorts
from mission.backends.sim.backend import SimBackend
from mission.backends.sim.worldspec import load_world
from mission.outputs import MissionOutputs, mission_log, write_json_atomic
from mission.recording import BAG_DIR, Recorders, maybe_record, mission_info
from mission.report import CoverageTrace, build_report
from mission.resume import blackboard_values, load_state, save_state
from mission.runner import run_tree
from perception.classifier.classifier import PlaceClassifier
from trees.exploration import TreeParams, create_exploration_tree
from trees.render import render_text


@dataclass(frozen=True)
class SimMission:
    """What to run: a world spec and seed, the model, the tree's parameters and the limits."""

    world: str = "default"
    seed: int = 0
    model: Path | None = None
    params: TreeParams = TreeParams()
    dt_s: float = 0.2
    """Tree tick period [s] of simulated time: 5 Hz, sensing on every tick (6 cm at 0.3 m/s)."""
    max_sim_time_s: float = 7200.0
    """Limit [s] of simulated time: two hours, as office_a (about 50 m × 30 m) needs 5100 s."""
    coverage_every_s: float = 5.0
    runtime: str = "onnx"


def run_sim_mission(
    mission: SimMission,
    out_dir: Path,
    progress: TextIO | None = sys.stderr,
    resume: bool = False,
    record: bool = False,
    on_start: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Explore `mission.world` and write every output into `out_dir`; returns the report.

    With `resume`, continue the mission whose state the last finished place left in
    `out_dir` (maps, places, robot, time), as if it had never stopped. With `record`, the
    mission is also written as a rosbag2 folder `out_dir/bag` (mission.recording).
    `on_start` is called once the world, the model and any saved state have loaded, before
    anything is written: a mission refused for its input leaves `out_dir` as it was."""
    from perception.classifier.shipped_model import shipped_model_path

    world = load_world(mission.world, mission.seed)
    classifier = PlaceClassifier(mission.model or shipped_model_path(), runtime=mission.runtime)
    state = load_state(out_dir, mission.params.occupancy) if resume else None
    if on_start is not None:
        on_start()
    out_dir.mkdir(parents=True, exist_ok=True)
    log = mission_log(out_dir, "mission")
    trace = CoverageTrace()
    if state is not None:
        trace.times_s, trace.coverage = list(state.trace_times_s), list(state.trace_coverage)
        trace.path_m = list(state.trace_path_m)
    root = create_exploration_tree(mission.params)
    (out_dir / "tree.dot").write_text(render_text(root, "dot"))
    tree = py_trees.trees.BehaviourTree(root)
    bb = py_trees.blackboard.Client(name="mission")
    watched = (keys.MAP_OCCUPANCY, keys.MAP_SEMANTIC, keys.PLACE_COUNT, keys.EXPLORE_BLACKLIST)
    for key in (*watched, keys.EXPLORE_FAILURE, keys.EXPLORE_GOAL, keys.EXPLORE_SQUEEZE):
        bb.register_key(key=key, access=py_trees.common.Access.READ)
    log.info(
        "mission on %s (seed %d), strategy %s",
        world.name,
        mission.seed,
        mission.params.exploration.strategy,
    )
    bag_dir = out_dir / BAG_DIR if record else None
    info = mission_info(mission.params, mission.world, mission.seed, mission.dt_s)
    with (
        SimBackend(world) as backend,
        maybe_record(bag_dir, info) as bag,
        closing(EarlyViewClassifier(classifier)) as early,
    ):

        def checkpoint(blackboard: dict[str, Any]) -> Callable[[], None]:
            """The robot's state now, saved with `blackboard` when the writer gets to it."""
            return functools.partial(
                save_state,
                out_dir,
                blackboard,
                pose=backend.pose_map(),
                time_s=backend.now_s() + mission.dt_s,  # the runner steps once more first
                path_length_m=backend.robot.path_length_m,
                collisions=backend.robot.collision_count,
                trace=(list(trace.times_s), list(trace.coverage), list(trace.path_m)),
            )

        outputs = MissionOutputs(
            out_dir, log, checkpoint, places_before=state.places if state is not None else 0
        )
        if state is not None:
            backend.teleport(state.pose)
            backend.robot.time_s = state.time_s
            backend.robot.path_length_m = state.path_length_m
            backend.robot.collision_count = state.collisions
            writer = py_trees.blackboard.Client(name="resume")
            for key, value in blackboard_values(state, mission.params.semantic_map).items():
                writer.register_key(key=key, access=py_trees.common.Access.WRITE)
                writer.set(key, value)
            log.info("resumed after place %d at t = %.1f s", state.places - 1, state.time_s)
        recorders = Recorders(outputs, bag)
        tree.setup(
            robot=RobotPorts(backend, backend, backend, backend),
            classifier=early,
            view_listener=early,
            recorder=recorders,
        )
        progress_state = {"next_coverage": backend.now_s(), "places": outputs.place_count}
        blacklisted: list[Any] = []
        squeezed: list[Any] = [None]  # the last goal chosen only along the trail

        def on_tick(t: py_trees.trees.BehaviourTree) -> None:
            now = backend.now_s()
            if bag is not None:
                bag.on_tick(py_trees.blackboard.Blackboard.storage, now)
            if bb.exists(keys.MAP_OCCUPANCY) and now >= progress_state["next_coverage"]:
                cov = trace.add(now, bb.get(keys.MAP_OCCUPANCY), world, backend.robot.path_length_m)
                progress_state["next_coverage"] = now + mission.coverage_every_s
                if progress is not None:
                    tip = t.root.tip()
                    progress.write(
                        f"\rt={now:7.1f} s  explored {cov:5.1%}  places {outputs.place_count:3d}"
                        f"  {tip.name if tip else '':<18.18}"
                    )
                    progress.flush()
            if bb.exists(keys.EXPLORE_BLACKLIST):
                entries = bb.get(keys.EXPLORE_BLACKLIST).entries
                why = bb.get(keys.EXPLORE_FAILURE) if bb.exists(keys.EXPLORE_FAILURE) else ""
                for e in set(entries) - set(blacklisted):
                    log.info(
                        "t = %.1f s: goal (%.2f, %.2f) blacklisted until %.0f s (%s)",
                        now,
                        e.x_m,
                        e.y_m,
                        e.expires_s,
                        why or "no path",
                    )
                blacklisted[:] = entries
            if bb.exists(keys.EXPLORE_SQUEEZE) and bb.get(keys.EXPLORE_SQUEEZE):
                goal = bb.get(keys.EXPLORE_GOAL)
                if goal is not None and goal is not squeezed[0]:
                    squeezed[0] = goal
                    log.info(
                        "t = %.1f s: no frontier reachable with the margins; goal (%.2f, %.2f) "
                        "along the robot's own trail",
                        now,
                        *goal.frontier.goal_xy_m,
                    )
            if outputs.place_count != progress_state["places"]:
                progress_state["places"] = outputs.place_count
                log.info(
                    "tree after place %d:\n%s",
                    progress_state["places"] - 1,
                    py_trees.display.unicode_tree(t.root, show_status=True),
                )

        try:
            outcome = run_tree(
                tree, backend.step, backend.now_s, mission.dt_s, mission.max_sim_time_s, on_tick
            )
        finally:  # Ctrl-C too: every place seen is on disk before this returns
            outputs.wait()
        if progress is not None:
            progress.write("\n")
        snapshot = dict(py_trees.blackboard.Blackboard.storage)
        grid = snapshot.get(keys.MAP_OCCUPANCY)
        if grid is not None:
            trace.add(backend.now_s(), grid, world, backend.robot.path_length_m)
        if outputs.final_blackboard is None:  # time limit or error: save what was seen
            recorders.mission_finished(snapshot)
        report = build_report(
            grid=grid,
            semantic=snapshot.get(keys.MAP_SEMANTIC),
            world=world,
            trace=trace,
            path_length_m=backend.robot.path_length_m,
            sim_time_s=outcome.sim_time_s,
            wall_time_s=outcome.wall_time_s,
            cpu_time_s=outcome.cpu_time_s,
            places=outputs.place_count,
            collisions=backend.robot.collision_count,
            termination_reason=outcome.termination_reason,
            stage_seconds=outcome.stage_seconds,
            error=outcome.error,
            distance_to_start_m=_distance_to_start_m(snapshot),
        )
    write_json_atomic(out_dir / "report.json", report)
    home = report["distance_to_start_m"]
    log.info(
        "mission ended: %s%s",
        outcome.termination_reason,
        "" if home is None else f", {home:.2f} m from the start",
    )
    py_trees.blackboard.Blackboard.clear()
    return report


def _distance_to_start_m(snapshot: dict[str, Any]) -> float | None:
    """From the robot's last pose to the mission's start [m], None when either is missing."""
    pose, start = snapshot.get(keys.ROBOT_POSE), snapshot.get(keys.MISSION_START)
    return None if pose is None or start is None else float(pose.distance_to(start))
