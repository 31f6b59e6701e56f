"""Room segmentation of an occupancy grid and its evaluation against a room ground truth.

The segmentation follows the distance-transform method of ipa_room_segmentation (threshold the
distance to the nearest obstacle, keep the threshold that yields the most room-sized blobs, grow
those blobs back over the free space) with two changes that make it better on real maps: the
blobs are kept per branch of the threshold hierarchy rather than at one global threshold, and
they are grown by a watershed on the distance map so that borders settle in doorways.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numba
import numpy as np
from scipy import ndimage
from skimage.segmentation import watershed

from mapping.distance import distance_to_false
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
        if not 0.0 <= self.min_room_area_m2 < self.max_room_area_m2:
            raise MappingError(
                f"room area range [{self.min_room_area_m2}, {self.max_room_area_m2}] m² is empty"
            )
        for name in ("split_min_core_m2", "max_clutter_area_m2", "min_segment_area_m2"):
            if getattr(self, name) < 0.0:
                raise MappingError(f"{name} {getattr(self, name)} must be >= 0")


def segment_rooms(
    free: np.ndarray,
    resolution_m: float,
    params: RoomSegmentationParams | None = None,
    distance_m: np.ndarray | None = None,
) -> np.ndarray:
    """Label every free cell with a room id.

    free: (H, W) bool, True where the cell is known free (walls, furniture and unknown False).
    resolution_m: cell size [m]. distance_m: the `room_distance_m` map of `free` with the same
    params, when the caller has it (computed here otherwise). Returns an (H, W) int32 label
    image: 0 outside the free space, rooms numbered 1..N; free cells unreachable from any room
    blob get their own label when their component is at least `min_segment_area_m2`, else 0.
    """
    p = params or RoomSegmentationParams()
    free = _check_mask(free, "free")
    if not (np.isfinite(resolution_m) and resolution_m > 0.0):
        raise MappingError(f"resolution {resolution_m} m must be > 0")
    if distance_m is None:
        dist_m = room_distance_m(free, resolution_m, p)
    elif np.shape(distance_m) != free.shape:
        raise MappingError(f"distance map {np.shape(distance_m)} does not match {free.shape}")
    else:
        dist_m = np.asarray(distance_m, dtype=np.float64)
    cell_area = resolution_m * resolution_m
    seeds = _hierarchical_seeds(dist_m, p, cell_area)
    labels = grow_parts(dist_m, free, seeds)
    return _label_leftovers(labels, free, int(round(p.min_segment_area_m2 / cell_area)))


def room_distance_m(
    free: np.ndarray, resolution_m: float, params: RoomSegmentationParams | None = None
) -> np.ndarray:
    """(H, W) float64 distance [m] from each cell to the nearest wall, the map that
    `segment_rooms` thresholds: furniture (small obstacle blobs) ignored, the free space
    eroded by one cell first. free: (H, W) bool; resolution_m: cell size [m]."""
    p = params or RoomSegmentationParams()
    free = _check_mask(free, "free")
    if not (np.isfinite(resolution_m) and resolution_m > 0.0):
        raise MappingError(f"resolution {resolution_m} m must be > 0")
    cell_area = resolution_m * resolution_m
    # ipa erodes once before the distance transform, so one-pixel gaps in walls stay closed.
    open_space = free | _clutter(free, int(round(p.max_clutter_area_m2 / cell_area)))
    eroded = ndimage.binary_erosion(open_space, structure=_EIGHT)
    return distance_to_false(eroded) * resolution_m


def split_room(
    distance_m: np.ndarray,
    room: np.ndarray,
    resolution_m: float,
    split_min_core_m2: float,
    params: RoomSegmentationParams | None = None,
) -> np.ndarray:
    """The parts of one room: its own cells segmented again as `segment_rooms` does, but with
    a smaller `split_min_core_m2` [m²], so that a blob splits where both sides have that much
    core (a room that the coarser hierarchy kept with its corridor comes apart at the door).

    distance_m: (H, W) the `room_distance_m` map; room: (H, W) bool, the room's cells.
    Returns (H, W) int32 part ids 1..K on the room's cells (0 elsewhere); every room cell has
    a part (the few that no part's watershed reaches, cut off from every core, join part 1).
    K = 1 when nothing splits, 0 for an empty room.
    """
    room = _check_mask(room, "room")
    dist = np.asarray(distance_m, dtype=np.float64)
    if dist.shape != room.shape:
        raise MappingError(f"distance map {dist.shape} does not match the room {room.shape}")
    p = replace(params or RoomSegmentationParams(), split_min_core_m2=split_min_core_m2)
    seeds = _hierarchical_seeds(np.where(room, dist, 0.0), p, resolution_m * resolution_m)
    if seeds.max() < 2:
        return room.astype(np.int32)
    parts = grow_parts(dist, room, seeds)
    parts[room & (parts == 0)] = 1
    return _renumber(parts)


def grow_parts(distance_m: np.ndarray, room: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """(H, W) int32: the marker ids (> 0) grown over the room's cells as `segment_rooms` grows
    its seeds (a watershed on the distance map, so borders settle in doorways); room cells
    that no marker reaches stay 0. distance_m: (H, W) `room_distance_m`; room: (H, W) bool;
    markers: (H, W) int, 0 where unmarked."""
    room = _check_mask(room, "room")
    if np.shape(distance_m) != room.shape or np.shape(markers) != room.shape:
        raise MappingError(
            f"distance map {np.shape(distance_m)} and markers {np.shape(markers)} must match "
            f"the room {room.shape}"
        )
    inside = np.where(room, np.asarray(distance_m, dtype=np.float64), 0.0)
    marks = np.where(room, np.asarray(markers), 0).astype(np.int32)
    return watershed(-inside, markers=marks, mask=room, connectivity=2).astype(np.int32)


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
    """(H, W) int32 seed blobs numbered from 1 (0 elsewhere) from the threshold hierarchy of
    the distance map `dist_m` [m].

    The blobs of a threshold t are the 8-connected components of dist_m > t; walking the
    thresholds from low to high, a blob stays in play while it has min_room_area_m2 at the
    lowest threshold and split_min_core_m2 at every higher one, and a blob in play none of whose
    children is (it vanishes or crumbles into pieces too small to be rooms) is a seed, with
    its cells at its own threshold. The whole component tree comes from one union-find pass
    from the highest threshold down (`_seed_kernel`).
    """
    thresholds = np.arange(p.min_threshold_m, p.max_threshold_m + 1e-9, p.threshold_step_m)
    min_core = max(1, int(round(p.split_min_core_m2 / cell_area_m2)))
    min_room = max(1, int(round(p.min_room_area_m2 / cell_area_m2)))
    # A cell lies in the blobs of threshold k exactly when k < its level.
    level = np.searchsorted(thresholds, dist_m, side="left").astype(np.int64)
    return _seed_kernel(level, len(thresholds), min_room, min_core)


@numba.njit(cache=True)
def _find(parent: np.ndarray, i: int) -> int:  # pragma: no cover - compiled
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def _seed_kernel(
    level: np.ndarray, n_levels: int, min_room: int, min_core: int
) -> np.ndarray:  # pragma: no cover - compiled
    """Seeds of `_hierarchical_seeds` from the cells' levels ((H, W) int64, 0..n_levels)."""
    h, w = level.shape
    flat = level.ravel()
    n = h * w
    # Cells bucketed by level.
    counts = np.zeros(n_levels + 2, dtype=np.int64)
    for i in range(n):
        counts[flat[i] + 1] += 1
    first = np.cumsum(counts)
    by_level = np.empty(n, dtype=np.int64)
    fill = first.copy()
    for i in range(n):
        by_level[fill[flat[i]]] = i
        fill[flat[i]] += 1
    parent = np.full(n, -1, dtype=np.int64)  # -1: not in the blobs of this threshold yet
    size = np.zeros(n, dtype=np.int64)
    node_of_root = np.full(n, -1, dtype=np.int64)
    cell_node = np.full(n, -1, dtype=np.int64)
    # The component tree: one node per blob per threshold, children before parents.
    node_level: list[int] = []
    node_size: list[int] = []
    node_rep: list[int] = []
    node_parent: list[int] = []
    roots = np.empty(0, dtype=np.int64)
    higher = np.empty(0, dtype=np.int64)  # the nodes of the threshold before: the children
    for k in range(n_levels - 1, -1, -1):
        lo, hi = first[k + 1], first[k + 2]
        for j in range(lo, hi):
            c = by_level[j]
            parent[c] = c
            size[c] = 1
        for j in range(lo, hi):
            c = by_level[j]
            r, col = c // w, c % w
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    nr, nc = r + dr, col + dc
                    if (dr == 0 and dc == 0) or nr < 0 or nr >= h or nc < 0 or nc >= w:
                        continue
                    nb = nr * w + nc
                    if parent[nb] < 0:
                        continue
                    a, b = _find(parent, c), _find(parent, nb)
                    if a != b:
                        if size[a] < size[b]:
                            a, b = b, a
                        parent[b] = a
                        size[a] += size[b]
        candidates = np.concatenate((roots, by_level[lo:hi]))
        keep = np.zeros(candidates.size, dtype=np.bool_)
        for j in range(candidates.size):
            keep[j] = parent[candidates[j]] == candidates[j]
        roots = candidates[keep]
        here = np.empty(roots.size, dtype=np.int64)
        for j in range(roots.size):
            here[j] = len(node_size)
            node_of_root[roots[j]] = here[j]
            node_level.append(k)
            node_size.append(size[roots[j]])
            node_rep.append(roots[j])
            node_parent.append(-1)
        for child in higher:
            node_parent[child] = node_of_root[_find(parent, node_rep[child])]
        for j in range(lo, hi):
            c = by_level[j]
            cell_node[c] = node_of_root[_find(parent, c)]
        higher = here
    # In play: the lowest threshold's blobs of min_room cells, then children of min_core.
    n_nodes = len(node_size)
    in_play = np.zeros(n_nodes, dtype=np.bool_)
    has_child_in_play = np.zeros(n_nodes, dtype=np.bool_)
    for m in range(n_nodes - 1, -1, -1):
        if node_level[m] == 0:
            in_play[m] = node_size[m] >= min_room
        else:
            up = node_parent[m]
            in_play[m] = in_play[up] and node_size[m] >= min_core
            if in_play[m]:
                has_child_in_play[up] = True
    # A seed's label passes down to the blobs below it; parents come before their children.
    label = np.zeros(n_nodes, dtype=np.int32)
    seeds_found = 0
    for m in range(n_nodes - 1, -1, -1):
        if in_play[m] and not has_child_in_play[m]:
            seeds_found += 1
            label[m] = seeds_found
        elif not in_play[m] and node_level[m] > 0:
            label[m] = label[node_parent[m]]
    seeds = np.zeros(n, dtype=np.int32)
    for c in range(n):
        if cell_node[c] >= 0:
            seeds[c] = label[cell_node[c]]
    return seeds.reshape(h, w)


def _label_leftovers(labels: np.ndarray, free: np.ndarray, min_cells: int) -> np.ndarray:
    """Give free components that no seed reached a label of their own (or 0 when tiny)."""
    rest = free & (labels == 0)
    if not rest.any():
        return _renumber(labels)
    comp, n = ndimage.label(rest, structure=_EIGHT)
    sizes = np.bincount(comp.ravel(), minlength=n + 1)
    keep = np.flatnonzero(sizes >= min_cells)
    keep = keep[keep > 0]
    new_label = np.zeros(n + 1, dtype=np.int32)
    new_label[keep] = int(labels.max()) + np.arange(1, len(keep) + 1, dtype=np.int32)
    labels[rest] = new_label[comp[rest]]
    return _renumber(labels)


def _renumber(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 1..N in order of first appearance (row-major), 0 kept."""
    labels = np.ascontiguousarray(labels, dtype=np.int32)
    return labels.copy() if labels.size == 0 else _renumber_kernel(labels)


@numba.njit(cache=True)
def _renumber_kernel(labels: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    flat = labels.ravel()
    lut = np.zeros(flat.max() + 1, dtype=np.int32)
    n = 0
    for i in range(flat.size):
        v = flat[i]
        if v != 0 and lut[v] == 0:
            n += 1
            lut[v] = n
    out = np.empty_like(flat)
    for i in range(flat.size):
        out[i] = lut[flat[i]]
    return out.reshape(labels.shape)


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
