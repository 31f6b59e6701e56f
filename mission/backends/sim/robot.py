"""Kinematic differential drive of the TurtleBot2-like robot, with collisions on the world grid.

The base follows velocity commands within velocity and acceleration limits; a disc of radius
0.18 m that would touch an obstacle (by the world's cell rule) stops at its last free pose
and sets the bumper. Odometry integrates the (optionally noisy) measured motion; time is
simulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry, Odometry, Pose2D, wrap_angle
from mission.backends.sim.errors import PositionError, SimError
from mission.backends.sim.world import ROBOT_RADIUS_M

_MAX_SUBSTEP_M = 0.02  # [m] translation per collision check, under half a 0.05 m cell
_MAX_SUBSTEP_RAD = 0.1  # [rad] rotation per integration sub-step


@dataclass(frozen=True)
class DriveLimits:
    """Kobuki-like limits: speeds [m/s, rad/s] and accelerations [m/s², rad/s²]."""

    max_linear_mps: float = 0.5
    max_angular_radps: float = 1.5
    max_linear_accel_mps2: float = 1.0
    max_angular_accel_radps2: float = 3.0


@dataclass(frozen=True)
class OdometryNoise:
    """Zero-mean Gaussian odometry error per step: σ of the travelled distance is
    `linear_frac`·|Δs|, σ of the heading change is `angular_frac`·|Δθ| + `drift_rad_per_m`·|Δs|."""

    linear_frac: float = 0.02
    angular_frac: float = 0.02
    drift_rad_per_m: float = 0.01


class DiffDriveRobot:
    """A disc robot driven by (v, ω) commands on an obstacle grid.

    obstacles: (H, W) bool on `geometry`, True where the robot may not be (walls, outside,
    furniture). The odom frame coincides with the map frame at the start pose, so without
    odometry noise `odometry().pose_odom == pose_map()`.
    """

    def __init__(
        self,
        obstacles: np.ndarray,
        geometry: GridGeometry,
        start: Pose2D,
        *,
        radius_m: float = ROBOT_RADIUS_M,
        limits: DriveLimits | None = None,
        odometry_noise: OdometryNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        if obstacles.shape != geometry.shape:
            raise SimError(
                f"obstacle grid {obstacles.shape} differs from geometry {geometry.shape}"
            )
        if odometry_noise is not None and rng is None:
            raise SimError("odometry noise needs an np.random.Generator (rng)")
        self.geometry = geometry
        self.radius_m = radius_m
        self.limits = limits or DriveLimits()
        self._noise = odometry_noise
        self._rng = rng
        # Distance from each cell centre to the nearest obstacle cell centre [m].
        free = ~np.asarray(obstacles, dtype=bool)
        self._clearance_m = ndimage.distance_transform_edt(free) * geometry.resolution_m
        self._window = int(math.ceil(radius_m / geometry.resolution_m))
        self._pose = start
        self._odom = start
        self._v = 0.0
        self._w = 0.0
        self._cmd_v = 0.0
        self._cmd_w = 0.0
        self.time_s = 0.0
        self.path_length_m = 0.0
        self.collision_count = 0
        self.bumped = False
        self.teleport(start)

    def is_free(self, x_m: float, y_m: float) -> bool:
        """True when a disc at (x, y) [m] touches no obstacle, by `World.check_position`'s
        rule: no obstacle cell centre within the radius of the centre of (x, y)'s cell.

        The same rule as the world's reachable free space, so wherever the world says the
        robot may stand, it may (at the cost of up to half a cell of overlap).
        """
        geo = self.geometry
        row, col = (int(v) for v in geo.world_to_cell(x_m, y_m))
        k = self._window
        if not (k <= row < geo.height - k and k <= col < geo.width - k):
            return False
        return bool(self._clearance_m[row, col] > self.radius_m)

    def teleport(self, pose: Pose2D) -> None:
        """Place the robot at `pose` at rest (odometry follows); PositionError when blocked."""
        if not self.is_free(pose.x_m, pose.y_m):
            raise PositionError(
                f"pose ({pose.x_m:.2f}, {pose.y_m:.2f}) m is inside a wall or furniture"
            )
        self._pose = pose
        self._odom = pose
        self._v = self._w = self._cmd_v = self._cmd_w = 0.0
        self.bumped = False

    def command(self, linear_mps: float, angular_radps: float) -> None:
        """Set the target velocity; it is clipped to the limits and reached within the
        acceleration limits."""
        if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):
            raise SimError(f"velocity command ({linear_mps}, {angular_radps}) is not finite")
        lim = self.limits
        self._cmd_v = float(np.clip(linear_mps, -lim.max_linear_mps, lim.max_linear_mps))
        self._cmd_w = float(np.clip(angular_radps, -lim.max_angular_radps, lim.max_angular_radps))

    def step(self, dt_s: float) -> None:
        """Advance simulated time by `dt_s` [s], moving the base and checking collisions.

        A step that hits an obstacle leaves the robot at its last free pose, at rest, with
        the bumper pressed; it releases after a step that moves (drives or turns) without
        contact, so a spin in place after backing into something frees it.
        """
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise SimError(f"time step {dt_s} s must be finite and >= 0")
        lim = self.limits
        remaining = dt_s
        moved_freely = False
        while remaining > 1e-12:
            reach = max(abs(self._v), abs(self._cmd_v), 1e-9)
            turn = max(abs(self._w), abs(self._cmd_w), 1e-9)
            h = min(remaining, _MAX_SUBSTEP_M / reach, _MAX_SUBSTEP_RAD / turn)
            remaining -= h
            self.time_s += h
            dv = lim.max_linear_accel_mps2 * h
            dw = lim.max_angular_accel_radps2 * h
            self._v += float(np.clip(self._cmd_v - self._v, -dv, dv))
            self._w += float(np.clip(self._cmd_w - self._w, -dw, dw))
            ds, dtheta = self._v * h, self._w * h
            if ds == 0.0 and dtheta == 0.0:
                continue
            moved = _advance(self._pose, ds, dtheta)
            if ds != 0.0 and not self.is_free(moved.x_m, moved.y_m):
                # A press counts once, however long the robot keeps pushing.
                if not self.bumped:
                    self.collision_count += 1
                self.bumped = True
                self._v = self._w = self._cmd_v = self._cmd_w = 0.0
                self.time_s += remaining
                return
            self._pose = moved
            self.path_length_m += abs(ds)
            moved_freely = True
            self._odom = _advance(self._odom, *self._measured(ds, dtheta))
        if moved_freely:
            self.bumped = False

    def _measured(self, ds: float, dtheta: float) -> tuple[float, float]:
        if self._noise is None or self._rng is None:
            return ds, dtheta
        n = self._noise
        ds_m = ds + self._rng.normal(0.0, n.linear_frac * abs(ds) + 1e-12)
        sigma = n.angular_frac * abs(dtheta) + n.drift_rad_per_m * abs(ds) + 1e-12
        return ds_m, dtheta + self._rng.normal(0.0, sigma)

    @property
    def pose(self) -> Pose2D:
        """True base pose in the map frame."""
        return self._pose

    @property
    def velocity(self) -> tuple[float, float]:
        """Current (v [m/s], ω [rad/s])."""
        return self._v, self._w

    def odometry(self) -> Odometry:
        """Dead-reckoned pose in the odom frame and the current velocities."""
        return Odometry(self._odom, self._v, self._w, self.time_s)


def _advance(pose: Pose2D, ds: float, dtheta: float) -> Pose2D:
    """Move along an arc of length `ds` [m] turning `dtheta` [rad] (exact for constant v, ω)."""
    if abs(dtheta) < 1e-9:
        dx, dy = ds, 0.0
    else:
        r = ds / dtheta
        dx, dy = r * math.sin(dtheta), r * (1.0 - math.cos(dtheta))
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return Pose2D(
        pose.x_m + c * dx - s * dy, pose.y_m + s * dx + c * dy, wrap_angle(pose.yaw_rad + dtheta)
    )
