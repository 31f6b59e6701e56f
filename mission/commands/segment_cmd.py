"""`semantic-explorer segment MAP --out DIR [--truth GT.png]`: cut a map into rooms, and score
the rooms against a ground truth with ipa_room_segmentation's measure."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from mapping.errors import MapFileError, MappingError
from mapping.geometry import GridGeometry
from mapping.rooms import (
    ground_truth_rooms,
    room_bboxes_m,
    score_segmentation,
    segment_rooms,
)

FLOORPLAN_RESOLUTION_M = 0.05
FREE_ABOVE = 250
"""Floor-plan images: grey > 250 is free (ipa's threshold; some plans use 254), the rest is
wall or unknown."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `segment` command."""
    seg = subparsers.add_parser("segment", help="segment a map into rooms (rooms.png, rooms.json)")
    seg.add_argument("map", help="a map.yaml or a floor-plan image (0 wall, 255 free)")
    seg.add_argument("--out", required=True, help="output folder")
    seg.add_argument("--truth", help="ground-truth room image; writes score.json")
    seg.add_argument(
        "--resolution",
        type=float,
        default=FLOORPLAN_RESOLUTION_M,
        help="metres per pixel of an image MAP (default 0.05; a map.yaml states its own)",
    )
    seg.set_defaults(func=_run)


def read_grey_image(path: Path) -> np.ndarray:
    """(H, W) uint8 grey pixels of an 8-bit grey, RGB or RGBA image, row 0 at the top.

    RGBA must be opaque-agnostic grey data: the alpha channel is ignored. Other modes
    (16-bit, 2-channel, float) raise MapFileError naming the mode.
    """
    raw = np.fromfile(path, dtype=np.uint8) if path.is_file() else None
    if raw is None:
        raise MapFileError(f"{path}: no such image file")
    if raw.size == 0:
        raise MapFileError(f"{path}: an empty file, not an image")
    img = cv2.imdecode(raw, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise MapFileError(f"{path}: not an image OpenCV can decode")
    if img.dtype != np.uint8:
        raise MapFileError(f"{path}: expected an 8-bit image, got dtype {img.dtype}")
    if img.ndim == 2:
        return img
    if img.ndim == 3 and img.shape[2] in (3, 4):
        return np.rint(img[..., :3].astype(np.float64).mean(axis=2)).astype(np.uint8)
    raise MapFileError(f"{path}: expected a grey, RGB or RGBA image, got shape {img.shape}")


def load_free_space(path: Path, resolution_m: float) -> tuple[np.ndarray, GridGeometry]:
    """(free (H, W) bool with row 0 at the smallest y, geometry) of a map.yaml or an image."""
    if path.suffix.lower() in (".yaml", ".yml"):
        from mapping.map_files import load_map

        m = load_map(path)
        return m.free_mask(), m.geometry
    if not (np.isfinite(resolution_m) and resolution_m > 0.0):
        raise MappingError(f"--resolution {resolution_m} must be > 0")
    grey = read_grey_image(path)
    geo = GridGeometry(resolution_m, 0.0, 0.0, grey.shape[1], grey.shape[0])
    return (grey > FREE_ABOVE)[::-1].copy(), geo


def colour_labels(labels_north_up: np.ndarray, seed: int = 7) -> np.ndarray:
    """(H, W, 3) uint8 BGR: a distinct random colour per label, black for 0."""
    rng = np.random.default_rng(seed)
    lut = rng.integers(40, 256, size=(int(labels_north_up.max(initial=0)) + 1, 3), dtype=np.int64)
    lut[0] = 0
    return lut.astype(np.uint8)[labels_north_up]


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    free, geo = load_free_space(Path(args.map), args.resolution)
    if not free.any():
        raise MappingError(
            f"{args.map}: no free space to segment (free is grey > {FREE_ABOVE} in an image, "
            "or below free_thresh in a map.yaml)"
        )
    labels = segment_rooms(free, geo.resolution_m)
    north_up = labels[::-1]
    truth_rooms = None
    if args.truth:
        gt = read_grey_image(Path(args.truth))
        if gt.shape != north_up.shape:
            raise MappingError(
                f"ground truth {args.truth} is {gt.shape[1]}x{gt.shape[0]} px, the map is "
                f"{north_up.shape[1]}x{north_up.shape[0]}"
            )
        truth_rooms = ground_truth_rooms(gt > FREE_ABOVE)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise MapFileError(f"{out}: cannot create the output folder ({err})") from err
    if not cv2.imwrite(str(out / "rooms.png"), colour_labels(north_up)):
        raise MapFileError(f"{out / 'rooms.png'}: could not write")
    boxes = room_bboxes_m(labels, geo.resolution_m, geo.origin_x_m, geo.origin_y_m)
    areas = np.bincount(labels.ravel(), minlength=len(boxes) + 1)
    doc = {
        "map": str(args.map),
        "resolution_m": geo.resolution_m,
        "origin_m": [geo.origin_x_m, geo.origin_y_m],
        "size_cells": [geo.width, geo.height],
        "rooms": [
            {
                "id": rid,
                "bbox_m": [round(v, 4) for v in box],
                "area_m2": round(float(areas[rid]) * geo.resolution_m**2, 4),
            }
            for rid, box in sorted(boxes.items())
        ],
    }
    (out / "rooms.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    if truth_rooms is not None:
        score = score_segmentation(north_up, truth_rooms)
        (out / "score.json").write_text(json.dumps(score.as_dict(), indent=1) + "\n")
        print(
            f"precision_micro {score.precision_micro:.3f}  recall_micro {score.recall_micro:.3f}  "
            f"precision_macro {score.precision_macro:.3f}  recall_macro {score.recall_macro:.3f}  "
            f"({score.n_segments} segments, {score.n_rooms} rooms)"
        )
    else:
        print(f"{len(boxes)} rooms written to {out}")
    return 0
