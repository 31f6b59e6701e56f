"""The semantic map on disk: a PNG in the spirit of the paper's Fig. 13 and a JSON document.

The PNG shows the grid map (walls black, free white, unknown grey), each room's area tinted
with its category's colour, a legend, the robot's path and the classified places. The JSON
lists the rooms (id, bounding box in metres, distribution, label, observations).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from mapping.errors import MapFileError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import write_atomic
from mapping.rooms import room_bboxes_m
from mapping.semantic import PlaceObservation, RoomBelief, room_label
from perception.categories import CATEGORIES, display_name

CATEGORY_COLOURS: dict[str, tuple[int, int, int]] = {
    "corridor": (230, 159, 0),
    "doorway": (86, 180, 233),
    "great_hall": (0, 158, 115),
    "laboratory": (240, 228, 66),
    "office": (0, 114, 178),
    "seminar_room": (213, 94, 0),
    "study_room": (204, 121, 167),
    "water_room": (120, 94, 240),
}
"""RGB per category (Okabe–Ito palette plus one violet), used by the PNG and its legend."""
_TINTS = np.array(
    [(255.0, 255.0, 255.0)]
    + [tuple(0.45 * 255.0 + 0.55 * v for v in CATEGORY_COLOURS[c]) for c in CATEGORIES]
).astype(np.uint8)
"""Colour of a free cell per painted category index + 1 (0: none): white tinted 55 % towards
the category's colour."""
SCHEMA = "semantic-explorer/semantic-map/1"


def render_semantic_map(
    free: np.ndarray,
    occupied: np.ndarray,
    geometry: GridGeometry,
    rooms: np.ndarray,
    beliefs: dict[int, RoomBelief],
    path_xy_m: np.ndarray | None = None,
    dpi: int = 100,
    categories: np.ndarray | None = None,
) -> np.ndarray:
    """(h, w, 3) uint8 RGB picture of the semantic map, north up, axes in metres.

    free, occupied: (H, W) bool; rooms: (H, W) int room ids; path_xy_m: (N, 2) [m] or None.
    categories: (H, W) int painted category per cell (mapping.semantic.paint_categories, −1
    none); when given it colours the cells (doorway zones included) instead of each room's
    belief label.
    """
    if categories is None:
        categories = np.full(geometry.shape, -1, dtype=np.int16)
        for rid, belief in beliefs.items():
            categories[rooms == rid] = CATEGORIES.index(belief.label)
    base = np.full((*geometry.shape, 3), 170, dtype=np.uint8)
    base[free] = _TINTS[np.clip(categories[free].astype(np.int64) + 1, 0, len(CATEGORIES))]
    base[occupied] = 0
    x0, y0 = geometry.origin_x_m, geometry.origin_y_m
    extent = (
        x0,
        x0 + geometry.width * geometry.resolution_m,
        y0,
        y0 + geometry.height * geometry.resolution_m,
    )
    aspect = geometry.height / max(geometry.width, 1)
    fig = Figure(figsize=(9.0, max(3.0, 9.0 * aspect * 0.8)), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.06, 0.08, 0.68, 0.86))
    ax.imshow(base, origin="lower", extent=extent, interpolation="nearest")
    if path_xy_m is not None and len(path_xy_m) > 1:
        p = np.asarray(path_xy_m, dtype=np.float64)
        ax.plot(p[:, 0], p[:, 1], "-", color="crimson", lw=1.2, label="robot path")
    places = [o for b in beliefs.values() for o in b.observations]
    if places:
        ax.plot(
            [o.pose.x_m for o in places],
            [o.pose.y_m for o in places],
            "o",
            ms=5,
            mfc="white",
            mec="black",
            label="places",
        )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    handles: list[Any] = [
        Patch(color=_rgb01(CATEGORY_COLOURS[c]), label=display_name(c)) for c in CATEGORIES
    ]
    handles += ax.get_legend_handles_labels()[0]
    fig.legend(handles=handles, loc="center right", fontsize=8, frameon=False)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return rgba[..., :3].copy()


def _rgb01(rgb: tuple[int, int, int]) -> tuple[float, float, float]:
    return (rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0)


def save_semantic_map_png(path: str | os.PathLike[str], image_rgb: np.ndarray) -> Path:
    """Write an RGB picture from render_semantic_map as PNG (atomically: write_atomic)."""
    out = Path(path)
    ok, png = cv2.imencode(".png", np.ascontiguousarray(image_rgb[..., ::-1]))
    if not ok:
        raise MapFileError(f"{out}: could not encode the semantic map PNG")
    try:
        write_atomic(out, png.tobytes())
    except OSError as err:
        raise MapFileError(f"{out}: could not write the semantic map PNG ({err})") from err
    return out


def semantic_map_document(
    geometry: GridGeometry, rooms: np.ndarray, beliefs: dict[int, RoomBelief]
) -> dict[str, Any]:
    """The JSON-ready semantic map: every room of `rooms`, with belief where one exists."""
    boxes = room_bboxes_m(rooms, geometry.resolution_m, geometry.origin_x_m, geometry.origin_y_m)
    entries: list[dict[str, Any]] = []
    for rid, box in sorted(boxes.items()):
        belief = beliefs.get(rid)
        entry: dict[str, Any] = {
            "id": rid,
            "bbox_m": [round(v, 4) for v in box],
            "area_m2": round(float((rooms == rid).sum()) * geometry.resolution_m**2, 4),
            "label": room_label(belief) if belief else None,
            "distribution": (
                {c: float(p) for c, p in zip(CATEGORIES, belief.distribution, strict=True)}
                if belief
                else None
            ),
            "entropy_bits": belief.entropy_bits if belief else None,
            "observations": [
                {
                    "pose": {"x": o.pose.x_m, "y": o.pose.y_m, "yaw": o.pose.yaw_rad},
                    "probabilities": [float(v) for v in o.probabilities],
                    "label": o.label,
                }
                for o in (belief.observations if belief else ())
            ],
        }
        entries.append(entry)
    return {
        "schema": SCHEMA,
        "categories": list(CATEGORIES),
        "resolution_m": geometry.resolution_m,
        "origin_m": [geometry.origin_x_m, geometry.origin_y_m],
        "size_cells": [geometry.width, geometry.height],
        "rooms": entries,
    }


def save_semantic_map_json(path: str | os.PathLike[str], document: dict[str, Any]) -> Path:
    """Write a document from semantic_map_document (atomically: write_atomic)."""
    out = Path(path)
    try:
        write_atomic(out, (json.dumps(document, indent=1) + "\n").encode("utf-8"))
    except OSError as err:
        raise MapFileError(f"{out}: could not write the semantic map JSON ({err})") from err
    return out


def load_semantic_map_json(path: str | os.PathLike[str]) -> dict[int, RoomBelief]:
    """Read the rooms that carry a belief back from a semantic map JSON."""
    src = Path(path)
    try:
        doc = json.loads(src.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        raise MapFileError(f"{src}: cannot read the semantic map ({err})") from err
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise MapFileError(f"{src}: schema is not {SCHEMA!r}")
    if list(doc.get("categories", [])) != list(CATEGORIES):
        raise MapFileError(f"{src}: categories {doc.get('categories')} differ from ours")
    beliefs: dict[int, RoomBelief] = {}
    try:
        for room in doc["rooms"]:
            if room["distribution"] is None:
                continue
            obs = tuple(
                PlaceObservation(
                    Pose2D(o["pose"]["x"], o["pose"]["y"], o["pose"]["yaw"]),
                    np.asarray(o["probabilities"], dtype=np.float64),
                )
                for o in room["observations"]
            )
            dist = np.asarray([room["distribution"][c] for c in CATEGORIES], dtype=np.float64)
            beliefs[int(room["id"])] = RoomBelief(int(room["id"]), dist, obs)
    except (KeyError, TypeError, ValueError) as err:
        raise MapFileError(f"{src}: malformed room entry ({err!r})") from err
    return beliefs
