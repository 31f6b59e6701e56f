"""Room segmentation of an occupancy grid and its evaluation against a room ground truth.

The segmentation follows the distance-transform method of ipa_room_segmentation (threshold the
distance to the nearest obstacle, keep the threshold that yields the most room-sized blobs, grow
those blobs back over the free space) with two changes that make it better on real maps: the
blobs are kept per branch of the threshold hierarchy rather than at one global threshold, and
they are grown by a watershed on the distance map so that borders settle in doorways.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.segmentation import watershed

from mapping.errors import MappingError

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class RoomSegmentationParams:
    """Parameters of `segment_rooms`; lengths in metres, areas in square metres.

    min_room_area_m2 / max_room_area_m2: a blob of the thresholded distance map counts as a
    room between these areas (ipa's room_area_factor_lower/upper_limit for the distance method
    are 0.35 and 163 m²; the upper limit is raised because our blobs are measured after the
    hierarchy merge). threshold_step_m: spacing of the distance thresholds tried.
    min_threshold_m: the smallest threshold; below about half a door width every door closes.
    split_min_core_m2: a blob only splits into children when at least two of them have this
    core area, which keeps furniture and wall noise from cutting rooms into pieces; 1.75 m²
    still lets a 2.0 m × 2.4 m washroom behind a 0.8 m door split from its corridor (2.0 m²
    merged it, and Freiburg79's shelved rooms with it, in the mission's maps).
    max_clutter_area_m2: obstacle blobs (8-connected) smaller than this that do not touch
    the map border are furniture, not walls: they are ignored by the distance transform (but
    stay unlabelled), so that a furnished room still has a core of its own.
    """

    min_room_area_m2: float = 0.35
    max_room_area_m2: float = 400.0
    threshold_step_m: float = 0.05
    min_threshold_m: float = 0.25
    max_threshold_m: float = 3.0
    split_min_core_m2: float = 1.75
    max_clutter_area_m2: float = 1.0
    min_segment_area_m2: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.min_threshold_m < self.max_threshold_m:
            raise MappingError(
                f"threshold range [{self.min_threshold_m}, {self.max_threshold_m}] m is empty"
            )
        if self.threshold_step_m <= 0.0:
            raise MappingError(f"threshold_step_m {self.threshold_step_m} must be > 0")


def segment_rooms(
    free: np.ndarray, resolution_m: float, params: RoomSegmentationParams | None = None
) -> np.ndarray:
    """Label every free cell with a room id.

    free: (H, W) bool, True where the cell is known free (walls, furniture and unknown False).
    resolution_m: cell size [m]. Returns an (H, W) int32 label image: 0 outside the free space,
    rooms numbered 1..N; free cells unreachable from any room blob get their own label when
    their component is at least `min_segment_area_m2`, else 0.
    """
    p = params or RoomSegmentationParams()
    free = _check_mask(free, "free")
    if not (np.isfinite(resolution_m) and resolution_m > 0.0):
        raise MappingError(f"resolution {resolution_m} m must be > 0")
    cell_area = resolution_m * resolution_m
    # ipa erodes once before the distance transform, so one-pixel gaps in walls stay closed.
    open_space = free | _clutter(free, int(round(p.max_clutter_area_m2 / cell_area)))
    eroded = ndimage.binary_erosion(open_space, structure=_EIGHT)
    dist_m = ndimage.distance_transform_edt(eroded) * resolution_m
    seeds = _hierarchical_seeds(dist_m, p, cell_area)
    labels = watershed(-dist_m, markers=seeds, mask=free, connectivity=2).astype(np.int32)
    return _label_leftovers(labels, free, int(round(p.min_segment_area_m2 / cell_area)))


def _clutter(free: np.ndarray, max_cells: int) -> np.ndarray:
    """Cells of small obstacle blobs that lie inside the free space (furniture, pillars)."""
    blocked = ~free
    lab, n = ndimage.label(blocked, structure=_EIGHT)
    if n == 0:
        return np.zeros_like(free)
    sizes = np.bincount(lab.ravel(), minlength=n + 1)
    small = sizes <= max_cells
    small[0] = False
    border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
    small[border] = False
    return small[lab]


def _hierarchical_seeds(
    dist_m: np.ndarray, p: RoomSegmentationParams, cell_area_m2: float
) -> np.ndarray:
    """Seed blobs: walk thresholds from low to high and split a blob into its children wherever
    at least two children are large enough to be rooms of their own.

    Each blob is carried as (bounding-box slices, bool mask of that box) so a level costs work
    proportional to the blobs' area, not the map's.
    """
    thresholds = np.arange(p.min_threshold_m, p.max_threshold_m + 1e-9, p.threshold_step_m)
    min_core = max(1, int(round(p.split_min_core_m2 / cell_area_m2)))
    min_room = max(1, int(round(p.min_room_area_m2 / cell_area_m2)))
    seeds = np.zeros(dist_m.shape, dtype=np.int32)
    active = _blobs(dist_m > thresholds[0], (0, 0), min_room)
    final: list[_Blob] = []
    for t in thresholds[1:]:
        if not active:
            break
        next_active: list[_Blob] = []
        for blob in active:
            level = (dist_m[blob.rows, blob.cols] > t) & blob.mask
            children = _blobs(level, (blob.rows.start, blob.cols.start), min_core)
            if len(children) >= 2:
                next_active += children
            elif len(children) == 1:
                # shrinking without splitting: follow the core upwards (watershed regrows it).
                next_active.append(children[0])
            else:
                final.append(blob)
        active = next_active
    final += active
    for i, blob in enumerate(final, start=1):
        seeds[blob.rows, blob.cols][blob.mask] = i
    return seeds


@dataclass(frozen=True)
class _Blob:
    rows: slice
    cols: slice
    mask: np.ndarray  # bool, shape of the (rows, cols) box


def _blobs(mask: np.ndarray, offset: tuple[int, int], min_cells: int) -> list[_Blob]:
    """8-connected components of `mask` with at least `min_cells` cells, in parent coordinates."""
    lab, n = ndimage.label(mask, structure=_EIGHT)
    if n == 0:
        return []
    sizes = np.bincount(lab.ravel(), minlength=n + 1)
    out: list[_Blob] = []
    for i, sl in enumerate(ndimage.find_objects(lab), start=1):
        if sl is None or sizes[i] < min_cells:
            continue
        r, c = sl
        out.append(
            _Blob(
                slice(r.start + offset[0], r.stop + offset[0]),
                slice(c.start + offset[1], c.stop + offset[1]),
                lab[sl] == i,
            )
        )
    return out


def _label_leftovers(labels: np.ndarray, free: np.ndarray, min_cells: int) -> np.ndarray:
    """Give free components that no seed reached a label of their own (or 0 when tiny)."""
    rest = free & (labels == 0)
    if not rest.any():
        return _renumber(labels)
    comp, n = ndimage.label(rest, structure=_EIGHT)
    sizes = np.bincount(comp.ravel(), minlength=n + 1)
    keep = np.flatnonzero(sizes >= min_cells)
    keep = keep[keep > 0]
    offset = int(labels.max())
    for k, c in enumerate(keep, start=1):
        labels[comp == c] = offset + k
    return _renumber(labels)


def _renumber(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 1..N in order of first appearance (row-major), 0 kept."""
    flat = labels.ravel()
    uniq, first = np.unique(flat, return_index=True)
    order = uniq[np.argsort(first)]
    order = order[order != 0]
    lut = np.zeros(int(flat.max()) + 1, dtype=np.int32)
    lut[order] = np.arange(1, len(order) + 1, dtype=np.int32)
    return lut[labels]


@dataclass(frozen=True)
class SegmentationScore:
    """ipa_room_segmentation's measure (evaluation_segmentation.cpp, computePrecisionRecall).

    Per segment, precision = its largest overlap with one ground-truth room / its size; per
    ground-truth room, recall = its largest overlap with one segment / its size. As ipa names
    them, *micro* is the plain mean of those per-region values and *macro* the pixel-weighted
    ratio (sum of best overlaps / sum of sizes). Regions of ≤ 100 cells are ignored on both
    sides, as in ipa.
    """

    precision_micro: float
    recall_micro: float
    precision_macro: float
    recall_macro: float
    n_segments: int
    n_rooms: int
    per_segment_precision: tuple[float, ...]
    per_room_recall: tuple[float, ...]

    def as_dict(self) -> dict[str, float | int]:
        """The four averages and the region counts, JSON-ready."""
        return {
            "precision_micro": self.precision_micro,
            "recall_micro": self.recall_micro,
            "precision_macro": self.precision_macro,
            "recall_macro": self.recall_macro,
            "n_segments": self.n_segments,
            "n_rooms": self.n_rooms,
        }


IPA_MIN_REGION_CELLS = 100
"""ipa drops segments and ground-truth rooms of at most this many pixels."""


def ground_truth_rooms(gt_free: np.ndarray) -> np.ndarray:
    """Room ids of a ground-truth image: each 8-connected free region is one room.

    gt_free: (H, W) bool, True where the ground-truth image is white (ipa: grey > 250).
    Returns (H, W) int32, 0 on walls and door lines.
    """
    gt_free = _check_mask(gt_free, "ground-truth free")
    labels, _ = ndimage.label(gt_free, structure=_EIGHT)
    return labels.astype(np.int32)


def score_segmentation(segments: np.ndarray, gt_rooms: np.ndarray) -> SegmentationScore:
    """Compare a label image with ground-truth room labels (both (H, W) int, 0 = no room)."""
    segments = np.asarray(segments)
    gt_rooms = np.asarray(gt_rooms)
    if segments.shape != gt_rooms.shape:
        raise MappingError(
            f"segmentation of size {segments.shape} does not match ground truth {gt_rooms.shape}"
        )
    if segments.ndim != 2:
        raise MappingError(f"label images must be 2-D, got shape {segments.shape}")
    seg_ids, seg_inv = np.unique(segments.ravel(), return_inverse=True)
    gt_ids, gt_inv = np.unique(gt_rooms.ravel(), return_inverse=True)
    counts = np.bincount(
        seg_inv * len(gt_ids) + gt_inv, minlength=len(seg_ids) * len(gt_ids)
    ).reshape(len(seg_ids), len(gt_ids))
    seg_size = counts.sum(axis=1)
    gt_size = counts.sum(axis=0)
    seg_keep = (seg_ids != 0) & (seg_size > IPA_MIN_REGION_CELLS)
    gt_keep = (gt_ids != 0) & (gt_size > IPA_MIN_REGION_CELLS)
    if not seg_keep.any():
        raise MappingError("the segmentation has no segment larger than 100 cells")
    if not gt_keep.any():
        raise MappingError("the ground truth has no room larger than 100 cells")
    overlap = counts[np.ix_(seg_keep, gt_keep)].astype(np.float64)
    seg_n = seg_size[seg_keep].astype(np.float64)
    gt_n = gt_size[gt_keep].astype(np.float64)
    best_for_seg = overlap.max(axis=1)
    best_for_gt = overlap.max(axis=0)
    prec = best_for_seg / seg_n
    rec = best_for_gt / gt_n
    return SegmentationScore(
        precision_micro=float(prec.mean()),
        recall_micro=float(rec.mean()),
        precision_macro=float(best_for_seg.sum() / seg_n.sum()),
        recall_macro=float(best_for_gt.sum() / gt_n.sum()),
        n_segments=int(seg_keep.sum()),
        n_rooms=int(gt_keep.sum()),
        per_segment_precision=tuple(float(v) for v in prec),
        per_room_recall=tuple(float(v) for v in rec),
    )


def room_bboxes_m(
    labels: np.ndarray, resolution_m: float, origin_x_m: float, origin_y_m: float
) -> dict[int, tuple[float, float, float, float]]:
    """Per room id its bounding box (x_min, y_min, x_max, y_max) [m] in the map frame.

    labels: (H, W) int with row 0 at the smallest y (map convention of mapping.geometry).
    """
    boxes: dict[int, tuple[float, float, float, float]] = {}
    for i, sl in enumerate(ndimage.find_objects(labels.astype(np.int64)), start=1):
        if sl is None:
            continue
        rows, cols = sl
        boxes[i] = (
            origin_x_m + cols.start * resolution_m,
            origin_y_m + rows.start * resolution_m,
            origin_x_m + cols.stop * resolution_m,
            origin_y_m + rows.stop * resolution_m,
        )
    return boxes


def _check_mask(mask: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(mask)
    if arr.ndim != 2:
        raise MappingError(f"{name} mask must be 2-D (H, W), got shape {arr.shape}")
    if arr.dtype != np.bool_:
        raise MappingError(f"{name} mask must be bool, got dtype {arr.dtype}")
    return arr
