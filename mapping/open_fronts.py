"""Open fronts: the wide openings of alcoves off a passage, such as the fronts of a lab's
cubicles. The room segmentation cannot cut them (a cubicle is as wide as its front, so the
distance map has no neck there), but they are doors of the ground truth, whose doorway zone
reaches 1 m either side; `front_zones` paints that zone, for the fronts that lie in a room
painted corridor (`fronts_on_corridors`).

Pure array code on an occupancy grid's masks (the scan for candidates is compiled); fronts are
found along rows and along columns, so walls drawn at an angle have none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from mapping.distance import distance_to_false
from mapping.errors import MappingError

_EIGHT = np.ones((3, 3), dtype=bool)
FREE_SHARE = 0.9
"""Least share of a front's own cells that are free; the rest may be unknown (an occupied cell
splits the gap in two)."""
OPEN_SHARE = 0.8
"""Least share of a front's columns that stay free for `open_m` on the open side."""
PASSAGE_SHARE = 0.9
"""Least share of free cells on the passage row in front of it."""
RUNNING_ON_SHARE = 0.5
"""Share of a front's columns free for `far_m` on the open side from which a corridor runs on
from it."""


@dataclass(frozen=True)
class OpenFrontParams:
    """Where `open_fronts` finds a front; lengths in metres.

    enabled: look for fronts at all.
    min_gap_m / max_gap_m: the front's width, between its two jambs (the occupied cells that
    end it). Ordinary doors (0.8–1.2 m in the shared plans and the generated buildings) are
    narrower; the plans' cubicle fronts are 1.95–2.6 m.
    open_m: on the open side the front's columns stay free this far.
    passage_m: and a passage runs along it: the row this far in front of it is free from this
    far beyond one jamb to this far beyond the other. A gap between two pieces of furniture
    inside a room has furniture beside it there.
    far_m: ... and no corridor runs on from it: most of its columns meet a wall or unseen
    space within this distance. The end of a corridor past two facing doors has an alcove's
    shape, the corridor itself its open side (Freiburg52's and Freiburg79's); a cubicle faces
    the aisle's other side or the corridor's wall 1.5–3 m away.
    depth_m / side_m: the alcove on the other side is closed within a box this deep and this
    much wider than the gap on each side; a corridor or a room that goes on is no alcove.
    min_depth_m: and at least this deep; the strip behind a row of pillars is no alcove.
    """

    enabled: bool = True
    min_gap_m: float = 1.5
    max_gap_m: float = 2.8
    open_m: float = 1.0
    passage_m: float = 0.5
    far_m: float = 4.0
    depth_m: float = 3.5
    side_m: float = 1.0
    min_depth_m: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.min_gap_m < self.max_gap_m:
            raise MappingError(f"front width range [{self.min_gap_m}, {self.max_gap_m}] m is empty")
        for name in ("open_m", "passage_m", "side_m"):
            if not getattr(self, name) > 0.0:
                raise MappingError(f"{name} {getattr(self, name)} must be > 0")
        if not self.far_m > max(self.open_m, self.passage_m):
            raise MappingError(
                f"far_m {self.far_m} must be > open_m {self.open_m} and passage_m {self.passage_m}"
            )
        if not 0.0 < self.min_depth_m < self.depth_m:
            raise MappingError(
                f"min_depth_m {self.min_depth_m} must be in (0, depth_m {self.depth_m})"
            )


def open_fronts(
    free: np.ndarray, occupied: np.ndarray, resolution_m: float, params: OpenFrontParams
) -> np.ndarray:
    """(H, W) bool: the cells of every open front of a grid, its (H, W) bool `free` and
    `occupied` masks with cells of `resolution_m` [m] (all False when `params` is not
    enabled).

    A front lies on one row (or column) between two occupied jambs `min_gap_m`..`max_gap_m`
    apart, with its own cells free (`FREE_SHARE`; none occupied). On its open side both jambs
    end (no occupied cell in the second and third rows beyond either, one cell to each side:
    a wall's tip in the grid is ragged by a cell, so a front may also be found one row inside
    the tips), its columns stay free for `open_m`, a passage runs along it (`passage_m`) and
    no corridor runs on from it (`far_m`).
    On the other side lies an alcove: the free cells entered through the gap, flooded within
    `depth_m` and `side_m` beyond the jambs, stay inside that box, meet the row behind the
    front only within the gap, and reach at least `min_depth_m` deep.
    """
    free = np.asarray(free, dtype=bool)
    occupied = np.asarray(occupied, dtype=bool)
    if free.shape != occupied.shape or free.ndim != 2:
        raise MappingError(f"free {free.shape} and occupied {occupied.shape} masks differ")
    if not params.enabled:
        return np.zeros(free.shape, dtype=bool)
    along_rows = _row_fronts(free, occupied, resolution_m, params)
    along_cols = _row_fronts(free.T, occupied.T, resolution_m, params).T
    return along_rows | along_cols


def front_zones(
    fronts: np.ndarray, free: np.ndarray, resolution_m: float, radius_m: float
) -> np.ndarray:
    """(H, W) bool: the `free` cells within `radius_m` [m] of a front cell, on either side,
    that are joined to it through such cells: as a door's zone, it does not reach through a
    wall into a room beside the alcove."""
    if not fronts.any():
        return np.zeros(fronts.shape, dtype=bool)
    near = (free | fronts) & (distance_to_false(~fronts) * resolution_m <= radius_m)
    pieces, _ = ndimage.label(near, structure=_EIGHT)
    joined = np.unique(pieces[fronts])
    return free & np.isin(pieces, joined[joined > 0])


def fronts_on_corridors(
    fronts: np.ndarray, rooms: np.ndarray, labels: dict[int, str]
) -> np.ndarray:
    """(H, W) bool: the connected pieces of `fronts` most of whose cells lie in rooms that
    `labels` (room id → category) names corridor, on (H, W) int room ids `rooms` (0 = none).
    Cubicles open onto a corridor or an aisle; a gap between two pieces of furniture, or at a
    room's narrowing, lies inside an office or a lab."""
    pieces, n = ndimage.label(fronts, structure=_EIGHT)
    keep = np.zeros(fronts.shape, dtype=bool)
    for index, box in enumerate(ndimage.find_objects(pieces), start=1):
        if box is None:
            continue
        cells = pieces[box] == index
        ids = rooms[box][cells]
        ids = ids[ids > 0]
        on_corridor = sum(labels.get(int(room_id)) == "corridor" for room_id in ids)
        if ids.size and on_corridor > ids.size / 2:
            keep[box] |= cells
    return keep


def _row_fronts(
    free: np.ndarray, occupied: np.ndarray, resolution_m: float, p: OpenFrontParams
) -> np.ndarray:
    """The fronts that lie along rows (`open_fronts`): the candidates of the compiled scan
    that have an alcove behind them."""
    out = np.zeros(free.shape, dtype=bool)

    def cells(metres: float) -> int:
        return max(1, int(round(metres / resolution_m)))

    free = np.ascontiguousarray(free)
    candidates = _front_candidates(
        free,
        np.ascontiguousarray(occupied),
        cells(p.min_gap_m),
        cells(p.max_gap_m),
        cells(p.open_m),
        cells(p.passage_m),
        cells(p.far_m),
    )
    n_depth, n_side, n_min_depth = cells(p.depth_m), cells(p.side_m), cells(p.min_depth_m)
    for r, c1, c2, side in candidates:
        if _is_alcove(free, r, c1, c2, side, n_depth, n_side, n_min_depth):
            out[r, c1 + 1 : c2] = True
    return out


@numba.njit(cache=True, nogil=True)
def _front_candidates(
    free: np.ndarray,
    occupied: np.ndarray,
    gap_lo: int,
    gap_hi: int,
    n_open: int,
    n_pass: int,
    n_far: int,
) -> list[tuple[int, int, int, int]]:  # pragma: no cover - compiled
    """(row, c1, c2, side) of every gap of gap_lo..gap_hi cells between two occupied cells c1
    and c2 of a row, mostly free, that passes `open_fronts`' tests on its open side (-side):
    both jambs end, its columns stay free for n_open rows, a passage n_pass rows out runs
    from n_pass beyond one jamb to n_pass beyond the other, and most columns end within n_far
    rows."""
    height, width = free.shape
    reach = max(n_open, n_pass, 3)  # the jamb test looks at the third row out
    found = [(0, 0, 0, 0)]  # numba types an empty list from its first item
    found.pop()
    for r in range(1, height - 1):
        c1 = -1
        for c2 in range(width):
            if not occupied[r, c2]:
                continue
            gap = c2 - c1 - 1
            if c1 >= 0 and gap_lo <= gap <= gap_hi:
                n_free = 0
                for c in range(c1 + 1, c2):
                    n_free += free[r, c]
                if n_free / gap >= FREE_SHARE:
                    for side in (1, -1):
                        if _open_side(
                            free, occupied, r, c1, c2, -side, reach, n_open, n_pass, n_far
                        ):
                            found.append((r, c1, c2, side))
            c1 = c2
    return found


@numba.njit(cache=True, nogil=True)
def _open_side(
    free: np.ndarray,
    occupied: np.ndarray,
    r: int,
    c1: int,
    c2: int,
    out: int,
    reach: int,
    n_open: int,
    n_pass: int,
    n_far: int,
) -> bool:  # pragma: no cover - compiled
    """`_front_candidates`' tests on the side `out` (+1: larger rows) of row r's gap c1..c2."""
    height, width = free.shape
    if not 0 <= r + out * reach < height:
        return False
    for k in (2, 3):  # both jambs end at this row (give or take a ragged cell)
        for jamb in (c1, c2):
            for c in range(max(jamb - 1, 0), min(jamb + 2, width)):
                if occupied[r + out * k, c]:
                    return False
    n_clear = 0
    for c in range(c1 + 1, c2):
        clear = True
        for k in range(1, n_open + 1):
            if not free[r + out * k, c]:
                clear = False
                break
        n_clear += clear
    if n_clear / (c2 - c1 - 1) < OPEN_SHARE:
        return False
    if c1 - n_pass < 0 or c2 + n_pass >= width:
        return False
    n_free = 0
    for c in range(c1 - n_pass, c2 + n_pass + 1):
        n_free += free[r + out * n_pass, c]
    if n_free / (c2 - c1 + 2 * n_pass + 1) < PASSAGE_SHARE:
        return False
    n_running_on = 0
    for c in range(c1 + 1, c2):
        k = 1
        while k <= n_far and 0 <= r + out * k < height and free[r + out * k, c]:
            k += 1
        n_running_on += k > n_far
    return n_running_on / (c2 - c1 - 1) < RUNNING_ON_SHARE


def _is_alcove(
    free: np.ndarray, r: int, c1: int, c2: int, side: int, depth: int, margin: int, min_depth: int
) -> bool:
    """Whether the free cells entered through row r's gap c1..c2 (exclusive) towards `side`
    (+1: larger rows) form an alcove: closed within `depth` rows and `margin` columns beyond
    the jambs, meeting the first row only within the gap, at least `min_depth` rows deep."""
    height, width = free.shape
    lo, hi = max(c1 - margin, 0), min(c2 + margin + 1, width)
    r0, r1 = (r + 1, min(r + 1 + depth, height)) if side > 0 else (max(r - depth, 0), r)
    box = free[r0:r1, lo:hi]
    if box.shape[0] < min_depth:
        return False
    labels, _ = ndimage.label(box, structure=_EIGHT)
    entry, far = (0, box.shape[0] - 1) if side > 0 else (box.shape[0] - 1, 0)
    entered = np.unique(labels[entry, c1 + 1 - lo : c2 - lo])
    entered = entered[entered > 0]
    if entered.size == 0:
        return False
    flood = np.isin(labels, entered)
    if flood[far].any() or flood[:, 0].any() or flood[:, -1].any():
        return False
    beside = flood[entry].copy()
    beside[c1 + 1 - lo : c2 - lo] = False
    if beside.any():
        return False
    reached = np.flatnonzero(flood.any(axis=1))
    return int(reached.max() - reached.min()) + 1 >= min_depth
