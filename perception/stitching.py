"""The paper's ORB panorama stitcher: 8 views placed on a cylinder at their known yaws, each
seam refined by ORB + Hamming matching and a translation RANSAC, the 360° loop closed, blended.

Pipeline (each step a function that can be called or replaced alone): `check_views` →
`warp_to_cylinder` → `detect_features` → `match_seam` → `estimate_shift` (`orb_rejection`)
→ where ORB is refused, `dense_shift` (ZNCC, `dense_rejection`) → else the prior →
`close_loop` → `compose_panorama`. Panorama columns run clockwise (left to right as the
camera turns right), so a counter-clockwise sweep 0, 1, …, 7 appears as views 0, 7, 6, …, 1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import cv2
import numpy as np

from perception.cylindrical import (
    CylinderGeometry,
    WarpedImage,
    check_view_image,
    cylinder_geometry,
    project_to_cylinder,
    warp_to_cylinder,
)
from perception.errors import SensorDataError, StitchingError
from perception.sensors import CameraIntrinsics
from perception.views import N_VIEWS, view_yaws_rad

StitchMode = Literal["orb", "known"]


@dataclass(frozen=True)
class StitchSettings:
    """Tuning of the ORB stitcher, sized for a ~65 px warped overlap at 320×240.

    ORB's default 31 px patch and border would discard half the overlap, hence the small
    `patch_size`/`edge_threshold`, a low FAST threshold and few pyramid levels.
    Windows and tolerances are in warped pixels [px].
    """

    n_features: int = 1000
    """ORB features per view, shared by its two overlap bands."""
    scale_factor: float = 1.2
    n_levels: int = 3
    patch_size: int = 11
    edge_threshold: int = 6
    fast_threshold: int = 8
    ratio: float = 0.85
    """Lowe ratio: best Hamming distance below ratio × second best, within the window."""
    search_dx_px: float = 24.0
    """Half width of the window around the prior horizontal shift (≈ ±4.8° at 320×240)."""
    search_dy_px: float = 6.0
    """Half height of the window around zero vertical shift (camera tilt, roll)."""
    inlier_tol_px: float = 1.5
    min_inliers: int = 8
    min_inlier_ratio: float = 0.2
    """Least fraction of the window's matches that must agree on the shift."""
    max_runner_up_ratio: float = 0.5
    """A rival shift with more than this fraction of the best's inliers makes it ambiguous."""
    blank_std: float = 2.0
    """A view whose grey-level standard deviation is below this is blank (no features)."""
    min_overlap_px: float = 16.0
    """Neighbours whose prior overlap is narrower than this cannot be stitched."""
    clahe_clip: float = 4.0
    """CLAHE clip limit applied to the grey image before ORB (0 disables): rendered and real
    indoor walls are faint, and local contrast equalisation lets FAST fire on them."""
    dense_refine: bool = True
    """Where ORB fails, try normalised cross-correlation (ZNCC) of the overlap bands before
    falling back to the prior."""
    dense_search_dx_px: float = 12.0
    dense_search_dy_px: int = 4
    dense_min_zncc: float = 0.95
    dense_min_std: float = 4.0
    """Least grey-level standard deviation of the correlated band (texture)."""
    dense_min_uniqueness: float = 0.02
    """Least margin of the ZNCC peak over the best score more than 4 px away."""

    def __post_init__(self) -> None:
        if self.min_inliers < 2:
            raise StitchingError(f"min_inliers {self.min_inliers} must be >= 2")
        if not 0.0 < self.ratio <= 1.0:
            raise StitchingError(f"ratio {self.ratio} not in (0, 1]")
        if self.search_dx_px <= 0.0 or self.search_dy_px < 0.0 or self.inlier_tol_px <= 0.0:
            raise StitchingError(
                f"search window ({self.search_dx_px}, {self.search_dy_px}) px and tolerance "
                f"{self.inlier_tol_px} px must be positive"
            )
        if self.dense_search_dx_px < 1.0 or self.dense_search_dy_px < 0:
            raise StitchingError(
                f"ZNCC search window ({self.dense_search_dx_px}, {self.dense_search_dy_px}) px "
                "must be at least 1 px wide and not negative in height"
            )


@dataclass(frozen=True)
class SeamDiagnostics:
    """One seam between `left_view` and the view to its right, `right_view` (view indices).

    `prior_dx_px`: shift of the right view's axis from the left's, fx·Δyaw [px].
    `measured_dx_px`, `measured_dy_px`: what ORB + RANSAC or ZNCC found (None for the prior).
    `dx_px`, `dy_px`: the shift used, after the loop closure spread its residual.
    `keypoints`: ORB keypoints in the left and right view's overlap bands; `matches`: matches
    within the search window passing the ratio test; `inliers`: RANSAC inliers (0 unless
    method is "orb").
    `method`: "orb" (feature matches), "zncc" (dense correlation where ORB failed),
    "prior" (the yaws: refinement failed) or "known" (known mode). `fallback` is
    method == "prior"; `reason` says why. `zncc`: the correlation peak when it was tried.
    """

    left_view: int
    right_view: int
    prior_dx_px: float
    measured_dx_px: float | None
    measured_dy_px: float | None
    dx_px: float
    dy_px: float
    keypoints: tuple[int, int]
    matches: int
    inliers: int
    fallback: bool
    reason: str
    method: str = "orb"
    zncc: float | None = None


@dataclass(frozen=True, eq=False)
class Panorama:
    """A stitched 360° panorama, cropped to the rows every column covers.

    image: (H, W, 3) uint8, RGB as given, W = round(2π·fx) columns spanning exactly 360°.
    Column c looks (c - view_axis_col[k]) / px_per_rad [rad] clockwise (to the right) of
    view k's optical axis; row r at height ratio (r - view_axis_row[k]) / fy. `view_axis_col`,
    `view_axis_row`: (n_views,) float64 by view index. `view_order`: view indices left to
    right; `seams[j]` joins `view_order[j]` and `view_order[j + 1]` (the last wraps to the
    first). `loop_residual_px`: 2π·fx minus the sum of the measured shifts, before closing.
    """

    image: np.ndarray
    mode: StitchMode
    view_order: tuple[int, ...]
    seams: tuple[SeamDiagnostics, ...]
    view_axis_col: np.ndarray
    view_axis_row: np.ndarray
    px_per_rad: float
    fy: float
    loop_residual_px: float
    loop_residual_dy_px: float
    blank_views: tuple[int, ...] = field(default=())

    @property
    def n_fallback(self) -> int:
        """How many seams use their prior shift."""
        return sum(seam.fallback for seam in self.seams)


@dataclass(frozen=True, eq=False)
class ViewFeatures:
    """ORB features of one warped view. points: (N, 2) float64 (x, y) warped px;
    descriptors: (N, 32) uint8; `left`/`right`: indices of those in the left/right band."""

    points: np.ndarray
    descriptors: np.ndarray
    left: np.ndarray
    right: np.ndarray


@dataclass(frozen=True)
class DenseEstimate:
    """A seam's shift from ZNCC of the overlap bands [px], the peak score, its margin over
    the best score more than 2 px away, the band's grey-level std, and whether the peak lies
    on the search window's edge (then the true shift may lie outside). Margin: the peak
    minus the best score more than 4 px away."""

    dx_px: float
    dy_px: float
    zncc: float
    uniqueness: float
    texture_std: float
    on_edge: bool


@dataclass(frozen=True)
class ShiftEstimate:
    """A seam's measured shift (right view relative to left) [px] and its support:
    `inliers`, and `runner_up`, the support of the best rival shift more than 3 tolerances
    away (high on repetitive texture, where the consensus is ambiguous)."""

    dx_px: float
    dy_px: float
    inliers: int
    runner_up: int = 0


def check_views(
    views: Sequence[np.ndarray] | np.ndarray,
    intrinsics: CameraIntrinsics,
    yaws_rad: Sequence[float] | np.ndarray | None,
) -> np.ndarray:
    """Validate the views and yaws; return the yaws as (n,) float64 [rad].

    Raises StitchingError for a wrong number of views or yaws and SensorDataError for a view
    that is not a (height, width, 3) uint8 array of the intrinsics' size.
    """
    if isinstance(views, np.ndarray) and views.ndim == 4:
        views = list(views)
    if isinstance(views, np.ndarray) or not isinstance(views, Sequence):
        described = (
            f"array of shape {views.shape}"
            if isinstance(views, np.ndarray)
            else (type(views).__name__)
        )
        raise StitchingError(
            f"views must be a sequence of (H, W, 3) images or an (n, H, W, 3) array, "
            f"got {described}"
        )
    yaws = view_yaws_rad(N_VIEWS) if yaws_rad is None else np.asarray(yaws_rad, dtype=float)
    if yaws.ndim != 1:
        raise StitchingError(f"yaws must be 1-D, got shape {yaws.shape}")
    if yaws_rad is None and len(views) != N_VIEWS:
        raise StitchingError(f"expected {N_VIEWS} views, got {len(views)}")
    if len(views) != yaws.size:
        raise StitchingError(f"got {len(views)} views but {yaws.size} yaws")
    if yaws.size < 2:
        raise StitchingError(f"a panorama needs at least 2 views, got {yaws.size}")
    if not np.all(np.isfinite(yaws)):
        raise StitchingError(f"yaws {yaws.tolist()} are not all finite")
    first = views[0]
    for i, view in enumerate(views):
        same_kind = isinstance(view, np.ndarray) and isinstance(first, np.ndarray)
        if same_kind and view.ndim == first.ndim == 3 and view.shape != first.shape:
            raise StitchingError(f"view {i} has shape {view.shape} but view 0 has {first.shape}")
        check_view_image(view, intrinsics, name=f"view {i}")
    return yaws


def panorama_order(yaws_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Views sorted left to right (clockwise from view 0) and the prior angle of each seam.

    Returns (order, seam_rad): order (n,) int view indices; seam_rad (n,) float64, the
    clockwise angle from view order[j] to order[j + 1] (wrapping), summing to 2π.
    Raises StitchingError when two views share a yaw.
    """
    two_pi = 2.0 * math.pi
    clockwise = np.mod(yaws_rad[0] - yaws_rad, two_pi)
    order = np.argsort(clockwise, kind="stable")
    positions = clockwise[order]
    seam_rad = np.diff(np.append(positions, two_pi))
    if np.min(seam_rad) <= 1e-9:
        j = int(np.argmin(seam_rad))
        raise StitchingError(
            f"views {int(order[j])} and {int(order[(j + 1) % order.size])} share a yaw"
        )
    return order, seam_rad


def _orb(settings: StitchSettings) -> cv2.ORB:
    return cv2.ORB.create(
        nfeatures=settings.n_features // 2,  # per overlap band
        scaleFactor=settings.scale_factor,
        nlevels=settings.n_levels,
        edgeThreshold=settings.edge_threshold,
        patchSize=settings.patch_size,
        fastThreshold=settings.fast_threshold,
        scoreType=cv2.ORB_HARRIS_SCORE,
    )


def detect_features(
    warped: WarpedImage,
    left_band: tuple[float, float],
    right_band: tuple[float, float],
    settings: StitchSettings,
    orb: cv2.ORB | None = None,
) -> ViewFeatures:
    """ORB keypoints and descriptors of one warped view inside its two overlap bands.

    left_band, right_band: column ranges [start, stop) [px] of the warped image. Keypoints
    whose patch would reach an invalid (black) pixel are dropped by eroding the valid mask.
    """
    orb = orb if orb is not None else _orb(settings)
    grey = cv2.cvtColor(warped.image, cv2.COLOR_RGB2GRAY)
    if settings.clahe_clip > 0.0:
        grey = cv2.createCLAHE(clipLimit=settings.clahe_clip, tileGridSize=(4, 4)).apply(grey)
    width = grey.shape[1]
    radius = math.ceil(
        0.75 * settings.patch_size * settings.scale_factor ** (settings.n_levels - 1)
    )
    kernel = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    detect = cv2.erode(warped.mask.astype(np.uint8), kernel)
    # Detect in each band's own crop: the pyramid then covers ~2 × 100 columns, not all.
    pad = radius + settings.edge_threshold
    found: list[tuple[np.ndarray, np.ndarray]] = []
    for start, stop in (left_band, right_band):
        c0 = max(0, int(math.floor(start)) - pad)
        c1 = min(width, int(math.ceil(stop)) + pad)
        band_mask = detect[:, c0:c1].copy()
        cols = np.arange(c0, c1)
        band_mask[:, (cols < start) | (cols >= stop)] = 0
        keypoints, descriptors = orb.detectAndCompute(
            np.ascontiguousarray(grey[:, c0:c1]), band_mask * 255
        )
        if descriptors is not None and keypoints:
            pts = np.array([kp.pt for kp in keypoints], dtype=np.float64)
            pts[:, 0] += c0
            found.append((pts, descriptors))
    if not found:
        empty = np.zeros(0, dtype=np.intp)
        return ViewFeatures(np.zeros((0, 2)), np.zeros((0, 32), np.uint8), empty, empty)
    points = np.concatenate([pts for pts, _ in found])
    descriptors = np.concatenate([desc for _, desc in found])
    x = points[:, 0]
    left = np.flatnonzero((x >= left_band[0]) & (x < left_band[1]))
    right = np.flatnonzero((x >= right_band[0]) & (x < right_band[1]))
    return ViewFeatures(points, descriptors, left, right)


def match_seam(
    left: ViewFeatures,
    right: ViewFeatures,
    prior_dx_px: float,
    settings: StitchSettings,
) -> np.ndarray:
    """Hamming matches between the left view's right band and the right view's left band.

    Only pairs whose shift lies in the search window around (prior_dx_px, 0) are compared,
    then Lowe's ratio test is applied among them. Returns (M, 2) float64 shifts
    (x_left - x_right, y_left - y_right) [px], one per match.
    """
    pts_a, pts_b = left.points[left.right], right.points[right.left]
    if pts_a.shape[0] == 0 or pts_b.shape[0] == 0:
        return np.zeros((0, 2))
    # Two (Na, Nb) comparisons, not an (Na, Nb, 2) array: this is the matcher's hot spot.
    ax, ay = pts_a[:, 0].astype(np.float32), pts_a[:, 1].astype(np.float32)
    bx, by = pts_b[:, 0].astype(np.float32), pts_b[:, 1].astype(np.float32)
    window = np.abs(ax[:, None] - (bx + np.float32(prior_dx_px))[None, :]) <= np.float32(
        settings.search_dx_px
    )
    window &= np.abs(ay[:, None] - by[None, :]) <= np.float32(settings.search_dy_px)
    if not window.any():
        return np.zeros((0, 2))
    matcher = cv2.BFMatcher(cv2.NORM_HAMMING)
    knn = matcher.knnMatch(
        left.descriptors[left.right],
        right.descriptors[right.left],
        k=2,
        mask=window.astype(np.uint8),
    )
    kept: list[tuple[int, int]] = []
    for candidates in knn:
        if not candidates:
            continue
        best = candidates[0]
        if len(candidates) > 1 and best.distance >= settings.ratio * candidates[1].distance:
            continue
        kept.append((best.queryIdx, best.trainIdx))
    if not kept:
        return np.zeros((0, 2))
    pairs = np.array(kept)
    return pts_a[pairs[:, 0]] - pts_b[pairs[:, 1]]


def estimate_shift(shifts: np.ndarray, settings: StitchSettings) -> ShiftEstimate | None:
    """Translation RANSAC over match shifts ((M, 2) [px]); None when there are no matches.

    A translation has a one-match minimal set, so every match is tried as a hypothesis
    (deterministic, M ≤ a few hundred); the best consensus is refined by its inliers' mean.
    """
    if shifts.shape[0] == 0:
        return None
    tol = settings.inlier_tol_px
    sx, sy = shifts[:, 0].astype(np.float32), shifts[:, 1].astype(np.float32)
    near = np.abs(sx[:, None] - sx[None, :]) <= tol
    near &= np.abs(sy[:, None] - sy[None, :]) <= tol
    inliers = near[int(np.argmax(near.sum(axis=1)))]
    estimate = shifts[inliers].mean(axis=0)
    for _ in range(3):
        inliers = np.max(np.abs(shifts - estimate), axis=1) <= tol
        if not inliers.any():
            break
        estimate = shifts[inliers].mean(axis=0)
    rivals = np.max(np.abs(shifts - estimate), axis=1) > 3.0 * tol
    runner_up = int(near[np.ix_(rivals, rivals)].sum(axis=1).max()) if rivals.any() else 0
    return ShiftEstimate(float(estimate[0]), float(estimate[1]), int(inliers.sum()), runner_up)


def orb_rejection(
    estimate: ShiftEstimate | None, matches: int, settings: StitchSettings
) -> str | None:
    """Why an ORB consensus cannot be trusted, or None when it can."""
    got = 0 if estimate is None else estimate.inliers
    if estimate is None or got < settings.min_inliers:
        return f"{got} inliers < {settings.min_inliers}"
    if got < settings.min_inlier_ratio * matches:
        return f"{got} inliers of {matches} matches < {settings.min_inlier_ratio:.0%}"
    if estimate.runner_up > settings.max_runner_up_ratio * got:
        return f"ambiguous: a rival shift has {estimate.runner_up} inliers against {got}"
    return None


def _parabola_peak(values: np.ndarray, i: int) -> float:
    """Sub-sample position of the maximum at index i of a 1-D array (parabola through 3)."""
    if 0 < i < values.size - 1:
        curvature = values[i - 1] - 2.0 * values[i] + values[i + 1]
        if curvature < 0.0:
            return i + 0.5 * float(values[i - 1] - values[i + 1]) / float(curvature)
    return float(i)


def dense_shift(
    left: WarpedImage, right: WarpedImage, prior_dx_px: float, settings: StitchSettings
) -> DenseEstimate | None:
    """ZNCC of the right view's overlap band against the left view's, around the prior.

    The right view's band, trimmed by the search margins, is the template; it slides
    ±dense_search_dx_px, ±dense_search_dy_px over the left view's band (cv2.matchTemplate),
    and the peak is refined to sub-pixel by parabolas. None when the band is too narrow.
    """
    margin, margin_y = int(math.ceil(settings.dense_search_dx_px)), settings.dense_search_dy_px
    width = left.image.shape[1]
    start = int(round(prior_dx_px))
    shared = width - start
    if shared - 2 * margin < 8 or start < 0:
        return None
    rows = np.all(left.mask[:, start:], axis=1) & np.all(right.mask[:, :shared], axis=1)
    if not rows.any():
        return None
    r0, r1 = _longest_run(rows)
    if r1 - r0 - 2 * margin_y < 8:
        return None
    grey_left = cv2.cvtColor(left.image, cv2.COLOR_RGB2GRAY).astype(np.float32)
    grey_right = cv2.cvtColor(right.image, cv2.COLOR_RGB2GRAY).astype(np.float32)
    template = grey_right[r0 + margin_y : r1 - margin_y, margin : shared - margin]
    search = grey_left[r0:r1, start:width]
    texture_std = float(template.std())
    if texture_std < 1e-3:
        return DenseEstimate(float(prior_dx_px), 0.0, 0.0, 0.0, texture_std, False)
    scores = cv2.matchTemplate(search, template, cv2.TM_CCOEFF_NORMED)
    iy, ix = np.unravel_index(int(np.argmax(scores)), scores.shape)
    peak = float(scores[iy, ix])
    far = scores.copy()
    far[:, max(0, ix - 4) : ix + 5] = -1.0
    second = float(far.max())
    sub_x = _parabola_peak(scores[iy], int(ix))
    sub_y = _parabola_peak(scores[:, ix], int(iy))
    on_edge = ix in (0, scores.shape[1] - 1) or iy in (0, scores.shape[0] - 1)
    # Template column `margin` of the right view lands on column start + sub_x of the left.
    return DenseEstimate(
        dx_px=start + sub_x - margin,
        dy_px=sub_y - margin_y,
        zncc=peak,
        uniqueness=peak - second,
        texture_std=texture_std,
        on_edge=bool(on_edge),
    )


def dense_rejection(estimate: DenseEstimate | None, settings: StitchSettings) -> str | None:
    """Why a dense estimate cannot be trusted, or None when it can."""
    if estimate is None:
        return "overlap band too small for ZNCC"
    if estimate.texture_std < settings.dense_min_std:
        return f"band texture std {estimate.texture_std:.1f} < {settings.dense_min_std}"
    if estimate.on_edge:
        return "ZNCC peak on the search window's edge"
    if estimate.zncc < settings.dense_min_zncc:
        return f"ZNCC {estimate.zncc:.3f} < {settings.dense_min_zncc}"
    if estimate.uniqueness < settings.dense_min_uniqueness:
        return f"ZNCC peak margin {estimate.uniqueness:.3f} < {settings.dense_min_uniqueness}"
    return None


def close_loop(
    dx_px: np.ndarray, dy_px: np.ndarray, fallback: np.ndarray, circumference_px: float
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Make the seam shifts ((n,) [px]) close the 360° loop: Σdx = 2π·fx and Σdy = 0.

    The residual goes to the fallback seams (their prior is the least certain) when there
    are any, else equally to every seam. Returns (dx, dy, residual_dx, residual_dy).
    """
    residual_dx = circumference_px - float(dx_px.sum())
    residual_dy = -float(dy_px.sum())
    share = fallback if fallback.any() else np.ones_like(fallback)
    weights = share / share.sum()
    return dx_px + residual_dx * weights, dy_px + residual_dy * weights, residual_dx, residual_dy


def compose_panorama(
    views: Sequence[np.ndarray] | np.ndarray,
    intrinsics: CameraIntrinsics,
    axis_arc_px: np.ndarray,
    axis_dy_px: np.ndarray,
    circumference_px: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, tuple[int, int]]:
    """Resample every view straight into the panorama and feather-blend the overlaps.

    axis_arc_px: (n,) position of each view's optical axis along the cylinder [px, fx per
    rad]; axis_dy_px: (n,) its vertical offset [px]. The panorama has round(circumference)
    columns spanning exactly 360°. Returns (image (H, W, 3) uint8 cropped to the rows every
    column covers, view_axis_col (n,), view_axis_row (n,), px_per_rad, the [start, stop) of
    the kept rows in the uncropped canvas).
    Raises StitchingError if no row is covered all round.
    """
    geometry: CylinderGeometry = cylinder_geometry(intrinsics)
    n_cols = int(round(circumference_px))
    px_per_rad = n_cols / (2.0 * math.pi)
    top = float(np.floor(axis_dy_px.min()))
    n_rows = geometry.height + int(np.ceil(axis_dy_px.max() - top))
    view_axis_col = axis_arc_px / intrinsics.fx * px_per_rad
    view_axis_row = geometry.axis_row + axis_dy_px - top
    half_span = (geometry.width / 2.0 + 2.0) / intrinsics.fx * px_per_rad
    # Accumulate on an unwrapped canvas (plain slices are fast), then fold it onto 360°.
    pad = int(np.ceil(half_span)) + 2
    acc = np.zeros((n_rows, n_cols + 2 * pad, 3), np.float32)
    weight_sum = np.zeros((n_rows, n_cols + 2 * pad), np.float32)
    rows = np.arange(n_rows)
    for k, view in enumerate(views):
        # Bring the axis into [0, n_cols) so the view lands inside the canvas.
        axis = float(view_axis_col[k] - n_cols * np.floor(view_axis_col[k] / n_cols))
        first = int(np.floor(axis - half_span))
        cols = np.arange(first, int(np.ceil(axis + half_span)) + 1)
        theta = (cols - axis) / px_per_rad
        h = (rows - view_axis_row[k]) / intrinsics.fy
        warped = project_to_cylinder(view, intrinsics, theta, h)
        x_src = intrinsics.cx + intrinsics.fx * np.tan(theta)
        feather = np.clip(np.minimum(x_src + 0.5, intrinsics.width - 0.5 - x_src), 0.0, None)
        w = warped.mask * feather[None, :].astype(np.float32)
        c0 = first + pad
        acc[:, c0 : c0 + cols.size] += warped.image * w[..., None]
        weight_sum[:, c0 : c0 + cols.size] += w
    acc[:, pad : 2 * pad] += acc[:, n_cols + pad :]
    acc[:, n_cols : n_cols + pad] += acc[:, :pad]
    weight_sum[:, pad : 2 * pad] += weight_sum[:, n_cols + pad :]
    weight_sum[:, n_cols : n_cols + pad] += weight_sum[:, :pad]
    acc = acc[:, pad : n_cols + pad]
    weight_sum = weight_sum[:, pad : n_cols + pad]
    covered = np.all(weight_sum > 0.0, axis=1)
    if not covered.any():
        raise StitchingError("no panorama row is covered by the views all round")
    r0, r1 = _longest_run(covered)
    band = acc[r0:r1]
    np.divide(band, weight_sum[r0:r1, :, None], out=band)
    # A weighted mean of uint8 values lies in [0, 255]: adding 0.5 and truncating rounds it.
    band += 0.5
    image = band.astype(np.uint8)
    return image, view_axis_col, view_axis_row - r0, px_per_rad, (r0, r1)


def _longest_run(flags: np.ndarray) -> tuple[int, int]:
    """[start, stop) of the longest run of True in a 1-D bool array with at least one True."""
    edges = np.diff(np.concatenate(([0], flags.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    j = int(np.argmax(stops - starts))
    return int(starts[j]), int(stops[j])


def _blank_std(view: np.ndarray) -> float:
    return float(cv2.cvtColor(view, cv2.COLOR_RGB2GRAY).std())


def _seam_diagnostics(
    j: int,
    order: np.ndarray,
    prior_dx: np.ndarray,
    measured: ShiftEstimate | None,
    dx: np.ndarray,
    dy: np.ndarray,
    keypoints: tuple[int, int],
    matches: int,
    method: str,
    reason: str,
    zncc: float | None,
) -> SeamDiagnostics:
    return SeamDiagnostics(
        left_view=int(order[j]),
        right_view=int(order[(j + 1) % order.size]),
        prior_dx_px=float(prior_dx[j]),
        measured_dx_px=None if measured is None else measured.dx_px,
        measured_dy_px=None if measured is None else measured.dy_px,
        dx_px=float(dx[j]),
        dy_px=float(dy[j]),
        keypoints=keypoints,
        matches=matches,
        inliers=0 if measured is None else measured.inliers,
        fallback=method == "prior",
        reason=reason,
        method=method,
        zncc=zncc,
    )


def stitch_views(
    views: Sequence[np.ndarray] | np.ndarray,
    intrinsics: CameraIntrinsics,
    yaws_rad: Sequence[float] | np.ndarray | None = None,
    mode: StitchMode = "orb",
    settings: StitchSettings | None = None,
) -> Panorama:
    """Stitch the views of one place into a 360° panorama.

    views: n images (height, width, 3) uint8 taken with `intrinsics`; yaws_rad: (n,) yaw of
    each view [rad], counter-clockwise (the 8-view schedule when None; then n must be 8).
    mode "orb" refines every seam from the yaw prior by ORB matching; where ORB's consensus
    is too weak or ambiguous it tries ZNCC of the overlap bands (`settings.dense_refine`), and
    where that is refused too, or a view is blank, the seam keeps its prior (diagnostics say
    which and why). The loop's residual goes to the prior seams. Mode "known" places the
    views at their yaws without features.
    Raises StitchingError / SensorDataError (both PerceptionError) on bad input.
    """
    settings = settings if settings is not None else StitchSettings()
    if mode not in ("orb", "known"):
        raise StitchingError(f"unknown stitch mode {mode!r}; expected 'orb' or 'known'")
    yaws = check_views(views, intrinsics, yaws_rad)
    order, seam_rad = panorama_order(yaws)
    n = order.size
    geometry = cylinder_geometry(intrinsics)
    prior_dx = seam_rad * intrinsics.fx
    overlap = geometry.width - prior_dx
    if np.min(overlap) < settings.min_overlap_px:
        j = int(np.argmin(overlap))
        raise StitchingError(
            f"views {int(order[j])} and {int(order[(j + 1) % n])} are "
            f"{math.degrees(seam_rad[j]):.1f} deg apart and overlap by {overlap[j]:.1f} px "
            f"(< {settings.min_overlap_px} px)"
        )
    circumference = 2.0 * math.pi * intrinsics.fx
    stds = [_blank_std(view) for view in views]
    blank = tuple(i for i, s in enumerate(stds) if s < settings.blank_std)

    measured: list[ShiftEstimate | None] = [None] * n
    methods = ["known" if mode == "known" else "prior"] * n
    zncc: list[float | None] = [None] * n
    keypoints = [(0, 0)] * n
    matches = [0] * n
    reasons = ["known mode: shift from the yaws"] * n
    if mode == "orb":
        orb = _orb(settings)
        features: dict[int, ViewFeatures] = {}
        warped_views: dict[int, WarpedImage] = {}
        for j in range(n):
            k = int(order[j])
            if k in blank:
                continue
            before = prior_dx[(j - 1) % n]  # seam with the view on the left
            after = prior_dx[j]  # seam with the view on the right
            left_band = (0.0, geometry.width - before + settings.search_dx_px)
            right_band = (after - settings.search_dx_px, float(geometry.width))
            warped_views[k] = warp_to_cylinder(views[k], intrinsics)
            features[k] = detect_features(warped_views[k], left_band, right_band, settings, orb)
        for j in range(n):
            a, b = int(order[j]), int(order[(j + 1) % n])
            if a in blank or b in blank:
                which = a if a in blank else b
                reasons[j] = f"view {which} is blank (grey std {stds[which]:.2f})"
                continue
            fa, fb = features[a], features[b]
            keypoints[j] = (int(fa.right.size), int(fb.left.size))
            shifts = match_seam(fa, fb, float(prior_dx[j]), settings)
            matches[j] = int(shifts.shape[0])
            estimate = estimate_shift(shifts, settings)
            rejected = orb_rejection(estimate, matches[j], settings)
            if estimate is not None and rejected is None:
                measured[j] = estimate
                methods[j] = "orb"
                reasons[j] = f"ORB: {estimate.inliers} inliers of {matches[j]} matches"
                continue
            reasons[j] = (
                f"{rejected} ({keypoints[j][0]}+{keypoints[j][1]} keypoints, {matches[j]} matches)"
            )
            if not settings.dense_refine:
                continue
            dense = dense_shift(warped_views[a], warped_views[b], float(prior_dx[j]), settings)
            # A peak on the window's edge: the shift may lie beyond; search once more around
            # it, staying within the ORB search window.
            if (
                dense is not None
                and dense.on_edge
                and abs(dense.dx_px - prior_dx[j]) < settings.search_dx_px
            ):
                dense = dense_shift(warped_views[a], warped_views[b], dense.dx_px, settings)
                if dense is not None and abs(dense.dx_px - prior_dx[j]) > settings.search_dx_px:
                    dense = replace(dense, on_edge=True)
            zncc[j] = None if dense is None else dense.zncc
            rejection = dense_rejection(dense, settings)
            if rejection is not None or dense is None:
                reasons[j] += f"; {rejection}"
                continue
            measured[j] = ShiftEstimate(dense.dx_px, dense.dy_px, 0)
            methods[j] = "zncc"
            reasons[j] += f"; ZNCC {dense.zncc:.3f} (margin {dense.uniqueness:.3f})"

    fallback = np.array([method == "prior" for method in methods])
    dx = np.array([prior_dx[j] if m is None else m.dx_px for j, m in enumerate(measured)])
    dy = np.array([0.0 if m is None else m.dy_px for m in measured])
    dx, dy, residual_dx, residual_dy = close_loop(dx, dy, fallback, circumference)

    # Axis of view order[j] along the cylinder; view order[0]'s left edge at arc 0.
    axis_arc = np.empty(n)
    axis_dy = np.empty(n)
    axis_arc[order] = geometry.axis_col + np.concatenate(([0.0], np.cumsum(dx[:-1])))
    axis_dy[order] = np.concatenate(([0.0], np.cumsum(dy[:-1])))
    image, axis_col, axis_row, px_per_rad, _ = compose_panorama(
        views, intrinsics, axis_arc, axis_dy, circumference
    )
    seams = tuple(
        _seam_diagnostics(
            j,
            order,
            prior_dx,
            measured[j],
            dx,
            dy,
            keypoints[j],
            matches[j],
            methods[j],
            reasons[j],
            zncc[j],
        )
        for j in range(n)
    )
    return Panorama(
        image=image,
        mode=mode,
        view_order=tuple(int(k) for k in order),
        seams=seams,
        view_axis_col=axis_col,
        view_axis_row=axis_row,
        px_per_rad=px_per_rad,
        fy=intrinsics.fy,
        loop_residual_px=residual_dx,
        loop_residual_dy_px=residual_dy,
        blank_views=blank,
    )


__all__ = [
    "DenseEstimate",
    "Panorama",
    "SeamDiagnostics",
    "SensorDataError",
    "ShiftEstimate",
    "StitchSettings",
    "StitchingError",
    "ViewFeatures",
    "check_views",
    "close_loop",
    "compose_panorama",
    "dense_rejection",
    "dense_shift",
    "detect_features",
    "estimate_shift",
    "match_seam",
    "orb_rejection",
    "panorama_order",
    "stitch_views",
]
