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

from mapping.errors import MapFileError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import PNG_FAST, write_atomic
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


MAP_PX = 1200
"""Longer side [px] the map is scaled to in the picture: by a whole factor up (at most 8 px a
cell) or down."""
_FONT = cv2.FONT_HERSHEY_SIMPLEX
_INK = (0, 0, 0)
_PATH_RGB = (220, 20, 60)
_MARGIN = (56, 28, 190, 44)
"""Picture margins (left, top, right, bottom) [px]: tick labels left and below, the legend
on the right."""
_LEGEND_ROW_PX = 22
"""Height of one legend entry [px]; the legend starts 8 px below the map's top edge."""


def render_semantic_map(
    free: np.ndarray,
    occupied: np.ndarray,
    geometry: GridGeometry,
    rooms: np.ndarray,
    beliefs: dict[int, RoomBelief],
    path_xy_m: np.ndarray | None = None,
    categories: np.ndarray | None = None,
) -> np.ndarray:
    """(h, w, 3) uint8 RGB picture of the semantic map, north up, axes in metres.

    free, occupied: (H, W) bool; rooms: (H, W) int room ids; path_xy_m: (N, 2) [m] or None.
    categories: (H, W) int painted category per cell (mapping.semantic.paint_categories, −1
    none); when given it colours the cells (doorway zones included) instead of each room's
    belief label. The map's longer side is scaled towards MAP_PX px (a cell at most 8 px),
    with `_MARGIN` round it for the axes and the legend (the categories, robot path, places).
    Drawn with OpenCV: about 20 ms for a 56 × 34 m map (the mission redraws it after every
    place).
    """
    if categories is None:
        categories = np.full(geometry.shape, -1, dtype=np.int16)
        for rid, belief in beliefs.items():
            categories[rooms == rid] = CATEGORIES.index(belief.label)
    base = np.full((*geometry.shape, 3), 170, dtype=np.uint8)
    base[free] = _TINTS[np.clip(categories[free].astype(np.int64) + 1, 0, len(CATEGORIES))]
    base[occupied] = 0
    if base.size == 0:  # nothing mapped yet: a one-cell unknown map beside the legend
        base = np.full((1, 1, 3), 170, dtype=np.uint8)
    h, w = base.shape[:2]
    longer = max(h, w)
    scale = (
        float(min(8, max(1, MAP_PX // longer))) if longer <= MAP_PX else 1.0 / -(-longer // MAP_PX)
    )
    map_img = cv2.resize(
        base[::-1],
        (max(1, round(w * scale)), max(1, round(h * scale))),
        interpolation=cv2.INTER_NEAREST if scale >= 1.0 else cv2.INTER_AREA,
    )
    left, top, right, bottom = _MARGIN
    mh, mw = map_img.shape[:2]
    legend_h = 8 + _LEGEND_ROW_PX * (len(CATEGORIES) + 2)
    picture = np.full((top + max(mh, legend_h) + bottom, left + mw + right, 3), 255, np.uint8)
    picture[top : top + mh, left : left + mw] = map_img
    px_per_m = scale / geometry.resolution_m

    def to_px(xy_m: np.ndarray) -> np.ndarray:
        col = left + (xy_m[:, 0] - geometry.origin_x_m) * px_per_m
        row = top + mh - (xy_m[:, 1] - geometry.origin_y_m) * px_per_m
        return np.round(np.stack([col, row], axis=1)).astype(np.int32)

    if path_xy_m is not None and len(path_xy_m) > 1:
        cv2.polylines(
            picture, [to_px(np.asarray(path_xy_m, np.float64))], False, _PATH_RGB, 1, cv2.LINE_AA
        )
    places = [o for b in beliefs.values() for o in b.observations]
    if places:
        for col, row in to_px(np.array([[o.pose.x_m, o.pose.y_m] for o in places])):
            cv2.circle(picture, (int(col), int(row)), 4, (255, 255, 255), -1, cv2.LINE_AA)
            cv2.circle(picture, (int(col), int(row)), 4, _INK, 1, cv2.LINE_AA)
    _axes(picture, geometry, (left, top, mw, mh), px_per_m)
    _legend(picture, left + mw + 16, top + 8)  # 8 px down, as legend_h counts
    return picture


def _axes(
    picture: np.ndarray, geometry: GridGeometry, box: tuple[int, int, int, int], px_per_m: float
) -> None:
    """A frame round the map at box (left, top, width, height) [px], ticks labelled in metres
    at a round spacing at least 60 px apart, and the axis names."""
    left, top, mw, mh = box
    cv2.rectangle(picture, (left - 1, top - 1), (left + mw, top + mh), _INK, 1)
    step = next((s for s in (1, 2, 5, 10, 20, 50, 100) if s * px_per_m >= 60), 200)
    x0, y0 = geometry.origin_x_m, geometry.origin_y_m
    for x in np.arange(np.ceil(x0 / step) * step, x0 + mw / px_per_m + 1e-9, step):
        col = int(round(left + (x - x0) * px_per_m))
        cv2.line(picture, (col, top + mh), (col, top + mh + 4), _INK, 1)
        cv2.putText(
            picture, f"{x + 0.0:g}", (col - 8, top + mh + 18), _FONT, 0.4, _INK, 1, cv2.LINE_AA
        )
    for y in np.arange(np.ceil(y0 / step) * step, y0 + mh / px_per_m + 1e-9, step):
        row = int(round(top + mh - (y - y0) * px_per_m))
        cv2.line(picture, (left - 5, row), (left - 1, row), _INK, 1)
        cv2.putText(picture, f"{y + 0.0:g}", (4, row + 4), _FONT, 0.4, _INK, 1, cv2.LINE_AA)
    cv2.putText(
        picture, "x [m]", (left + mw // 2 - 14, top + mh + 36), _FONT, 0.45, _INK, 1, cv2.LINE_AA
    )
    cv2.putText(picture, "y [m]", (4, 16), _FONT, 0.45, _INK, 1, cv2.LINE_AA)


def _legend(picture: np.ndarray, x: int, y: int) -> None:
    """The categories' colours, the robot path and the places, top-down from (x, y) [px]."""
    for k, category in enumerate(CATEGORIES):
        row = y + _LEGEND_ROW_PX * k
        cv2.rectangle(picture, (x, row), (x + 16, row + 12), CATEGORY_COLOURS[category], -1)
        cv2.putText(
            picture, display_name(category), (x + 24, row + 11), _FONT, 0.45, _INK, 1, cv2.LINE_AA
        )
    row = y + _LEGEND_ROW_PX * len(CATEGORIES)
    cv2.line(picture, (x, row + 6), (x + 16, row + 6), _PATH_RGB, 2, cv2.LINE_AA)
    cv2.putText(picture, "robot path", (x + 24, row + 11), _FONT, 0.45, _INK, 1, cv2.LINE_AA)
    row += _LEGEND_ROW_PX
    cv2.circle(picture, (x + 8, row + 6), 4, _INK, 1, cv2.LINE_AA)
    cv2.putText(picture, "places", (x + 24, row + 11), _FONT, 0.45, _INK, 1, cv2.LINE_AA)


def save_semantic_map_png(path: str | os.PathLike[str], image_rgb: np.ndarray) -> Path:
    """Write an RGB picture from render_semantic_map as PNG (atomically: write_atomic)."""
    out = Path(path)
    ok, png = cv2.imencode(".png", np.ascontiguousarray(image_rgb[..., ::-1]), PNG_FAST)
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
    except (OSError, ValueError) as err:  # ValueError: bad JSON or not UTF-8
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
