"""Regulated pure pursuit: follow a path of waypoints in the map frame with speed limits.

The carrot is the first path point at least `lookahead_m` ahead of the robot's progress along
the path; the curvature to reach it sets ω, and v is regulated down on sharp turns and near the
goal. A large heading error turns the robot on the spot first (a disc robot can).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mapping.geometry import Pose2D
from motion.commands import STOP, VelocityCommand
from motion.errors import MotionError
from motion.safety import SafetyParams, arc_is_clear


@dataclass(frozen=True)
class FollowerParams:
    """Tuning of the path follower; the defaults suit a TurtleBot2-like base."""

    max_linear_mps: float = 0.3
    max_angular_radps: float = 1.0
    min_linear_mps: float = 0.05
    lookahead_m: float = 0.45
    goal_tolerance_m: float = 0.15
    rotate_in_place_rad: float = 0.7
    """Heading error to the carrot [rad] above which the robot turns on the spot."""
    slowdown_distance_m: float = 0.6
    """Distance to the goal [m] inside which v falls linearly towards `min_linear_mps`."""

    def __post_init__(self) -> None:
        for name in ("max_linear_mps", "max_angular_radps", "lookahead_m", "goal_tolerance_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise MotionError(f"follower parameter {name}={value} must be > 0")


@dataclass(frozen=True)
class FollowerOutput:
    """One control step: the command, whether the goal is reached, the path left [m], the
    arc length [m] along the path that the robot has reached (feed it back next step), and
    whether every way ahead would come too near a mapped obstacle (the command is then STOP)."""

    command: VelocityCommand
    arrived: bool
    remaining_m: float
    progress_m: float
    blocked: bool = False


def _check_path(path_xy: np.ndarray) -> np.ndarray:
    path = np.asarray(path_xy, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 1:
        raise MotionError(f"path must be an (N>=1, 2) array of metres, got shape {path.shape}")
    if not np.isfinite(path).all():
        raise MotionError("path holds non-finite waypoints")
    return path


def _project(
    path: np.ndarray, cumulative: np.ndarray, here: np.ndarray, lo: float, hi: float
) -> tuple[float, float]:
    """Arc length in [lo, hi] of the path point nearest `here`, and that point's distance."""
    a, b = path[:-1], path[1:]
    ab = b - a
    seg_len2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    t = np.clip(((here - a) * ab).sum(axis=1) / seg_len2, 0.0, 1.0)
    arc = np.clip(cumulative[:-1] + t * np.sqrt(seg_len2), lo, hi)
    points = np.stack([np.interp(arc, cumulative, path[:, k]) for k in (0, 1)], axis=1)
    dist = np.linalg.norm(points - here, axis=1)
    best = int(np.argmin(dist))
    return float(arc[best]), float(dist[best])


def follow_path(
    pose: Pose2D,
    path_xy: np.ndarray,
    progress_m: float,
    params: FollowerParams,
    obstacles_xy: np.ndarray | None = None,
    safety: SafetyParams | None = None,
    suspect_xy: np.ndarray | None = None,
) -> FollowerOutput:
    """One pure-pursuit step.

    pose: the robot in the map frame. path_xy: (N, 2) waypoints [m], map frame, the last one
    the goal. progress_m: arc length reached so far (0 at the start; feed back the returned
    value, so progress never runs backwards on a path that passes near itself).
    obstacles_xy: (K, 2) mapped obstacle centres [m] near the robot, or None to skip the
    check. With them, a command whose arc to the carrot would pass too near one
    (motion.safety) is retried with the carrot at half and a quarter of the lookahead —
    a nearer carrot cuts less of a corner; when none is clear the robot turns to face the
    nearest carrot, and the step is `blocked` once it faces it.
    suspect_xy: (S, 2) centres [m] of cells that may hide an obstacle (motion.safety's
    `suspect_floor_near`, `unseen_near`): the carrots are first tried against them too, so
    the robot keeps clear of them where the path lets it; they never block it. A carrot
    passes when both the straight line to it and the command's arc keep clear of them; when
    no carrot does but the line to one does, the robot turns on the spot towards the first
    such carrot until its arc is clear. Judged by the arc alone, a carrot off to one side
    passes (turning on the spot clears anything) until the robot has turned, then fails, and
    the robot may turn back and forth between two carrots for good (office:1 seed 0).
    """
    path = _check_path(path_xy)
    here = np.array([pose.x_m, pose.y_m])
    goal_distance = float(np.linalg.norm(path[-1] - here))
    if goal_distance <= params.goal_tolerance_m:
        return FollowerOutput(STOP, True, goal_distance, progress_m)
    if len(path) == 1:
        path = np.vstack([here, path])
    cumulative = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    total = float(cumulative[-1])
    # Search for progress only a little ahead, so a path passing near itself is not skipped.
    lo = min(max(progress_m, 0.0), total)
    progress, offset = _project(path, cumulative, here, lo, lo + 2.0 * params.lookahead_m)
    remaining = offset + total - progress
    tries = []
    for lookahead in (params.lookahead_m, params.lookahead_m / 2.0, params.lookahead_m / 4.0):
        carrot_arc = min(progress + lookahead, total)
        carrot = np.array([np.interp(carrot_arc, cumulative, path[:, k]) for k in (0, 1)])
        command = _pursue(pose, carrot, remaining, params)
        tries.append((carrot, command, float(np.linalg.norm(carrot - here))))
    if obstacles_xy is not None and suspect_xy is not None and len(suspect_xy):
        avoid = np.concatenate([np.reshape(obstacles_xy, (-1, 2)), suspect_xy])
        turn_to = None  # the first carrot whose line is clear when its arc is not
        for carrot, command, reach in tries:
            if not _line_is_clear(pose, carrot, reach, avoid, safety):
                continue
            if arc_is_clear(pose, command, reach, avoid, safety):
                return FollowerOutput(command, False, remaining, progress)
            turn_to = carrot if turn_to is None else turn_to
        if turn_to is not None:
            return FollowerOutput(_turn_towards(pose, turn_to, params), False, remaining, progress)
    for _carrot, command, reach in tries:
        if obstacles_xy is None or arc_is_clear(pose, command, reach, obstacles_xy, safety):
            return FollowerOutput(command, False, remaining, progress)
    # No arc is clear: turn on the spot to face the nearest carrot first (always safe for a
    # disc), and call it blocked only when already facing it.
    heading_error = _heading_error(pose, tries[-1][0])
    if abs(heading_error) > ALIGN_BEFORE_BLOCKED_RAD:
        turn = VelocityCommand(0.0, math.copysign(params.max_angular_radps, heading_error))
        return FollowerOutput(turn, False, remaining, progress)
    return FollowerOutput(STOP, False, remaining, progress, blocked=True)


ALIGN_BEFORE_BLOCKED_RAD = 0.2
"""Heading error [rad] to the nearest carrot above which a blocked robot turns to face it."""


def _line_is_clear(
    pose: Pose2D,
    carrot: np.ndarray,
    reach_m: float,
    avoid_xy: np.ndarray,
    safety: SafetyParams | None,
) -> bool:
    """Whether the straight line from the robot to the carrot [m, map frame] keeps clear of
    `avoid_xy` (motion.safety.arc_is_clear): a property of the carrot, not of the heading, so
    that turning on the spot cannot change which carrot is preferred."""
    facing = Pose2D(pose.x_m, pose.y_m, pose.yaw_rad + _heading_error(pose, carrot))
    return arc_is_clear(facing, VelocityCommand(1.0, 0.0), reach_m, avoid_xy, safety)


def _turn_towards(pose: Pose2D, carrot: np.ndarray, params: FollowerParams) -> VelocityCommand:
    """On the spot towards the carrot, slowing as the heading error [rad] closes (2 rad/s a
    radian, within max_angular_radps), so that the robot settles facing it."""
    omega = 2.0 * _heading_error(pose, carrot)
    return VelocityCommand(
        0.0, float(np.clip(omega, -params.max_angular_radps, params.max_angular_radps))
    )


def _heading_error(pose: Pose2D, carrot: np.ndarray) -> float:
    """Angle [rad] from the robot's heading to the carrot [m, map frame]."""
    dx, dy = carrot[0] - pose.x_m, carrot[1] - pose.y_m
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return math.atan2(-s * dx + c * dy, c * dx + s * dy)


def _pursue(
    pose: Pose2D, carrot: np.ndarray, remaining_m: float, params: FollowerParams
) -> VelocityCommand:
    """The pure-pursuit command towards `carrot` [m, map frame]: on the spot when it lies
    more than rotate_in_place_rad off the heading, else along the arc through it."""
    dx, dy = carrot[0] - pose.x_m, carrot[1] - pose.y_m
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    x_r, y_r = c * dx + s * dy, -s * dx + c * dy  # carrot in the robot frame
    heading_error = _heading_error(pose, carrot)
    if abs(heading_error) > params.rotate_in_place_rad:
        return VelocityCommand(0.0, math.copysign(params.max_angular_radps, heading_error))
    dist2 = x_r * x_r + y_r * y_r
    curvature = 2.0 * y_r / dist2 if dist2 > 1e-12 else 0.0
    v = params.max_linear_mps
    if abs(curvature) > 1e-9:  # keep ω within its limit by slowing down on tight turns
        v = min(v, params.max_angular_radps / abs(curvature))
    if remaining_m < params.slowdown_distance_m:
        v = min(v, params.max_linear_mps * remaining_m / params.slowdown_distance_m)
    v = max(v, params.min_linear_mps)
    omega = float(np.clip(v * curvature, -params.max_angular_radps, params.max_angular_radps))
    return VelocityCommand(v, omega)
