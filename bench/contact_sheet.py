"""Contact sheet of what the robot sees: one row per category, one view per world, labelled.

    python -m bench.contact_sheet [--worlds default office:1 office:2 office:3]
                                  [--out docs/contact_sheet.png]

Each cell is a 320×240 view (shown at 240×180) from the simulated Xtion at a place of that
category: for a room, its most open reachable point, looking the way of the busiest view
(most image gradient) of the 8-view sweep; for a doorway, 0.95 m in front of a door, facing it.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np
from scipy import ndimage

from mapping.geometry import Pose2D
from mission.backends.sim.backend import SimBackend
from mission.backends.sim.capture import sweep
from mission.backends.sim.world import World
from mission.backends.sim.worldspec import load_world
from perception.categories import CATEGORIES, display_name

TILE = (240, 180)
"""Size of one view on the sheet [px] (rendered at 320×240, scaled down)."""
LABEL_W = 150
ROOT = Path(__file__).resolve().parents[1]


def _room_view(sim: SimBackend, category: str) -> np.ndarray | None:
    """The deepest view of the sweep at the most open reachable point of a room of `category`
    (the largest such room), or None when the world has none."""
    world = sim.world
    ids = [r.id for r in world.rooms if r.category == category]
    if not ids:
        return None
    sizes = [int((world.room_labels == i).sum()) for i in ids]
    room = ids[int(np.argmax(sizes))]
    clearance = ndimage.distance_transform_edt(~world.obstacles)
    inside = (world.room_labels == room) & world.reachable_free & ~world.doorway_mask
    if not inside.any():
        return None
    row, col = np.unravel_index(np.argmax(np.where(inside, clearance, 0.0)), inside.shape)
    x, y = (float(v) for v in world.geometry.cell_to_world(int(row), int(col)))
    capture = sweep(sim, x, y, 0.0)
    return capture.frames[int(np.argmax([_busyness(f.rgb) for f in capture.frames]))].rgb


def _busyness(rgb: np.ndarray) -> float:
    """Mean gradient magnitude of the grey image: bare walls and floors score low."""
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
    return float(
        np.hypot(cv2.Sobel(grey, cv2.CV_32F, 1, 0), cv2.Sobel(grey, cv2.CV_32F, 0, 1)).mean()
    )


def _doorway_view(sim: SimBackend) -> np.ndarray | None:
    """A view 0.95 m in front of a door (either side, still in its doorway zone), facing the
    opening, so both jambs are in view."""
    world = sim.world
    for door in world.doors:
        for side in (1.0, -1.0):
            normal = door.along_rad + side * math.pi / 2.0
            x = door.x_m + 0.95 * math.cos(normal)
            y = door.y_m + 0.95 * math.sin(normal)
            row, col = world.geometry.world_to_cell(x, y)
            if not (world.geometry.contains(row, col) and world.reachable_free[row, col]):
                continue
            sim.teleport(Pose2D(x, y, normal + math.pi))
            return sim.capture().rgb
    return None


def _label(rgb: np.ndarray, text: str) -> np.ndarray:
    out = cv2.resize(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), TILE, interpolation=cv2.INTER_AREA)
    cv2.rectangle(out, (0, 0), (TILE[0], 16), (255, 255, 255), -1)
    cv2.putText(out, text, (4, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    return out


def build_sheet(worlds: list[World]) -> np.ndarray:
    """(8·180, LABEL_W + n·240, 3) uint8 BGR sheet: row = category, column = world."""
    grid = {c: [np.zeros((TILE[1], TILE[0], 3), np.uint8)] * len(worlds) for c in CATEGORIES}
    for j, world in enumerate(worlds):
        with SimBackend(world) as sim:
            for category in CATEGORIES:
                rgb = _doorway_view(sim) if category == "doorway" else _room_view(sim, category)
                if rgb is not None:
                    grid[category][j] = _label(rgb, world.name)
    rows = []
    for category in CATEGORIES:
        label = np.full((TILE[1], LABEL_W, 3), 255, np.uint8)
        cv2.putText(
            label,
            display_name(category),
            (8, TILE[1] // 2),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.6,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
        rows.append(np.hstack([label, *grid[category]]))
    return np.vstack(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--worlds", nargs="+", default=["default", "office:1", "office:2", "office:3"]
    )
    parser.add_argument("--out", default=str(ROOT / "docs" / "contact_sheet.png"))
    args = parser.parse_args()
    worlds = []
    for spec in args.worlds:
        world = load_world(spec)
        world.name = spec
        worlds.append(world)
    sheet = build_sheet(worlds)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), sheet):
        raise OSError(f"could not write {out}")
    print(f"wrote {out} ({sheet.shape[1]}×{sheet.shape[0]})")


if __name__ == "__main__":
    main()
