"""The mission tree of the design card: sense every tick; recover, observe the start place,
explore one place at a time (select-frontier → plan-A*-path → drive → capture 8 views →
segment rooms (in the background) → stitch → classify → annotate → record), finish when no
frontier is left, else idle.

`create_exploration_tree` only composes; every leaf lives in `behaviours`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import py_trees
from py_trees.common import OneShotPolicy, ParallelPolicy
from py_trees.composites import Parallel, Selector, Sequence
from py_trees.decorators import FailureIsSuccess, OneShot, SuccessIsFailure, SuccessIsRunning

from behaviours.capture import CaptureViews
from behaviours.drive import DrivePath
from behaviours.explore import (
    BlacklistGoal,
    GoalReached,
    NoFrontierLeft,
    PlanPath,
    SelectFrontier,
)
from behaviours.finish import ClearFailure, FinishMission, IsFirstPlace
from behaviours.place import (
    AnnotateMap,
    ClassifyPlace,
    RecordPlace,
    SegmentRooms,
    StitchPanorama,
)
from behaviours.recovery import MarkContact, NeedsRecovery, back_up, spin, wait
from behaviours.sense import IntegrateDepth, UpdatePose
from mapping.costmap import CostmapParams
from mapping.exploration import ExplorationParams
from mapping.occupancy import OccupancyParams
from mapping.semantic_map import SemanticMapParams
from motion.path_follower import FollowerParams
from motion.rotation import RotationParams
from motion.safety import SafetyParams
from motion.stuck import StuckParams


@dataclass(frozen=True)
class RecoveryParams:
    """Back up `back_up_m` [m], spin `spin_rad` [rad], wait `wait_s` [s]. After
    `max_in_place` recoveries in a row that each begin within `in_place_m` [m] of the last
    one's start, the robot is wedged and the mission ends with an error."""

    back_up_m: float = 0.2
    spin_rad: float = 1.2
    wait_s: float = 1.0
    max_in_place: int = 5
    in_place_m: float = 0.1


MISSION_OCCUPANCY = OccupancyParams(log_odds_hit=2.0, log_odds_free=-0.12)
"""A pass clears far less than a hit marks: at 10 Hz, rays grazing a thin obstacle (a table
leg, a door leaf seen edge-on) would otherwise erase it between two sightings. Two passes
make a new cell free (p = 0.44); a cell hit once needs eighteen."""


MISSION_EXPLORATION = ExplorationParams(
    costmap=CostmapParams(
        inflation_margin_m=0.10,
        wall_cost_scale=2.0,
        wall_cost_decay_m=0.3,
        unknown_margin_m=0.25,
        unvouched_cost=2.0,
    )
)
"""0.10 m beyond the robot's radius absorbs a one-cell error in the map (a surface exactly on a
cell boundary lands in the cell in front of it) plus pure pursuit's corner cutting; the wall
cost keeps paths in the middle of corridors and doors. Floor that no beam vouched for down to
the band's bottom (a chair's star base within about 1.1 m of the camera) costs 2 more a
metre, so paths keep to floor seen from afar where there is some."""


LASER_BAND_M = (0.03, 0.55)
"""Heights [m] of the points that make the virtual scan: from just above the floor (an office
chair's star base is 3–6 cm high and stops the robot) to the robot's height."""


@dataclass(frozen=True)
class TreeParams:
    """Every parameter of the mission tree's leaves."""

    exploration: ExplorationParams = MISSION_EXPLORATION
    follower: FollowerParams = field(default_factory=FollowerParams)
    stuck: StuckParams = field(default_factory=StuckParams)
    safety: SafetyParams = field(default_factory=SafetyParams)
    rotation: RotationParams = field(default_factory=RotationParams)
    recovery: RecoveryParams = field(default_factory=RecoveryParams)
    resolution_m: float = 0.05
    floor_near_m: float = 1.6
    laser_band_m: tuple[float, float] = LASER_BAND_M
    occupancy: OccupancyParams = MISSION_OCCUPANCY
    settle_s: float = 0.2
    reselect_after_s: float = 5.0
    stitch_mode: str = "orb"
    semantic_map: SemanticMapParams = field(default_factory=SemanticMapParams)

    def __post_init__(self) -> None:
        # What the planner opens along the trail must be what the squeezing follower drives.
        trail_m = self.exploration.costmap.trail_clearance_m
        if trail_m < self.safety.contact_m:
            raise ValueError(
                f"exploration.costmap.trail_clearance_m {trail_m} m is under safety.contact_m "
                f"{self.safety.contact_m} m: the follower would refuse what is planned along "
                "the robot's trail"
            )


def create_observe_place(params: TreeParams, name: str) -> py_trees.behaviour.Behaviour:
    """Capture 8 views → start segmenting the rooms → stitch → classify → annotate the map
    (with those rooms) → record the place."""
    return Sequence(
        name,
        memory=True,
        children=[
            CaptureViews(rotation=params.rotation, settle_s=params.settle_s),
            SegmentRooms(params.semantic_map),
            StitchPanorama(mode=params.stitch_mode),
            ClassifyPlace(),
            AnnotateMap(),
            RecordPlace(),
        ],
    )


def create_recovery(params: TreeParams) -> py_trees.behaviour.Behaviour:
    """Bumped or stuck? → mark the contact → back up → spin → wait → clear the failure."""
    r = params.recovery
    return Sequence(
        "Recover",
        memory=True,
        children=[
            NeedsRecovery(max_in_place=r.max_in_place, in_place_m=r.in_place_m),
            MarkContact(safety=params.safety),
            back_up(r.back_up_m, safety=params.safety),
            spin(r.spin_rad),
            wait(r.wait_s),
            ClearFailure(),
        ],
    )


def create_explore_one_place(params: TreeParams) -> py_trees.behaviour.Behaviour:
    """Select a frontier, plan to it (or blacklist it), drive there (or blacklist it), observe."""
    plan = Selector(
        "Plan or blacklist",
        memory=False,
        children=[
            PlanPath(params=params.exploration),
            SuccessIsFailure("No path", BlacklistGoal(name="Blacklist unreachable")),
        ],
    )
    drive = Selector(
        "Drive or blacklist",
        memory=False,
        children=[
            DrivePath(params=params.follower, stuck=params.stuck, safety=params.safety),
            SuccessIsFailure("Drive failed", BlacklistGoal(name="Blacklist undrivable")),
        ],
    )
    return Sequence(
        "Explore one place",
        memory=True,
        children=[
            SelectFrontier(params=params.exploration, reselect_after_s=params.reselect_after_s),
            plan,
            drive,
            GoalReached(),
            create_observe_place(params, "Observe place"),
        ],
    )


def create_finish(params: TreeParams) -> py_trees.behaviour.Behaviour:
    """No frontier left? → return to the start (best effort) → save the outputs."""
    go_home = Sequence(
        "Return to start",
        memory=True,
        children=[
            PlanPath(name="Plan to start", params=params.exploration, to_start=True),
            DrivePath(
                name="Drive to start",
                params=params.follower,
                stuck=params.stuck,
                safety=params.safety,
            ),
        ],
    )
    return Sequence(
        "Finish",
        memory=True,
        children=[NoFrontierLeft(), FailureIsSuccess("Best effort", go_home), FinishMission()],
    )


def compose_mission(
    sense: py_trees.behaviour.Behaviour,
    recover: py_trees.behaviour.Behaviour,
    observe_start: py_trees.behaviour.Behaviour,
    explore: py_trees.behaviour.Behaviour,
    finish: py_trees.behaviour.Behaviour,
) -> py_trees.behaviour.Behaviour:
    """The mission's skeleton around its five parts: sense on every tick, beside the tasks in
    priority order — recover, observe the start place once, explore the next place, finish —
    and idle. Only `finish` succeeding ends the mission."""
    start = SuccessIsFailure(
        "Then explore", OneShot("Once", observe_start, policy=OneShotPolicy.ON_COMPLETION)
    )
    tasks = Selector(
        "Tasks",
        memory=False,
        children=[
            SuccessIsRunning("Then go on", recover),
            start,
            SuccessIsRunning("Next place", explore),
            finish,
            py_trees.behaviours.Running("Idle"),
        ],
    )
    return Parallel(
        "Mission",
        policy=ParallelPolicy.SuccessOnSelected([tasks], synchronise=False),
        children=[sense, tasks],
    )


def create_exploration_tree(params: TreeParams | None = None) -> py_trees.behaviour.Behaviour:
    """The whole mission tree. Set it up with `BehaviourTree(root).setup(robot=RobotPorts,
    classifier=..., recorder=...)` before ticking; it succeeds once the mission is finished."""
    p = params or TreeParams()
    sense = Sequence(
        "Sense",
        memory=False,
        children=[
            UpdatePose(),
            IntegrateDepth(
                resolution_m=p.resolution_m,
                floor_near_m=p.floor_near_m,
                band_m=p.laser_band_m,
                occupancy=p.occupancy,
            ),
        ],
    )
    observe_start = Sequence(
        "Observe start place",
        memory=True,
        children=[IsFirstPlace(), create_observe_place(p, "Observe start")],
    )
    return compose_mission(
        sense, create_recovery(p), observe_start, create_explore_one_place(p), create_finish(p)
    )
