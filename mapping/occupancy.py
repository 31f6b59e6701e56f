"""A log-odds occupancy grid updated by vectorised ray casting of planar laser scans.

Each scan adds `log_odds_free` once to every cell a beam passes through and `log_odds_hit`
once to every cell a beam ends in (a hit wins over a pass in the same scan); values are
clamped. The grid either grows to take in newly seen space or keeps fixed bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from mapping.errors import GridError
from mapping.geometry import GridGeometry, Pose2D
from perception.sensors import LaserScan

MISSION_RESOLUTION_M = (0.01, 0.5)
"""The cell sizes [m] a mission's growing grid may have: finer makes a building's grid
billions of cells, coarser loses every door."""


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class OccupancyParams:
    """The inverse sensor model, the clamping bounds and the thresholds of the masks.

    Log-odds are natural logarithms of p / (1 − p). A cell is *occupied* when its
    probability is ≥ `occupied_thresh`, *free* when ≤ `free_thresh`, and *unknown* otherwise
    (a cell never observed has p = 0.5). With the defaults one hit makes a cell occupied
    (p = 0.70) and one pass makes it free (p = 0.40).
    `grow_margin_m` is the space [m] added around the seen area whenever a growing grid grows;
    it grows as soon as a scan reaches within half that of an edge.
    """

    log_odds_hit: float = 0.85
    log_odds_free: float = -0.4
    log_odds_min: float = -2.0
    log_odds_max: float = 3.5
    occupied_thresh: float = 0.65
    free_thresh: float = 0.45
    grow_margin_m: float = 2.0

    def __post_init__(self) -> None:
        if not self.log_odds_hit > 0.0:
            raise GridError(f"log_odds_hit {self.log_odds_hit} must be > 0")
        if not self.log_odds_free < 0.0:
            raise GridError(f"log_odds_free {self.log_odds_free} must be < 0")
        if not self.log_odds_min < 0.0 < self.log_odds_max:
            raise GridError(
                f"clamping bounds [{self.log_odds_min}, {self.log_odds_max}] must contain 0"
            )
        if not 0.0 < self.free_thresh < 0.5 < self.occupied_thresh < 1.0:
            raise GridError(
                f"thresholds free {self.free_thresh} / occupied {self.occupied_thresh} must "
                "satisfy 0 < free < 0.5 < occupied < 1"
            )
        if not (math.isfinite(self.grow_margin_m) and self.grow_margin_m >= 0.0):
            raise GridError(f"grow_margin_m {self.grow_margin_m} must be ≥ 0")

    @property
    def occupied_log_odds(self) -> float:
        """The occupied threshold as log-odds."""
        return _logit(self.occupied_thresh)

    @property
    def free_log_odds(self) -> float:
        """The free threshold as log-odds."""
        return _logit(self.free_thresh)


class OccupancyGrid:
    """A float32 log-odds layer on a `GridGeometry` (row 0 at the smallest y, as in ROS).

    Build one with `OccupancyGrid.growing(resolution_m)` (starts empty and grows, keeping
    its cells on the lattice of multiples of the resolution) or
    `OccupancyGrid.fixed(geometry)` (beams outside the bounds are cut off).

    Contacts (`mark_contacts`, or `contacts` here: (K, 2) [m, map frame]) are obstacles the
    bumper felt: their cells are occupied at the log-odds maximum and stay so, whatever the
    scans say, since what a bumper meets (a chair's star base, a low step) is what the laser
    does not see.

    The *vouched* layer (`vouched_log_odds`, made by the first `update` given `vouch_from_m`,
    or passed in here) takes the same scans, but each beam clears it only from where that
    beam sees low enough to vouch for the floor (VirtualLaser.band_seen_from_m): a depth
    camera 0.5 m up looks over a chair's star base nearer than about 1.1 m, and a seat nearer
    than its minimum range reads nothing while the rows above see the far wall. The main
    layer counts such cells free (they were looked over, so frontiers and coverage need
    them); a planner should not trust them as much (`unvouched_mask`, `vouched_occupied_mask`).
    """

    def __init__(
        self,
        geometry: GridGeometry,
        log_odds: np.ndarray | None = None,
        *,
        params: OccupancyParams | None = None,
        grows: bool = False,
        contacts: np.ndarray | None = None,
        vouched_log_odds: np.ndarray | None = None,
    ) -> None:
        self._params = params or OccupancyParams()
        self._grows = grows
        self._geometry = geometry
        self._revision = 0
        self._contacts = np.zeros((0, 2))
        if log_odds is None:
            self._log_odds = np.zeros(geometry.shape, dtype=np.float32)
        else:
            self._log_odds = self._checked_layer(log_odds, "log-odds")
        self._vouched: np.ndarray | None = None
        if vouched_log_odds is not None:
            self._vouched = self._checked_layer(vouched_log_odds, "vouched log-odds")
        if contacts is not None:
            self._add_contacts(contacts)

    def _checked_layer(self, layer: np.ndarray, name: str) -> np.ndarray:
        """A C-contiguous float32 copy of `layer`, clamped; GridError for a wrong shape or NaN."""
        if layer.shape != self._geometry.shape:
            raise GridError(
                f"{name} shape {layer.shape} does not match the grid {self._geometry.shape}"
            )
        if not np.all(np.isfinite(layer)):
            raise GridError(f"{name} layer contains NaN or inf")
        return np.clip(
            layer.astype(np.float32, order="C"),
            self._params.log_odds_min,
            self._params.log_odds_max,
        )

    @staticmethod
    def growing(resolution_m: float = 0.05, params: OccupancyParams | None = None) -> OccupancyGrid:
        """An empty grid (0 × 0 cells) that grows as scans see new space."""
        return OccupancyGrid(GridGeometry(resolution_m, 0.0, 0.0, 0, 0), params=params, grows=True)

    @staticmethod
    def fixed(geometry: GridGeometry, params: OccupancyParams | None = None) -> OccupancyGrid:
        """An all-unknown grid with fixed bounds."""
        return OccupancyGrid(geometry, params=params, grows=False)

    # ----------------------------------------------------------------- accessors
    @property
    def geometry(self) -> GridGeometry:
        """The grid's geometry (changes when a growing grid grows)."""
        return self._geometry

    @property
    def params(self) -> OccupancyParams:
        """The sensor model and thresholds."""
        return self._params

    @property
    def grows(self) -> bool:
        """True when the grid enlarges itself to take in new space."""
        return self._grows

    @property
    def revision(self) -> int:
        """How many `update`s have integrated a beam into this grid (a new grid or a copy
        starts at 0): a result computed from this same object stays current while its
        revision is unchanged. Compare revisions of one object only, never of two grids."""
        return self._revision

    @property
    def log_odds(self) -> np.ndarray:
        """(H, W) float32 log-odds, a read-only view (row 0 at the smallest y)."""
        return _read_only(self._log_odds)

    @property
    def contacts(self) -> np.ndarray:
        """(K, 2) float64 [m, map frame]: the points marked by `mark_contacts`, read-only."""
        return _read_only(self._contacts)

    @property
    def vouched_log_odds(self) -> np.ndarray | None:
        """(H, W) float32 log-odds of the vouched layer (class docstring), a read-only view;
        None until an `update` was given `vouch_from_m`."""
        return None if self._vouched is None else _read_only(self._vouched)

    def copy(self) -> OccupancyGrid:
        """An independent copy."""
        return OccupancyGrid(
            self._geometry,
            self._log_odds.copy(),
            params=self._params,
            grows=self._grows,
            contacts=self._contacts,
            vouched_log_odds=self._vouched,
        )

    def probability(self) -> np.ndarray:
        """(H, W) float32 occupancy probability in [0, 1]; 0.5 where never observed."""
        return (1.0 / (1.0 + np.exp(-self._log_odds))).astype(np.float32)

    def occupied_mask(self) -> np.ndarray:
        """(H, W) bool: probability ≥ `params.occupied_thresh`."""
        return self._log_odds >= np.float32(self._params.occupied_log_odds)

    def free_mask(self) -> np.ndarray:
        """(H, W) bool: probability ≤ `params.free_thresh`."""
        return self._log_odds <= np.float32(self._params.free_log_odds)

    def unknown_mask(self) -> np.ndarray:
        """(H, W) bool: neither free nor occupied (never observed, or undecided)."""
        return ~(self.occupied_mask() | self.free_mask())

    def vouched_occupied_mask(self) -> np.ndarray:
        """(H, W) bool: occupied in the vouched layer (all False without one): what was seen
        as an obstacle and since cleared only by beams that looked over it."""
        if self._vouched is None:
            return np.zeros(self._geometry.shape, dtype=bool)
        return self._vouched >= np.float32(self._params.occupied_log_odds)

    def unvouched_mask(self) -> np.ndarray:
        """(H, W) bool: free in the main layer, not free in the vouched one (all False
        without one): free space no beam has vouched for down to the floor."""
        if self._vouched is None:
            return np.zeros(self._geometry.shape, dtype=bool)
        return self.free_mask() & (self._vouched > np.float32(self._params.free_log_odds))

    def to_ros(self) -> np.ndarray:
        """(H, W) int8 ROS OccupancyGrid values: −1 where `unknown_mask()`, else round(100·p).

        Row 0 is the smallest y, as in nav_msgs/OccupancyGrid's row-major data.
        """
        values = np.rint(self.probability() * 100.0).astype(np.int8)
        values[self.unknown_mask()] = -1
        return values

    # ----------------------------------------------------------------- updates
    def mark_contacts(self, points_xy_m: np.ndarray) -> None:
        """Mark (K, 2) points [m, map frame] where the bumper met an obstacle: their cells
        become occupied at the log-odds maximum, now and after every later `update`. A
        growing grid grows to take them in; GridError for non-finite points, or points outside
        a fixed grid."""
        if self._add_contacts(points_xy_m):
            self._revision += 1

    def mark_contacts_of(self, other: OccupancyGrid) -> None:
        """Mark the contacts of `other` that lie on this grid (a SLAM node's new map takes
        over what the bumper felt on the last one; those off it are dropped)."""
        points = other.contacts
        cells = self._geometry.world_to_cell(points[:, 0], points[:, 1])
        self.mark_contacts(points[self._geometry.contains(cells[:, 0], cells[:, 1])])

    def _add_contacts(self, points_xy_m: np.ndarray) -> bool:
        """mark_contacts without the revision (a new grid starts at 0); whether any were added."""
        points = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(points)):
            raise GridError(f"contact points {points.tolist()} must be finite")
        if points.size == 0:
            return False
        if self._grows:
            lo, hi = points.min(axis=0), points.max(axis=0)
            self._grow_to_cover(float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))
        cells = self._geometry.world_to_cell(points[:, 0], points[:, 1])
        if not np.all(self._geometry.contains(cells[:, 0], cells[:, 1])):
            raise GridError(f"contact points {points.tolist()} lie outside the grid")
        self._contacts = np.concatenate([self._contacts, points])
        self._pin_contacts()
        return True

    def _pin_contacts(self) -> None:
        if self._contacts.size:
            cells = self._geometry.world_to_cell(self._contacts[:, 0], self._contacts[:, 1])
            for layer in (self._log_odds, self._vouched):
                if layer is not None:
                    layer[cells[:, 0], cells[:, 1]] = np.float32(self._params.log_odds_max)

    def update(
        self,
        scan: LaserScan,
        pose: Pose2D,
        *,
        max_range_m: float | None = None,
        no_return_clear_m: float | np.ndarray | None = None,
        clear_from_m: float | np.ndarray | None = None,
        vouch_from_m: float | np.ndarray | None = None,
    ) -> int:
        """Integrate one scan taken with the scan frame at `pose` (map frame); returns beams used.

        Per beam: NaN, −inf and ranges below `range_min` are skipped; a range ≥ `range_max`
        (+inf, or range_max + inf_epsilon) is a ray with no return, which clears cells up to
        `range_max` and marks nothing; other ranges clear up to the hit and mark the hit cell.
        `max_range_m` [m], when given, shortens every ray to at most that length (a hit
        beyond it counts as no return), as a mapper's usable range. `no_return_clear_m` [m],
        when given, shortens rays with no return further; 0 skips them (for lasers whose
        no-return code also means a failed reading, as the SICKs of the CARMEN logs). It may
        be one value or one per beam, shape (N,) (for a depth camera that can tell, beam by
        beam, whether "no return" means "nothing near", see VirtualLaser.floor_seen).
        `clear_from_m` [m], one value or one per beam: cells nearer the origin than this are
        not cleared by that beam (a depth camera blind closer than its minimum range cannot
        vouch for the space there, see VirtualLaser.near_blocked); hits are marked as usual.
        `vouch_from_m` [m], one value or one per beam: the vouched layer (class docstring;
        made here the first time) takes the scan as the main layer does, but each beam clears
        it only from the larger of this and `clear_from_m` on. A grid that has the layer
        gives it every scan: one without `vouch_from_m` vouches from `clear_from_m`.
        """
        ranges = np.asarray(scan.ranges, dtype=np.float64)
        if ranges.size == 0:
            return 0
        reach_m = float(scan.range_max)
        if max_range_m is not None:
            if not (math.isfinite(max_range_m) and max_range_m > 0.0):
                raise GridError(f"max_range_m {max_range_m} must be a positive number")
            reach_m = min(reach_m, max_range_m)
        if not (math.isfinite(reach_m) and reach_m > 0.0):
            raise GridError(f"scan range_max {scan.range_max} must be a positive number")

        clear_m = np.full(ranges.shape, reach_m)
        if no_return_clear_m is not None:
            wanted = np.asarray(no_return_clear_m, dtype=np.float64)
            if wanted.ndim == 1 and wanted.shape != ranges.shape:
                raise GridError(
                    f"no_return_clear_m has {wanted.size} values for a scan of {ranges.size} beams"
                )
            if wanted.ndim > 1 or not (np.all(np.isfinite(wanted)) and np.all(wanted >= 0.0)):
                raise GridError(f"no_return_clear_m {no_return_clear_m} must be ≥ 0")
            clear_m = np.minimum(clear_m, wanted)

        clear_from = _per_beam(clear_from_m, ranges.size, "clear_from_m")
        # Without vouch_from_m the scan vouches for all it clears (a planar laser's does).
        vouch_from = clear_from
        if vouch_from_m is not None:
            vouch_from = np.maximum(
                _per_beam(vouch_from_m, ranges.size, "vouch_from_m"), clear_from
            )

        with np.errstate(invalid="ignore"):
            usable = ~np.isnan(ranges) & (ranges >= scan.range_min) & (ranges > 0.0)
            hit = usable & (ranges < reach_m) & (ranges < scan.range_max)
            usable &= hit | (clear_m > 0.0)
        if not np.any(usable):
            return 0
        length_m = np.where(hit, ranges, clear_m)[usable]
        hit = hit[usable]
        angles = scan.angles_rad()[usable] + pose.yaw_rad
        end_x = pose.x_m + length_m * np.cos(angles)
        end_y = pose.y_m + length_m * np.sin(angles)
        if self._grows:
            self._grow_to_cover(
                min(pose.x_m, float(end_x.min())),
                max(pose.x_m, float(end_x.max())),
                min(pose.y_m, float(end_y.min())),
                max(pose.y_m, float(end_y.max())),
            )
        self._cast(self._log_odds, pose, end_x, end_y, hit, clear_from[usable] / length_m)
        if vouch_from_m is not None and self._vouched is None:
            self._vouched = np.zeros(self._geometry.shape, dtype=np.float32)
        if self._vouched is not None:
            self._cast(self._vouched, pose, end_x, end_y, hit, vouch_from[usable] / length_m)
        self._pin_contacts()
        self._revision += 1
        return int(length_m.size)

    def _cast(
        self,
        layer: np.ndarray,
        pose: Pose2D,
        end_x: np.ndarray,
        end_y: np.ndarray,
        hit: np.ndarray,
        clear_from_frac: np.ndarray,
    ) -> None:
        """Clear `layer` along each ray from `clear_from_frac` (fraction of its length) to its
        end and mark the hits."""
        g = self._geometry
        res = g.resolution_m
        p = self._params
        _cast_kernel(
            layer,
            (pose.x_m - g.origin_x_m) / res,
            (pose.y_m - g.origin_y_m) / res,
            (end_x - g.origin_x_m) / res,
            (end_y - g.origin_y_m) / res,
            hit,
            clear_from_frac,
            self._grows,
            np.float32(p.log_odds_free),
            np.float32(p.log_odds_min),
            np.float32(p.log_odds_hit),
            np.float32(p.log_odds_max),
        )

    def _grow_to_cover(self, x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> None:
        g = self._geometry
        res = g.resolution_m
        margin = self._params.grow_margin_m
        if g.width > 0 and g.height > 0:
            # Grow before seen space comes within half the margin of an edge: beyond the edge
            # there are no unknown cells, so a corridor seen up to it would have no frontier.
            keep = 0.5 * margin
            x_end = g.origin_x_m + g.width * res
            y_end = g.origin_y_m + g.height * res
            if (
                x_lo - keep >= g.origin_x_m
                and y_lo - keep >= g.origin_y_m
                and x_hi + keep < x_end
                and y_hi + keep < y_end
            ):
                return
        # Cell index bounds on the global lattice (cell i covers [i·res, (i+1)·res)).
        lo_c = math.floor((x_lo - margin) / res)
        hi_c = math.floor((x_hi + margin) / res)
        lo_r = math.floor((y_lo - margin) / res)
        hi_r = math.floor((y_hi + margin) / res)
        if g.width > 0 and g.height > 0:
            old_c = round(g.origin_x_m / res)
            old_r = round(g.origin_y_m / res)
            lo_c, hi_c = min(lo_c, old_c), max(hi_c, old_c + g.width - 1)
            lo_r, hi_r = min(lo_r, old_r), max(hi_r, old_r + g.height - 1)
        width, height = hi_c - lo_c + 1, hi_r - lo_r + 1
        if width * height > 400_000_000:
            raise GridError(
                f"growing to {width}x{height} cells at {res} m: the scan reaches "
                f"x [{x_lo:.1f}, {x_hi:.1f}] m, y [{y_lo:.1f}, {y_hi:.1f}] m"
            )
        r_off = round(g.origin_y_m / res) - lo_r
        c_off = round(g.origin_x_m / res) - lo_c

        def grown(old: np.ndarray) -> np.ndarray:
            layer = np.zeros((height, width), dtype=np.float32)
            if g.width > 0 and g.height > 0:
                layer[r_off : r_off + g.height, c_off : c_off + g.width] = old
            return layer

        self._log_odds = grown(self._log_odds)
        if self._vouched is not None:
            self._vouched = grown(self._vouched)
        self._geometry = GridGeometry(res, lo_c * res, lo_r * res, width, height)


def _read_only(array: np.ndarray) -> np.ndarray:
    """A view of `array` that cannot be written through."""
    view = array.view()
    view.flags.writeable = False
    return view


def _per_beam(value: float | np.ndarray | None, beams: int, name: str) -> np.ndarray:
    """(beams,) float64 ranges [m] from one value or one per beam (zeros for None);
    GridError for another count, a negative or a non-finite value."""
    if value is None:
        return np.zeros(beams)
    start = np.asarray(value, dtype=np.float64)
    if start.ndim > 1 or (start.ndim == 1 and start.size != beams):
        raise GridError(f"{name} has {start.size} values for a scan of {beams} beams")
    if not (np.all(np.isfinite(start)) and np.all(start >= 0.0)):
        raise GridError(f"{name} {value} must be ≥ 0")
    return np.broadcast_to(start, (beams,))


@numba.njit(cache=True)
def _cast_kernel(
    log_odds: np.ndarray,
    c0: float,
    r0: float,
    end_c: np.ndarray,
    end_r: np.ndarray,
    hit: np.ndarray,
    clear_from_frac: np.ndarray,
    grows: bool,
    l_free: np.float32,
    l_min: np.float32,
    l_hit: np.float32,
    l_max: np.float32,
) -> None:  # pragma: no cover - compiled
    """Cast the rays from (c0, r0) to (end_c, end_r) ((N,) float64), in continuous cell
    coordinates (col, row), into `log_odds` ((H, W) float32, C-contiguous, updated in place).

    A ray samples one point per cell step along its major axis (an 8-connected DDA line, in
    float32) from `clear_from_frac` (N,) of its length on, up to the cell before its end when
    `hit` (N,) bool, else up to its end cell: each distinct sampled cell gets l_free once
    (floored at l_min); then each end cell of a hit gets l_hit once on its value from before
    the scan (capped at l_max), so that a hit wins over a pass. A growing grid covers every
    ray (a sample a hair outside is clamped onto the border); a fixed one drops what lies
    outside."""
    h, w = log_odds.shape
    flat = log_odds.reshape(-1)  # a view: the grid's array is C-contiguous
    c0f, r0f = np.float32(c0), np.float32(r0)
    n = end_c.size
    hits = np.empty(n, dtype=np.int64)
    n_hits = 0
    cap = 0
    for i in range(n):
        dc, dr = end_c[i] - c0, end_r[i] - r0
        cap += int(max(math.ceil(max(abs(dc), abs(dr))), 1.0)) + 1
        if not hit[i]:
            continue
        col, row = math.floor(c0 + dc), math.floor(r0 + dr)
        if grows:
            col, row = min(max(col, 0), w - 1), min(max(row, 0), h - 1)
        elif not (0 <= row < h and 0 <= col < w):
            continue
        hits[n_hits] = row * w + col
        n_hits += 1
    before = flat[hits[:n_hits]]  # a copy, taken before the passes below
    cells = np.empty(cap, dtype=np.int64)
    m = 0
    lo_r, hi_r, lo_c, hi_c = h, -1, w, -1
    for i in range(n):
        dc, dr = end_c[i] - c0, end_r[i] - r0
        steps = max(math.ceil(max(abs(dc), abs(dr))), 1.0)
        samples = int(steps) if hit[i] else int(steps) + 1
        s32, dc32, dr32 = np.float32(steps), np.float32(dc), np.float32(dr)
        start = np.float32(clear_from_frac[i])
        for j in range(samples):
            t = np.float32(j) / s32
            if t < start:
                continue
            col_f, row_f = c0f + t * dc32, r0f + t * dr32
            if not grows and not (0 <= row_f < h and 0 <= col_f < w):
                continue
            col, row = int(col_f), int(row_f)  # truncation is floor: samples are ≥ 0
            if grows:
                col, row = min(col, w - 1), min(row, h - 1)
            cells[m] = row * w + col
            m += 1
            lo_r, hi_r = min(lo_r, row), max(hi_r, row)
            lo_c, hi_c = min(lo_c, col), max(hi_c, col)
    if m:
        bw = hi_c - lo_c + 1
        done = np.zeros((hi_r - lo_r + 1) * bw, dtype=np.bool_)
        for c in cells[:m]:
            key = (c // w - lo_r) * bw + (c % w - lo_c)
            if not done[key]:
                done[key] = True
                flat[c] = max(flat[c] + l_free, l_min)
    for k in range(n_hits):
        flat[hits[k]] = min(before[k] + l_hit, l_max)
