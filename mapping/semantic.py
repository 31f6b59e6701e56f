"""The semantic layer: place observations fused per room into a category distribution.

Each place the robot classifies gives a probability vector over the eight categories of
perception.categories. Observations in one room are fused by summing their log-probabilities
(independent views, uniform prior), each probability floored so that one confident mistake
cannot veto a category for good.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mapping.distance import distance_to_false
from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D
from perception.categories import CATEGORIES

PROBABILITY_FLOOR = 1e-3
"""Smallest probability used in the log-sum (a log-odds cap of about 6.9 nats per view)."""
ASSIGN_RADIUS_M = 1.0
"""A place that falls on no room cell (a door line, a wall cell) joins the nearest room cell
within this distance [m]."""


@dataclass(frozen=True, eq=False)
class PlaceObservation:
    """A classified place: the robot's pose [map frame] and P(category) in CATEGORIES order.

    probabilities: (8,) float64, non-negative, summing to 1 (±1e-3); normalised on creation.
    """

    pose: Pose2D
    probabilities: np.ndarray

    def __post_init__(self) -> None:
        p = np.asarray(self.probabilities, dtype=np.float64)
        if p.shape != (len(CATEGORIES),):
            raise MappingError(
                f"place probabilities must have shape ({len(CATEGORIES)},), got {p.shape}"
            )
        total = float(p.sum()) if np.all(np.isfinite(p)) else math.nan
        if not (np.all(p >= 0.0) and abs(total - 1.0) <= 1e-3):
            values = np.round(p, 4).tolist()
            raise MappingError(f"place probabilities {values} are not a distribution")
        object.__setattr__(self, "probabilities", p / total)

    @property
    def label(self) -> str:
        """The most probable category of this place alone."""
        return CATEGORIES[int(np.argmax(self.probabilities))]


@dataclass(frozen=True, eq=False)
class RoomBelief:
    """The fused belief of one room.

    distribution: (8,) float64 posterior over CATEGORIES. entropy_bits: its Shannon entropy
    [bit] (0 = certain, 3 = uniform over eight). observations: the places fused into it.
    """

    room_id: int
    distribution: np.ndarray
    observations: tuple[PlaceObservation, ...]

    @property
    def label(self) -> str:
        """argmax_j p(label_j | z), the paper's Label(t) applied to the room."""
        return CATEGORIES[int(np.argmax(self.distribution))]

    @property
    def entropy_bits(self) -> float:
        """Shannon entropy of the distribution [bit]."""
        p = self.distribution[self.distribution > 0.0]
        return float(-(p * np.log2(p)).sum())


def fuse_log_probabilities(
    probabilities: np.ndarray, floor: float = PROBABILITY_FLOOR
) -> np.ndarray:
    """(K, 8) probability vectors → (8,) posterior ∝ exp(Σ_k log max(p_k, floor))."""
    p = np.asarray(probabilities, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != len(CATEGORIES) or p.shape[0] == 0:
        raise MappingError(f"need (K>0, {len(CATEGORIES)}) probabilities, got shape {p.shape}")
    if not 0.0 < floor < 1.0 / len(CATEGORIES):
        raise MappingError(f"probability floor {floor} must lie in (0, 1/{len(CATEGORIES)})")
    log_sum = np.log(np.maximum(p, floor)).sum(axis=0)
    log_sum -= log_sum.max()
    post = np.exp(log_sum)
    return post / post.sum()


def room_of_place(rooms: np.ndarray, geometry: GridGeometry, x_m: float, y_m: float) -> int | None:
    """Room id at a map position: the cell's label, else the nearest labelled cell within
    ASSIGN_RADIUS_M, else None (a place whose surroundings are not mapped yet, such as a
    start the camera has not seen around, joins a room in a later layout). Raises
    MappingError when the point is outside the grid."""
    rooms = _rooms(rooms, geometry)
    row, col = geometry.cell_at(x_m, y_m)
    if not bool(geometry.contains(row, col)):
        raise MappingError(f"point ({x_m:.2f}, {y_m:.2f}) m lies outside the map")
    if rooms[row, col] > 0:
        return int(rooms[row, col])
    r = int(math.ceil(ASSIGN_RADIUS_M / geometry.resolution_m))
    r0, c0 = max(0, row - r), max(0, col - r)
    win = rooms[r0 : row + r + 1, c0 : col + r + 1]
    rr, cc = np.nonzero(win > 0)
    if rr.size:
        d2 = (rr + r0 - row) ** 2 + (cc + c0 - col) ** 2
        k = int(np.argmin(d2))
        if math.sqrt(float(d2[k])) * geometry.resolution_m <= ASSIGN_RADIUS_M:
            return int(win[rr[k], cc[k]])
    return None


def fuse_rooms(
    rooms: np.ndarray,
    geometry: GridGeometry,
    observations: list[PlaceObservation] | tuple[PlaceObservation, ...],
    floor: float = PROBABILITY_FLOOR,
) -> dict[int, RoomBelief]:
    """Per room id (from a segment_rooms label image) the fused belief of its places.

    rooms: (H, W) int, 0 = no room. Rooms without observations are absent from the result,
    and so are the places in no room yet (`room_of_place`).
    """
    grouped: dict[int, list[PlaceObservation]] = {}
    for obs in observations:
        rid = room_of_place(rooms, geometry, obs.pose.x_m, obs.pose.y_m)
        if rid is not None:
            grouped.setdefault(rid, []).append(obs)
    return {
        rid: RoomBelief(
            room_id=rid,
            distribution=fuse_log_probabilities(np.stack([o.probabilities for o in obs]), floor),
            observations=tuple(obs),
        )
        for rid, obs in sorted(grouped.items())
    }


def category_image(rooms: np.ndarray, beliefs: dict[int, RoomBelief]) -> np.ndarray:
    """(H, W) int16 per-cell category index into CATEGORIES, −1 where the cell's room has no
    belief or the cell is in no room."""
    rooms = np.asarray(rooms)
    lut = np.full(int(rooms.max(initial=0)) + 1, -1, dtype=np.int16)
    for rid, b in beliefs.items():
        if 0 < rid < lut.size:
            lut[rid] = CATEGORIES.index(b.label)
    out = lut[np.clip(rooms, 0, None)]
    out[rooms <= 0] = -1
    return out


def category_at(categories: np.ndarray, geometry: GridGeometry, x_m: float, y_m: float) -> str:
    """The category painted at a map position. Raises MappingError outside the grid or where
    no category is painted."""
    row, col = geometry.cell_at(x_m, y_m)
    if not bool(geometry.contains(row, col)):
        raise MappingError(f"point ({x_m:.2f}, {y_m:.2f}) m lies outside the map")
    idx = int(categories[row, col])
    if idx < 0:
        raise MappingError(f"no category is known at ({x_m:.2f}, {y_m:.2f}) m")
    return CATEGORIES[idx]


def _rooms(rooms: np.ndarray, geometry: GridGeometry) -> np.ndarray:
    arr = np.asarray(rooms)
    if arr.shape != geometry.shape:
        raise MappingError(f"room image has shape {arr.shape}, the grid is {geometry.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        raise MappingError(f"room image must be integer, got dtype {arr.dtype}")
    return arr


def room_label(belief: RoomBelief) -> str:
    """A room's category: the most probable one that a room can be (never `doorway`, which is
    the zone around a door, painted by `doorway_zones`)."""
    return room_category(belief.distribution)


def has_room_vote(probabilities: np.ndarray, floor: float = PROBABILITY_FLOOR) -> bool:
    """Whether an (8,) distribution in CATEGORIES order has a say in a room's category: some
    category other than doorway above `floor`. Below it the fusion floors them all alike, so
    such a place (all but sure it stands in a door) favours no room category."""
    p = np.array(probabilities, dtype=np.float64)
    p[CATEGORIES.index("doorway")] = 0.0
    return bool(p.max() > floor)


def room_category(distribution: np.ndarray) -> str:
    """The most probable category of an (8,) distribution in CATEGORIES order that a room
    can be (any but `doorway`)."""
    dist = np.array(distribution, dtype=np.float64)
    dist[CATEGORIES.index("doorway")] = -1.0
    return CATEGORIES[int(np.argmax(dist))]


def doorway_zones(
    rooms: np.ndarray,
    radius_m: float,
    resolution_m: float,
    max_width_m: float = math.inf,
    labels: dict[int, str] | None = None,
    same_label_max_width_m: float = math.inf,
) -> np.ndarray:
    """(H, W) bool: room cells within `radius_m` [m] of a boundary between their room and
    another, the doors of a segmented map. As the ground truth's doorway (about 1 m either
    side of a door), a zone covers the two rooms that meet there and never reaches through
    a wall into a third room. A boundary longer than `max_width_m` [m] (the diagonal of its
    cells' bounding box) is no door but a cut through open space, and gets no zone; so is
    one longer than `same_label_max_width_m` whose rooms all have one category in `labels`
    (room id → category; a room missing from it has none).

    rooms: (H, W) int room ids (0 = none); resolution_m: cell size [m].
    """
    rooms = np.asarray(rooms)
    boundary = np.zeros(rooms.shape, dtype=bool)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = rooms[max(dr, 0) :, max(dc, 0) : rooms.shape[1] + min(dc, 0)]
        b = rooms[: rooms.shape[0] - dr, max(-dc, 0) : rooms.shape[1] - max(dc, 0)]
        meet = (a > 0) & (b > 0) & (a != b)
        boundary[max(dr, 0) :, max(dc, 0) : rooms.shape[1] + min(dc, 0)] |= meet
        boundary[: rooms.shape[0] - dr, max(-dc, 0) : rooms.shape[1] - max(dc, 0)] |= meet
    zones = np.zeros(rooms.shape, dtype=bool)
    if not boundary.any():
        return zones
    reach = int(math.ceil(radius_m / resolution_m)) + 1
    pieces, _ = ndimage.label(boundary, structure=np.ones((3, 3), dtype=bool))
    for piece, box in enumerate(ndimage.find_objects(pieces), start=1):
        extent_m = resolution_m * math.hypot(box[0].stop - box[0].start, box[1].stop - box[1].start)
        if extent_m > max_width_m:
            continue
        # One door's boundary cells (both rooms' sides), their box widened by the radius.
        rows = slice(max(box[0].start - reach, 0), min(box[0].stop + reach, rooms.shape[0]))
        cols = slice(max(box[1].start - reach, 0), min(box[1].stop + reach, rooms.shape[1]))
        here = pieces[rows, cols] == piece
        window = rooms[rows, cols]
        meeting = np.unique(window[here])
        if extent_m > same_label_max_width_m and labels is not None:
            named = {labels.get(int(room_id)) for room_id in meeting}
            if len(named) == 1 and None not in named:
                continue
        for room_id in meeting:
            edge = here & (window == room_id)
            near = distance_to_false(~edge) * resolution_m
            zones[rows, cols] |= (window == room_id) & (near <= radius_m)
    return zones


def paint_categories(
    rooms: np.ndarray, beliefs: dict[int, RoomBelief], doorways: np.ndarray
) -> np.ndarray:
    """(H, W) int16 category index per cell: each observed room's `room_label`, `doorway`
    where `doorways` is set; −1 in unobserved rooms and outside rooms."""
    rooms = np.asarray(rooms)
    lut = np.full(int(rooms.max(initial=0)) + 1, -1, dtype=np.int16)
    for rid, b in beliefs.items():
        if 0 < rid < lut.size:
            lut[rid] = CATEGORIES.index(room_label(b))
    out = lut[np.clip(rooms, 0, None)]
    out[rooms <= 0] = -1
    out[doorways & (rooms > 0)] = CATEGORIES.index("doorway")
    return out
