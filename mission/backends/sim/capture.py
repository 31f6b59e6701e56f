"""Capture the 8 views of a panorama at one place: the robot turns on the spot, 45° a view.

The schedule is `perception.views`': counter-clockwise (yaw increases, not wrapped), so view
i+1 lies 45° to the left of view i and neighbours share 58° − 45° = 13°.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from mapping.geometry import Pose2D
from mission.backends.sim.backend import SimBackend
from mission.backends.sim.camera import DEFAULT_SIZE
from mission.backends.sim.errors import SimError
from mission.backends.sim.world import World
from perception.sensors import RgbdFrame
from perception.views import N_VIEWS, view_yaws_rad


@dataclass(frozen=True)
class Capture:
    """The views of one place: `frames[i]` was taken at base yaw `yaws_rad[i]` [rad]."""

    position_m: tuple[float, float]
    yaws_rad: tuple[float, ...]
    frames: tuple[RgbdFrame, ...]
    category: str


def view_yaws(yaw0_rad: float, n_views: int = N_VIEWS) -> tuple[float, ...]:
    """Base yaws [rad] of the views of a sweep starting at `yaw0_rad` (increasing, unwrapped)."""
    return tuple(float(y) for y in view_yaws_rad(n_views, yaw0_rad))


def sweep(backend: SimBackend, x_m: float, y_m: float, yaw0_rad: float) -> Capture:
    """Teleport the robot to (x, y) and take the views of a panorama from `yaw0_rad`.

    Raises PositionError (via `World.check_position`) when a robot there would touch a wall
    or furniture.
    """
    category = backend.world.category_at(x_m, y_m)
    yaws = view_yaws(yaw0_rad)
    frames = []
    for yaw in yaws:
        backend.teleport(Pose2D(x_m, y_m, yaw))
        frames.append(backend.capture())
    return Capture((x_m, y_m), yaws, tuple(frames), category)


def depth_to_png_mm(depth_m: np.ndarray) -> np.ndarray:
    """(H, W) float32 depth [m], 0 invalid → (H, W) uint16 millimetres, 0 invalid."""
    mm = np.round(np.asarray(depth_m, dtype=np.float64) * 1000.0)
    if mm.size and mm.max() > np.iinfo(np.uint16).max:
        raise SimError(f"depth {mm.max() / 1000.0:.2f} m does not fit a uint16 in millimetres")
    return mm.astype(np.uint16)


def write_capture(capture: Capture, out_dir: str | Path) -> Path:
    """Write view_i.png (RGB), depth_i.png (uint16 mm) and capture.json; returns the json path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    views = []
    for i, (yaw, frame) in enumerate(zip(capture.yaws_rad, capture.frames, strict=True)):
        if not cv2.imwrite(str(out / f"view_{i}.png"), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {out / f'view_{i}.png'}")
        if not cv2.imwrite(str(out / f"depth_{i}.png"), depth_to_png_mm(frame.depth_m)):
            raise OSError(f"could not write {out / f'depth_{i}.png'}")
        views.append(
            {
                "index": i,
                "rgb": f"view_{i}.png",
                "depth": f"depth_{i}.png",
                "yaw_rad": yaw,
                "yaw_deg": math.degrees(yaw),
            }
        )
    k = capture.frames[0].intrinsics
    mount = capture.frames[0].mount
    doc = {
        "position": {"x": capture.position_m[0], "y": capture.position_m[1]},
        "category": capture.category,
        "camera_height_m": mount.z_m,
        "intrinsics": {
            "fx": k.fx,
            "fy": k.fy,
            "cx": k.cx,
            "cy": k.cy,
            "width": k.width,
            "height": k.height,
        },
        "hfov_deg": k.hfov_deg,
        "vfov_deg": k.vfov_deg,
        "depth_unit": "mm, 0 = invalid",
        "views": views,
    }
    path = out / "capture.json"
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path


def capture_views(
    world: World,
    x_m: float,
    y_m: float,
    yaw_rad: float,
    out_dir: str | Path,
    *,
    width: int = DEFAULT_SIZE[0],
    height: int = DEFAULT_SIZE[1],
) -> Capture:
    """Take the 8 views at (x, y) starting at `yaw_rad` and write them to `out_dir`."""
    world.check_position(x_m, y_m)
    with SimBackend(world, width=width, height=height) as backend:
        capture = sweep(backend, x_m, y_m, yaw_rad)
    write_capture(capture, out_dir)
    return capture
