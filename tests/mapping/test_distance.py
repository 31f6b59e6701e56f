"""The shared distance transform: scipy's exact values, from OpenCV's transform."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

from mapping.distance import distance_to_false
from mapping.errors import MappingError


def test_equals_scipy_on_real_plans_and_noise(shared_data: Path) -> None:
    rng = np.random.default_rng(0)
    masks = [
        cv2.imread(str(shared_data / "floorplans" / f"{name}.png"), cv2.IMREAD_GRAYSCALE) > 200
        for name in ("office_c", "Freiburg52_scan", "lab_d_scan")
    ]
    masks += [rng.random((200, 300)) > q for q in (0.5, 0.99, 0.9999)]
    for mask in masks:
        got = distance_to_false(mask)
        assert got.dtype == np.float64
        assert np.array_equal(got, ndimage.distance_transform_edt(mask))


def test_edge_cases() -> None:
    assert np.all(distance_to_false(np.ones((4, 5), bool)) == np.inf)
    assert np.all(distance_to_false(np.zeros((4, 5), bool)) == 0.0)
    one_gap = np.ones((1, 7), bool)
    one_gap[0, 0] = False
    assert distance_to_false(one_gap).tolist() == [[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]]


@pytest.mark.parametrize(
    "bad", [np.ones((3, 3), np.uint8), np.ones((2, 3, 3), bool)], ids=["uint8", "3-D"]
)
def test_bad_masks_are_refused(bad: np.ndarray) -> None:
    with pytest.raises(MappingError, match="2-D bool mask"):
        distance_to_false(bad)
