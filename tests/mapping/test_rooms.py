"""Room segmentation: synthetic rooms, ipa's measure by hand, and the shared floor plans."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

from mapping.errors import MappingError
from mapping.rooms import (
    RoomSegmentationParams,
    _hierarchical_seeds,
    ground_truth_rooms,
    grow_parts,
    room_distance_m,
    score_segmentation,
    segment_rooms,
    split_room,
)

PLANS = (
    "Freiburg52_scan", "Freiburg79_scan", "lab_a_scan", "lab_b_scan", "lab_c_scan",
    "lab_d_scan", "office_a", "office_b", "office_c", "office_d",
)  # fmt: skip


def _two_rooms() -> np.ndarray:
    """Two 4 m x 4 m rooms joined by a 0.9 m door, 0.05 m cells."""
    free = np.zeros((100, 180), bool)
    free[10:90, 10:90] = True
    free[10:90, 92:172] = True
    free[41:59, 90:92] = True
    return free


def test_two_rooms_split_at_the_door() -> None:
    free = _two_rooms()
    labels = segment_rooms(free, 0.05)
    assert labels.dtype == np.int32
    assert set(np.unique(labels)) == {0, 1, 2}
    assert np.all(labels[~free] == 0) and np.all(labels[free] > 0)
    assert len(np.unique(labels[10:90, 10:85])) == 1
    assert labels[50, 30] != labels[50, 150]


def test_an_empty_grid_has_no_rooms() -> None:
    for shape in ((0, 0), (3, 0)):  # a growing grid before its first scan
        rooms = segment_rooms(np.zeros(shape, dtype=bool), 0.05)
        assert rooms.shape == shape and rooms.dtype == np.int32


def test_small_room_off_a_corridor_is_its_own_room() -> None:
    # A 2 m x 10 m corridor and, behind a 0.1 m wall and a 0.8 m door, a 2.0 m x 2.4 m
    # washroom: its core beyond the door's half width is under 2 m², yet it is a room.
    free = np.zeros((160, 240), bool)
    free[20:60, 20:220] = True
    free[62:110, 100:140] = True
    free[60:62, 112:128] = True
    labels = segment_rooms(free, 0.05)
    assert labels[86, 120] != labels[40, 120]
    assert len(np.unique(labels[20:60, 20:220])) <= 2  # the door's cells may join the room
    assert len(np.unique(labels[25:55, 25:215])) == 1


def test_a_room_splits_at_its_door_with_a_smaller_core(
    corridor_with_offices: Callable[[int], np.ndarray],
) -> None:
    free = corridor_with_offices(1)
    dist = room_distance_m(free, 0.05)
    rooms = segment_rooms(free, 0.05, distance_m=dist)
    assert np.array_equal(rooms, segment_rooms(free, 0.05))
    assert set(np.unique(rooms)) == {0, 1}  # the coarse hierarchy keeps the office
    parts = split_room(dist, rooms == 1, 0.05, 0.35)
    assert set(np.unique(parts)) == {0, 1, 2}
    assert np.array_equal(parts > 0, rooms == 1)
    office, corridor = parts[58, 116], parts[20, 116]
    assert office != corridor
    assert (parts[42:74, 100:132] == office).all()
    assert (parts[5:37, 5:235] == corridor).all()
    # with the coarse core nothing splits
    assert np.array_equal(split_room(dist, rooms == 1, 0.05, 1.75), (rooms == 1).astype(np.int32))


def test_parts_grow_over_their_room_only(
    corridor_with_offices: Callable[[int], np.ndarray],
) -> None:
    free = corridor_with_offices(1)
    dist = room_distance_m(free, 0.05)
    room = free.copy()
    room[:, 200:] = False  # the far end of the corridor is another room
    markers = np.zeros(free.shape, np.int32)
    markers[20, 20] = 1
    markers[60, 116] = 2
    grown = grow_parts(dist, room, markers)
    assert (grown[~room] == 0).all() and (grown[room] > 0).all()
    assert (grown[42:74, 100:132] == 2).all() and (grown[5:37, 5:100] == 1).all()
    with pytest.raises(MappingError, match="must match"):
        grow_parts(dist[:10], room, markers)


def test_score_by_hand() -> None:
    gt = np.zeros((30, 30), np.int32)
    gt[:, :20] = 1
    gt[:, 20:] = 2
    seg = np.zeros_like(gt)
    seg[:, :15] = 1
    seg[:, 15:] = 2
    s = score_segmentation(seg, gt)
    # segment 1 (450 cells) inside room 1; segment 2 (450) overlaps room 2 by 300
    assert s.precision_micro == pytest.approx((1.0 + 300 / 450) / 2)
    assert s.precision_macro == pytest.approx((450 + 300) / 900)
    assert s.recall_micro == pytest.approx((450 / 600 + 300 / 300) / 2)
    assert s.recall_macro == pytest.approx((450 + 300) / 900)
    tiny = seg.copy()
    tiny[0, :5] = 3  # a segment of <= 100 cells is ignored, as in ipa
    assert score_segmentation(tiny, gt).n_segments == 2


def test_bad_inputs() -> None:
    with pytest.raises(MappingError, match=r"\(4, 4\).*\(5, 5\)"):
        score_segmentation(np.zeros((4, 4), int), np.zeros((5, 5), int))
    with pytest.raises(MappingError, match="uint8"):
        segment_rooms(np.zeros((5, 5), np.uint8), 0.05)
    with pytest.raises(MappingError, match="-0.05"):
        segment_rooms(np.zeros((5, 5), bool), -0.05)


def _scores(plan_dir: Path, suffix: str) -> tuple[float, float]:
    ps, rs = [], []
    for name in PLANS:
        grey = cv2.imread(str(plan_dir / f"{name}{suffix}.png"), cv2.IMREAD_GRAYSCALE)
        gt = cv2.imread(str(plan_dir / f"{name}_gt_segmentation.png"), cv2.IMREAD_GRAYSCALE)
        s = score_segmentation(segment_rooms(grey > 250, 0.05), ground_truth_rooms(gt > 250))
        ps.append(s.precision_macro)
        rs.append(s.recall_macro)
    return float(np.mean(ps)), float(np.mean(rs))


def test_shared_plans_without_furniture(shared_data: Path) -> None:
    p, r = _scores(shared_data / "floorplans", "")
    assert p >= 0.85 and r >= 0.85, (p, r)


def test_shared_plans_with_furniture(shared_data: Path) -> None:
    p, r = _scores(shared_data / "floorplans", "_furnitures")
    assert p >= 0.75 and r >= 0.75, (p, r)


def _reference_seeds(dist_m: np.ndarray, p: RoomSegmentationParams, cell_m2: float) -> np.ndarray:
    """The threshold hierarchy written out level by level: label the blobs in play again at
    every threshold (what `_hierarchical_seeds` computes in one union-find pass)."""
    eight = np.ones((3, 3), bool)
    thresholds = np.arange(p.min_threshold_m, p.max_threshold_m + 1e-9, p.threshold_step_m)
    min_core = max(1, int(round(p.split_min_core_m2 / cell_m2)))
    min_room = max(1, int(round(p.min_room_area_m2 / cell_m2)))

    def blobs(mask: np.ndarray, min_cells: int) -> list[np.ndarray]:
        lab, n = ndimage.label(mask, structure=eight)
        return [lab == i for i in range(1, n + 1) if np.count_nonzero(lab == i) >= min_cells]

    active = blobs(dist_m > thresholds[0], min_room)
    final: list[np.ndarray] = []
    for t in thresholds[1:]:
        next_active: list[np.ndarray] = []
        for blob in active:
            children = blobs((dist_m > t) & blob, min_core)
            if children:
                next_active += children
            else:
                final.append(blob)
        active = next_active
    seeds = np.zeros(dist_m.shape, np.int32)
    for i, blob in enumerate(final + active, start=1):
        seeds[blob] = i
    return seeds


def _same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two label images split the same cells into the same parts (numbers aside)."""
    if not np.array_equal(a > 0, b > 0):
        return False
    pairs = {(int(x), int(y)) for x, y in zip(a[a > 0], b[b > 0], strict=True)}
    return len(pairs) == len(np.unique(a[a > 0])) == len(np.unique(b[b > 0]))


def _distance_map(free: np.ndarray, res_m: float) -> np.ndarray:
    eroded = ndimage.binary_erosion(free, np.ones((3, 3), bool))
    return ndimage.distance_transform_edt(eroded) * res_m


@pytest.mark.parametrize("plan", ["Freiburg79_scan", "lab_a_scan", "office_a"])
def test_seeds_match_the_level_by_level_hierarchy_on_real_plans(
    shared_data: Path, plan: str
) -> None:
    free = cv2.imread(str(shared_data / "floorplans" / f"{plan}.png"), cv2.IMREAD_GRAYSCALE) > 200
    p = RoomSegmentationParams()
    dist = _distance_map(free, 0.05)
    seeds = _hierarchical_seeds(dist, p, 0.05 * 0.05)
    assert seeds.max() >= 10  # rooms found, not an empty answer on both sides
    assert _same_partition(seeds, _reference_seeds(dist, p, 0.05 * 0.05))


def test_seeds_match_the_level_by_level_hierarchy_on_random_rooms() -> None:
    rng = np.random.default_rng(3)
    p = RoomSegmentationParams()
    for _ in range(5):
        free = np.zeros((120, 160), bool)
        for _ in range(6):  # overlapping rectangles: rooms, corridors and narrow necks
            r, c = rng.integers(0, 100), rng.integers(0, 140)
            free[r : r + rng.integers(8, 60), c : c + rng.integers(8, 60)] = True
        free &= rng.random(free.shape) > 0.002  # specks of clutter
        dist = _distance_map(free, 0.05)
        assert _same_partition(
            _hierarchical_seeds(dist, p, 0.0025), _reference_seeds(dist, p, 0.0025)
        )
