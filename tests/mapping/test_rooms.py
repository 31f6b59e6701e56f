"""Room segmentation: synthetic rooms, ipa's measure by hand, and the shared floor plans."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from mapping.errors import MappingError
from mapping.rooms import ground_truth_rooms, score_segmentation, segment_rooms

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
