"""The ORB stitcher recovers the seams of views cut from a known 360° strip."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from perception.cylindrical import view_from_strip
from perception.errors import PerceptionError, SensorDataError, StitchingError
from perception.sensors import CameraIntrinsics
from perception.stitching import (
    Panorama,
    ShiftEstimate,
    StitchSettings,
    close_loop,
    estimate_shift,
    orb_rejection,
    panorama_order,
    stitch_views,
)
from perception.views import view_yaws_rad

K = CameraIntrinsics.from_fov(320, 240, 58.0)
STRIP_WIDTH = 1814  # ≈ 2π·fx: the strip is sampled about 1:1
STRIP_AXIS_ROW = 150.0


def scene_strip(
    rng: np.random.Generator, width: int = STRIP_WIDTH, height: int = 300
) -> np.ndarray:
    """A 360° strip drawn from shapes, lines, text and noise on a shaded wall."""
    base = rng.integers(60, 200, 3).astype(np.float32)
    shade = np.linspace(0.7, 1.1, height, dtype=np.float32)[:, None, None]
    strip = np.ascontiguousarray(np.broadcast_to(base * shade, (height, width, 3)).astype(np.uint8))
    for _ in range(160):
        colour = tuple(int(v) for v in rng.integers(0, 256, 3))
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        kind = int(rng.integers(0, 4))
        if kind == 0:
            corner = (x + int(rng.integers(8, 70)), y + int(rng.integers(8, 70)))
            cv2.rectangle(strip, (x, y), corner, colour, -1)
        elif kind == 1:
            cv2.circle(strip, (x, y), int(rng.integers(4, 30)), colour, -1)
        elif kind == 2:
            end = (x + int(rng.integers(-80, 80)), y + int(rng.integers(-80, 80)))
            cv2.line(strip, (x, y), end, colour, int(rng.integers(1, 4)))
        else:
            text = "".join(chr(int(c)) for c in rng.integers(65, 91, 5))
            scale = float(rng.uniform(0.4, 1.2))
            cv2.putText(strip, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 2)
    noise = rng.integers(-12, 13, strip.shape)
    return np.clip(strip.astype(np.int16) + noise, 0, 255).astype(np.uint8)


def cut_views(strip: np.ndarray, yaws_rad: np.ndarray) -> list[np.ndarray]:
    return [view_from_strip(strip, STRIP_AXIS_ROW, K.fy, K, float(yaw)) for yaw in yaws_rad]


def true_shift_px(yaws_rad: np.ndarray, left: int, right: int) -> float:
    return K.fx * ((yaws_rad[left] - yaws_rad[right]) % (2.0 * math.pi))


def strip_as_panorama(strip: np.ndarray, panorama: Panorama, yaw0_rad: float) -> np.ndarray:
    """The strip resampled onto the panorama's pixels, view 0's axis at azimuth yaw0_rad."""
    h, w = panorama.image.shape[:2]
    cols = np.arange(w, dtype=np.float64)
    azimuth = yaw0_rad - (cols - panorama.view_axis_col[0]) / panorama.px_per_rad
    strip_cols = np.mod(-azimuth * strip.shape[1] / (2.0 * math.pi), strip.shape[1])
    rows = STRIP_AXIS_ROW + (np.arange(h) - panorama.view_axis_row[0]) / panorama.fy * K.fy
    map_x = np.broadcast_to(strip_cols.astype(np.float32), (h, w)).copy()
    map_y = np.broadcast_to(rows.astype(np.float32)[:, None], (h, w)).copy()
    return cv2.remap(strip, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)


def mean_abs_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(float) - b.astype(float)).mean())


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_refined_seams_recover_the_true_offsets(seed: int) -> None:
    rng = np.random.default_rng(seed)
    strip = scene_strip(rng)
    prior = view_yaws_rad()
    truth = prior + np.radians(rng.uniform(-1.5, 1.5, prior.size))
    panorama = stitch_views(cut_views(strip, truth), K, prior)

    assert panorama.view_order == (0, 7, 6, 5, 4, 3, 2, 1)
    assert sum(not seam.fallback for seam in panorama.seams) >= 6  # ORB did the work
    for seam in panorama.seams:
        expected = true_shift_px(truth, seam.left_view, seam.right_view)
        assert abs(seam.dx_px - expected) <= 1.0, seam
        assert abs(seam.dy_px) <= 1.0, seam
        if not seam.fallback:
            assert seam.measured_dx_px is not None
            assert abs(seam.measured_dx_px - expected) <= 1.0, seam
            assert seam.inliers >= StitchSettings().min_inliers
    assert sum(seam.dx_px for seam in panorama.seams) == pytest.approx(2.0 * math.pi * K.fx)
    # The panorama is the strip itself, seen from view 0's true heading.
    expected_image = strip_as_panorama(strip, panorama, float(truth[0]))
    assert mean_abs_diff(panorama.image, expected_image) < 4.0
    assert panorama.image.shape[0] >= 200 and panorama.image.shape[1] == round(2 * math.pi * K.fx)


def test_known_mode_places_views_exactly() -> None:
    strip = scene_strip(np.random.default_rng(7))
    yaws = view_yaws_rad(start_yaw_rad=0.3)
    panorama = stitch_views(cut_views(strip, yaws), K, yaws, mode="known")

    assert panorama.mode == "known" and panorama.n_fallback == 0
    for seam in panorama.seams:
        assert seam.dx_px == pytest.approx(K.fx * math.pi / 4.0, abs=1e-9)
        assert seam.dy_px == 0.0 and seam.matches == 0 and seam.measured_dx_px is None
    assert panorama.loop_residual_px == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(
        np.diff(panorama.view_axis_col[list(panorama.view_order)]),
        panorama.px_per_rad * math.pi / 4.0,
    )
    expected_image = strip_as_panorama(strip, panorama, 0.3)
    aligned = mean_abs_diff(panorama.image, expected_image)
    misplaced = mean_abs_diff(panorama.image, np.roll(expected_image, 2, axis=1))
    assert aligned < 4.0
    assert misplaced > 2.0 * aligned


def test_a_blank_wall_seam_falls_back_and_the_loop_closure_fixes_it() -> None:
    rng = np.random.default_rng(4)
    strip = scene_strip(rng)
    prior = view_yaws_rad()
    truth = prior + np.radians(rng.uniform(-1.0, 1.0, prior.size))
    # Paint a plain wall over the overlap of views 3 and 2 (azimuth ≈ 112.5°).
    centre = int(round(-math.radians(112.5) * STRIP_WIDTH / (2 * math.pi))) % STRIP_WIDTH
    strip[:, centre - 90 : centre + 90] = (128, 120, 110)
    panorama = stitch_views(cut_views(strip, truth), K, prior)

    wall = next(s for s in panorama.seams if (s.left_view, s.right_view) == (3, 2))
    assert wall.fallback and wall.method == "prior"
    assert wall.measured_dx_px is None and wall.inliers == 0
    assert "inliers <" in wall.reason and "texture std" in wall.reason  # ORB, then ZNCC
    others = [s for s in panorama.seams if s is not wall]
    assert all(not s.fallback for s in others)
    # The other seven seams are measured, so the loop residual is exactly the wall seam's.
    for seam in panorama.seams:
        assert abs(seam.dx_px - true_shift_px(truth, seam.left_view, seam.right_view)) <= 1.0


def test_an_all_black_view_falls_back_with_the_reason() -> None:
    strip = scene_strip(np.random.default_rng(5))
    yaws = view_yaws_rad()
    views = cut_views(strip, yaws)
    views[3] = np.zeros_like(views[3])
    panorama = stitch_views(views, K, yaws)

    assert panorama.blank_views == (3,)
    touching = [s for s in panorama.seams if 3 in (s.left_view, s.right_view)]
    assert len(touching) == 2
    for seam in touching:
        assert seam.fallback and "view 3 is blank" in seam.reason
    for seam in panorama.seams:
        if seam not in touching:
            assert "blank" not in seam.reason
    assert sum(s.dx_px for s in panorama.seams) == pytest.approx(2 * math.pi * K.fx)


def test_all_blank_views_give_the_known_placement() -> None:
    views = [np.full((240, 320, 3), 90, np.uint8) for _ in range(8)]
    orb = stitch_views(views, K)
    known = stitch_views(views, K, mode="known")
    assert orb.n_fallback == 8 and orb.blank_views == tuple(range(8))
    assert [s.dx_px for s in orb.seams] == pytest.approx([s.dx_px for s in known.seams])
    assert (orb.image == 90).all()


def test_a_stacked_array_of_views_is_accepted() -> None:
    strip = scene_strip(np.random.default_rng(6))
    views = np.stack(cut_views(strip, view_yaws_rad()))
    panorama = stitch_views(views, K, mode="known")
    assert panorama.image.dtype == np.uint8 and panorama.image.ndim == 3


def _views(n: int = 8) -> list[np.ndarray]:
    return [np.zeros((240, 320, 3), np.uint8) for _ in range(n)]


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [
        (lambda: (_views(7), None), StitchingError, "expected 8 views, got 7"),
        (lambda: (_views(8), view_yaws_rad(7)), StitchingError, "8 views but 7 yaws"),
        (lambda: (_views(8), np.zeros(8)), StitchingError, "share a yaw"),
        (lambda: (_views(4), view_yaws_rad(4)), StitchingError, "overlap by"),
        (
            lambda: (_views(8)[:7] + [np.zeros((240, 321, 3), np.uint8)], None),
            StitchingError,
            r"view 7 has shape \(240, 321, 3\)",
        ),
        (
            lambda: (_views(7) + [np.zeros((240, 320, 3), np.float32)], None),
            SensorDataError,
            "view 7 must be uint8",
        ),
        (
            lambda: (_views(7) + [np.zeros((240, 320), np.uint8)], None),
            SensorDataError,
            r"view 7 must have shape \(H, W, 3\)",
        ),
        (
            lambda: ([np.zeros((480, 640, 3), np.uint8)] * 8, None),
            SensorDataError,
            "intrinsics give",
        ),
        (lambda: (np.zeros((240, 320, 3), np.uint8), None), StitchingError, "sequence"),
    ],
)
def test_bad_input_raises_a_clear_error(
    make: Callable[[], tuple[Any, Any]], error: type[Exception], message: str
) -> None:
    views, yaws = make()
    with pytest.raises(error, match=message) as caught:
        stitch_views(views, K, yaws)
    assert isinstance(caught.value, PerceptionError)


def test_an_unknown_mode_raises() -> None:
    with pytest.raises(StitchingError, match="'sift'"):
        stitch_views(_views(), K, mode="sift")  # type: ignore[arg-type]


def test_translation_ransac_ignores_outliers() -> None:
    rng = np.random.default_rng(0)
    good = np.array([226.4, -0.3]) + rng.normal(0.0, 0.3, (30, 2))
    bad = np.column_stack([rng.uniform(205, 250, 40), rng.uniform(-6, 6, 40)])
    estimate = estimate_shift(np.vstack([good, bad]), StitchSettings())
    assert estimate is not None
    assert estimate.dx_px == pytest.approx(226.4, abs=0.25)
    assert estimate.dy_px == pytest.approx(-0.3, abs=0.25)
    assert 25 <= estimate.inliers <= 36
    assert estimate_shift(np.zeros((0, 2)), StitchSettings()) is None


@given(
    dx=st.lists(st.floats(200.0, 250.0), min_size=8, max_size=8),
    fallback=st.lists(st.booleans(), min_size=8, max_size=8),
)
def test_close_loop_sums_to_the_circumference(dx: list[float], fallback: list[bool]) -> None:
    flags = np.array(fallback)
    closed, dy, residual, _ = close_loop(np.array(dx), np.zeros(8), flags, 1813.6)
    assert closed.sum() == pytest.approx(1813.6)
    assert residual == pytest.approx(1813.6 - sum(dx))
    if flags.any():
        np.testing.assert_array_equal(closed[~flags], np.array(dx)[~flags])
    np.testing.assert_allclose(dy, 0.0, atol=1e-9)


@given(st.lists(st.floats(-10.0, 10.0), min_size=2, max_size=12, unique=True))
def test_panorama_order_is_a_permutation_whose_seams_sum_to_a_turn(yaws: list[float]) -> None:
    wrapped = np.mod(np.array(yaws), 2 * math.pi)
    if np.min(np.diff(np.sort(wrapped))) < 1e-6 or (2 * math.pi - np.ptp(wrapped)) < 1e-6:
        return  # two yaws coincide on the circle
    order, seam_rad = panorama_order(np.array(yaws))
    assert order[0] == 0 and sorted(order.tolist()) == list(range(len(yaws)))
    assert seam_rad.sum() == pytest.approx(2 * math.pi)
    assert (seam_rad > 0).all()


def test_zncc_refines_the_seams_where_orb_is_refused() -> None:
    rng = np.random.default_rng(8)
    strip = scene_strip(rng)
    prior = view_yaws_rad()
    truth = prior + np.radians(rng.uniform(-1.0, 1.0, prior.size))
    no_orb = StitchSettings(min_inliers=100_000)
    panorama = stitch_views(cut_views(strip, truth), K, prior, settings=no_orb)
    dense = [s for s in panorama.seams if s.method == "zncc"]
    assert len(dense) >= 6
    for seam in dense:
        assert not seam.fallback and seam.zncc is not None and seam.zncc >= 0.95
        assert seam.measured_dx_px is not None
        expected = true_shift_px(truth, seam.left_view, seam.right_view)
        assert abs(seam.measured_dx_px - expected) <= 1.0, seam
    without = stitch_views(
        cut_views(strip, truth),
        K,
        prior,
        settings=StitchSettings(min_inliers=100_000, dense_refine=False),
    )
    assert without.n_fallback == 8 and all(s.method == "prior" for s in without.seams)


def test_orb_consensus_is_refused_when_weak_or_ambiguous() -> None:
    settings = StitchSettings()
    assert orb_rejection(None, 0, settings) == "0 inliers < 8"
    assert orb_rejection(ShiftEstimate(226.0, 0.0, 40, 3), 60, settings) is None
    assert "of 125 matches" in str(orb_rejection(ShiftEstimate(226.0, 0.0, 12, 0), 125, settings))
    assert "ambiguous" in str(orb_rejection(ShiftEstimate(226.0, 0.0, 20, 15), 40, settings))


def test_a_repeated_pattern_reports_a_rival_shift() -> None:
    rng = np.random.default_rng(1)
    first = np.array([226.0, 0.0]) + rng.normal(0.0, 0.2, (20, 2))
    rival = np.array([216.0, 0.0]) + rng.normal(0.0, 0.2, (18, 2))
    estimate = estimate_shift(np.vstack([first, rival]), StitchSettings())
    assert estimate is not None
    assert estimate.dx_px == pytest.approx(226.0, abs=0.2)
    assert estimate.inliers == 20 and estimate.runner_up == 18
