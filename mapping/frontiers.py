"""Frontiers (Yamauchi), their goals, information gain and utility, and the goal choice.

A frontier cell is a known-free cell with an unknown 4-neighbour; frontiers are its 8-connected
clusters. Each is scored by one of three strategies (the paper's utility, Yamauchi's nearest,
explore_lite's cost); a blacklist with expiry and a hysteresis decide which goal to pursue.
All functions are pure; the mission's behaviours call them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numba
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from mapping.costmap import CostMap
from mapping.distance import distance_to_false
from mapping.errors import MappingError, NoFrontierError
from mapping.geometry import GridGeometry

_EIGHT = np.ones((3, 3), dtype=bool)
STRATEGIES = ("utility", "nearest", "explore_lite")


@dataclass(frozen=True)
class FrontierParams:
    """Frontier extraction and scoring parameters.

    min_size_m [m]: a cluster's size is its cell count × resolution (explore_lite's measure);
    smaller clusters are dropped (explore_lite's min_frontier_size default, 0.75 m).
    goal_radius_m [m]: the goal is the reachable, non-lethal cell nearest the centroid among
    those within this distance of a cell of the cluster.
    sensor_range_m [m]: range of the information-gain sweep (the Xtion's reliable 3.5 m).
    utility_lambda [m² per m]: U = gain_m2 − utility_lambda · path_cost_m, i.e. how many square
    metres of newly seen space are worth one extra metre of travel.
    potential_scale, gain_scale: explore_lite's weights (defaults 3.0 and 1.0 in m-explore-ros2).
    min_unknown_area_m2 [m²]: unknown regions (8-connected) smaller than this are pockets — the
    inside of furniture, the gap behind a cabinet, a corner no view reaches — not unexplored
    space, so they make no frontier and add no gain (every strategy sees the same frontiers).
    min_gain_m2 [m²]: the utility strategy drops frontiers whose sweep would reveal less (the
    floor of a desk's footprint: not worth a trip and a 360° sweep).
    min_gain_per_m [m² per m]: ... and asks this much more gain for every metre of path, so
    that a leftover of a few square metres across the building (the tail of a mission, where
    trips of 20–50 m each revealed 1.5–3 m² on office_a) is not worth the trip either.
    route_lambda [m² per m]: exploration.choose_goal's utility also loses this much for every
    metre of the tour through the other frontiers that would follow it (mapping.frontier_route);
    0 leaves the greedy utility. route_cap_m [m]: the path costs between frontiers are
    searched this far; farther pairs get a bound.
    """

    min_size_m: float = 0.75
    goal_radius_m: float = 1.0
    sensor_range_m: float = 3.5
    utility_lambda: float = 1.0
    potential_scale: float = 3.0
    gain_scale: float = 1.0
    min_unknown_area_m2: float = 1.0
    min_gain_m2: float = 1.5
    min_gain_per_m: float = 0.1
    route_lambda: float = 0.25
    route_cap_m: float = 25.0

    def __post_init__(self) -> None:
        for name in (
            "min_size_m",
            "goal_radius_m",
            "sensor_range_m",
            "utility_lambda",
            "min_unknown_area_m2",
            "min_gain_m2",
            "min_gain_per_m",
            "route_lambda",
            "route_cap_m",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise MappingError(f"frontier parameter {name} {value} must be finite and ≥ 0")
        if not self.sensor_range_m > 0.0:  # no gain anywhere: the mission would end at once
            raise MappingError(
                f"frontier parameter sensor_range_m {self.sensor_range_m} must be > 0"
            )


@dataclass(frozen=True, eq=False)
class Frontier:
    """One frontier cluster.

    cells: (K, 2) int64 (row, col) of its frontier cells. centroid_xy_m: mean of their centres
    [m, map frame]. goal_cell / goal_xy_m: where the robot should go to see it. size_m: cell
    count × resolution [m].
    """

    cells: np.ndarray
    centroid_xy_m: tuple[float, float]
    goal_cell: tuple[int, int]
    goal_xy_m: tuple[float, float]
    size_m: float


@dataclass(frozen=True, eq=False)
class ScoredFrontier:
    """A frontier with its cost and gain; `score` is larger for better (strategy dependent).

    path_cost_m: cost-map path cost [m] from the robot to the goal. gain_m2: unknown area [m²]
    the sweep at the goal could see. score units: m² (utility), m (nearest: −cost),
    explore_lite: −(potential_scale · d · res − gain_scale · size_m), as that package computes.
    """

    frontier: Frontier
    path_cost_m: float
    gain_m2: float
    score: float


def open_unknown(unknown: np.ndarray, resolution_m: float, min_area_m2: float) -> np.ndarray:
    """(H, W) bool: the unknown cells of 8-connected unknown regions of at least
    `min_area_m2` [m²]; smaller regions are pockets no sweep can or need see into."""
    unknown = np.asarray(unknown, dtype=bool)
    labels, n = ndimage.label(unknown, structure=_EIGHT)
    if n == 0:
        return unknown
    area_m2 = np.bincount(labels.ravel(), minlength=n + 1) * resolution_m**2
    big = area_m2 >= min_area_m2
    big[0] = False
    return big[labels]


def frontier_mask(free: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """(H, W) bool: known-free cells with at least one unknown 4-neighbour."""
    free, unknown = _masks(free, unknown)
    touch = np.zeros_like(unknown)
    touch[1:, :] |= unknown[:-1, :]
    touch[:-1, :] |= unknown[1:, :]
    touch[:, 1:] |= unknown[:, :-1]
    touch[:, :-1] |= unknown[:, 1:]
    return free & touch


@dataclass(frozen=True, eq=False)
class FrontierClusters:
    """Frontier cells grouped into 8-connected clusters.

    cells: (K, 2) int64 (row, col) of the frontier cells of kept clusters, grouped by
    cluster. cluster: (K,) int64, the cluster index 0..N-1 of each cell. sizes: (N,) int64
    cell counts. centroids: (N, 2) float64 (row, col) in cell units, the mean of the cells.
    """

    cells: np.ndarray
    cluster: np.ndarray
    sizes: np.ndarray
    centroids: np.ndarray

    def __len__(self) -> int:
        return int(self.sizes.size)

    def cells_of(self, index: int) -> np.ndarray:
        """(k, 2) cells of cluster `index`."""
        start = int(self.sizes[:index].sum())
        return self.cells[start : start + int(self.sizes[index])]


# The 4 of the 8 neighbour offsets that come later in row-major order: each edge once.
_FORWARD = ((0, 1), (1, -1), (1, 0), (1, 1))


def frontier_clusters(
    free: np.ndarray, unknown: np.ndarray, resolution_m: float, min_size_m: float
) -> FrontierClusters:
    """Frontier clusters without recursion: connected components (8-connected) of the
    sparse graph of frontier cells, so the cost follows the number of frontier cells, not
    the grid's size. Clusters smaller than min_size_m (cells × resolution) are dropped.
    """
    mask = frontier_mask(free, unknown)
    w = mask.shape[1]
    flat = np.flatnonzero(mask)
    rr, cc = np.divmod(flat, w)
    if flat.size == 0:
        empty = np.zeros(0, np.int64)
        return FrontierClusters(np.zeros((0, 2), np.int64), empty, empty, np.zeros((0, 2)))
    src, dst = [], []
    for dr, dc in _FORWARD:
        nr, nc = rr + dr, cc + dc
        target = nr * w + nc
        pos = np.minimum(np.searchsorted(flat, target), flat.size - 1)
        hit = (nr < mask.shape[0]) & (nc >= 0) & (nc < w) & (flat[pos] == target)
        src.append(np.flatnonzero(hit))
        dst.append(pos[hit])
    edges = np.concatenate(src), np.concatenate(dst)
    graph = coo_matrix((np.ones(edges[0].size, bool), edges), shape=(flat.size, flat.size))
    n, ids = connected_components(graph, directed=False)
    sizes = np.bincount(ids, minlength=n)
    keep = sizes * resolution_m >= min_size_m - 1e-9
    new_id = np.cumsum(keep) - 1  # index among kept clusters
    kept = keep[ids]
    order = np.argsort(new_id[ids[kept]], kind="stable")
    cells = np.stack([rr[kept], cc[kept]], axis=1)[order].astype(np.int64)
    cluster = new_id[ids[kept]][order].astype(np.int64)
    k_sizes = sizes[keep].astype(np.int64)
    sum_r = np.bincount(cluster, weights=cells[:, 0], minlength=k_sizes.size)
    sum_c = np.bincount(cluster, weights=cells[:, 1], minlength=k_sizes.size)
    cent = (
        np.stack([sum_r / k_sizes, sum_c / k_sizes], axis=1) if k_sizes.size else np.zeros((0, 2))
    )
    return FrontierClusters(cells, cluster, k_sizes, cent)


def find_frontiers(
    free: np.ndarray,
    unknown: np.ndarray,
    costmap: CostMap,
    reachable: np.ndarray,
    params: FrontierParams | None = None,
) -> list[Frontier]:
    """Frontiers that have a goal: a non-lethal cell in `reachable` near the cluster.

    free, unknown: (H, W) bool on costmap.geometry. reachable: (H, W) bool, cells the robot can
    get to (e.g. np.isfinite(cost_to_go(...))). Clusters with no such cell within
    goal_radius_m are left out (they are unreachable for now).
    """
    p = params or FrontierParams()
    geo = costmap.geometry
    reachable = np.asarray(reachable, dtype=bool)
    if reachable.shape != geo.shape:
        raise MappingError(f"reachable mask has shape {reachable.shape}, grid is {geo.shape}")
    clusters = frontier_clusters(free, unknown, geo.resolution_m, p.min_size_m)
    ok = reachable & costmap.traversable
    r_cells = int(math.ceil(p.goal_radius_m / geo.resolution_m))
    out: list[Frontier] = []
    for i in range(len(clusters)):
        cells = clusters.cells_of(i)
        r0 = max(0, int(cells[:, 0].min()) - r_cells)
        c0 = max(0, int(cells[:, 1].min()) - r_cells)
        r1 = min(geo.height, int(cells[:, 0].max()) + 1 + r_cells)
        c1 = min(geo.width, int(cells[:, 1].max()) + 1 + r_cells)
        cluster = np.zeros((r1 - r0, c1 - c0), dtype=bool)
        cluster[cells[:, 0] - r0, cells[:, 1] - c0] = True
        near = distance_to_false(~cluster) <= r_cells
        cand = near & ok[r0:r1, c0:c1]
        if not cand.any():
            continue
        cr, cc = np.nonzero(cand)
        cen = clusters.centroids[i]
        k = int(np.argmin((cr + r0 - cen[0]) ** 2 + (cc + c0 - cen[1]) ** 2))
        goal = (int(cr[k] + r0), int(cc[k] + c0))
        cx, cy = (float(v) for v in _cell_units_to_world(geo, cen[0], cen[1]))
        gx, gy = (float(v) for v in geo.cell_to_world(goal[0], goal[1]))
        out.append(
            Frontier(
                cells=cells,
                centroid_xy_m=(cx, cy),
                goal_cell=goal,
                goal_xy_m=(gx, gy),
                size_m=float(clusters.sizes[i] * geo.resolution_m),
            )
        )
    return out


def information_gain_m2(
    goal_xy_m: tuple[float, float],
    unknown: np.ndarray,
    occupied: np.ndarray,
    geometry: GridGeometry,
    range_m: float = 3.5,
) -> float:
    """Unknown area [m²] within range_m of the goal that a 360° sweep there could see.

    Rays (one per cell of arc at range_m) are sampled every half cell; a ray stops at the
    first occupied cell or the grid's edge; unknown cells do not stop it. Each unknown cell
    hit by a ray is counted once.
    """
    unknown, occupied = _masks(unknown, occupied)
    res = geometry.resolution_m
    dx, dy = _sweep_offsets_m(res, range_m)
    if dx.size == 0:  # a range under half a cell samples nothing
        return 0.0
    cells = _swept_unknown_cells(
        goal_xy_m[0], goal_xy_m[1], dx, dy, geometry.origin_x_m, geometry.origin_y_m, res,
        unknown, occupied,
    )  # fmt: skip
    return float(cells * res * res)


@numba.njit(cache=True)
def _swept_unknown_cells(
    x_m: float,
    y_m: float,
    dx: np.ndarray,
    dy: np.ndarray,
    origin_x_m: float,
    origin_y_m: float,
    res: float,
    unknown: np.ndarray,
    occupied: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """How many distinct unknown cells the rays (dx, dy: (rays, samples) offsets [m] from
    (x_m, y_m)) reach before their first occupied cell or the grid's edge."""
    h, w = unknown.shape
    n_rays, n_samples = dx.shape
    rows = np.empty((n_rays, n_samples), dtype=np.int64)
    cols = np.empty((n_rays, n_samples), dtype=np.int64)
    for i in range(n_rays):
        for j in range(n_samples):
            cols[i, j] = math.floor((x_m + dx[i, j] - origin_x_m) / res)
            rows[i, j] = math.floor((y_m + dy[i, j] - origin_y_m) / res)
    r0, c0 = rows.min(), cols.min()
    span = cols.max() - c0 + 1
    counted = np.zeros((rows.max() - r0 + 1) * span, dtype=np.bool_)
    n = 0
    for i in range(n_rays):
        for j in range(n_samples):
            r, c = rows[i, j], cols[i, j]
            if r < 0 or r >= h or c < 0 or c >= w or occupied[r, c]:
                break
            k = (r - r0) * span + (c - c0)
            if unknown[r, c] and not counted[k]:
                counted[k] = True
                n += 1
    return n


@functools.lru_cache(maxsize=4)
def _sweep_offsets_m(resolution_m: float, range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(rays, samples) x and y offsets [m] of information_gain_m2's ray samples."""
    n_rays = max(8, int(math.ceil(2.0 * math.pi * range_m / resolution_m)))
    ang = np.linspace(0.0, 2.0 * math.pi, n_rays, endpoint=False)
    radii = np.arange(0.5 * resolution_m, range_m + 1e-9, 0.5 * resolution_m)
    dx = np.cos(ang)[:, None] * radii[None, :]
    dy = np.sin(ang)[:, None] * radii[None, :]
    dx.flags.writeable = False
    dy.flags.writeable = False
    return dx, dy


def score_frontiers(
    frontiers: list[Frontier],
    strategy: str,
    robot_xy_m: tuple[float, float],
    path_cost_m: np.ndarray,
    unknown: np.ndarray,
    occupied: np.ndarray,
    geometry: GridGeometry,
    params: FrontierParams | None = None,
) -> list[ScoredFrontier]:
    """Score every frontier with the named strategy, best first.

    path_cost_m: (H, W) float64 from astar.cost_to_go (one wavefront costs every goal).
    Frontiers whose goal has an infinite path cost are left out, and for `utility` those
    whose gain is under params.min_gain_m2 + params.min_gain_per_m · path cost.
    """
    if strategy not in STRATEGIES:
        raise MappingError(f"unknown frontier strategy {strategy!r}; expected one of {STRATEGIES}")
    p = params or FrontierParams()
    res = geometry.resolution_m
    scored: list[ScoredFrontier] = []
    for f in frontiers:
        cost = float(path_cost_m[f.goal_cell])
        if not math.isfinite(cost):
            continue
        if strategy == "utility":
            gain = information_gain_m2(f.goal_xy_m, unknown, occupied, geometry, p.sensor_range_m)
            if gain < p.min_gain_m2 + p.min_gain_per_m * cost:
                continue
            score = gain - p.utility_lambda * cost
        elif strategy == "nearest":
            gain = 0.0
            score = -cost
        else:
            # explore_lite: Euclidean distance [m] from the robot to the nearest frontier cell,
            # multiplied by the resolution once more, exactly as frontier_search.cpp does.
            gain = 0.0
            xy = geometry.cell_to_world(f.cells[:, 0], f.cells[:, 1])
            d = float(np.min(np.hypot(xy[:, 0] - robot_xy_m[0], xy[:, 1] - robot_xy_m[1])))
            n_cells = f.cells.shape[0]
            score = -(p.potential_scale * d * res - p.gain_scale * n_cells * res)
        scored.append(ScoredFrontier(frontier=f, path_cost_m=cost, gain_m2=gain, score=score))
    scored.sort(key=lambda s: -s.score)
    return scored


@dataclass(frozen=True)
class BlacklistEntry:
    """A failed goal [m, map frame], the time [s, backend clock] it stops being excluded, and
    how many times a goal there has failed."""

    x_m: float
    y_m: float
    expires_s: float
    attempts: int = 1


@dataclass(frozen=True)
class Blacklist:
    """Failed goals: a goal within radius_m of an unexpired entry is excluded.

    expiry_s [s]: how long a failure counts (explore_lite blacklists for good, which stops
    exploration early when a goal was only briefly blocked). max_attempts: after this many
    failures near one place its goals are given up for good; before that, when every other
    frontier is excluded too, select_goal tries the best of them again (the map has changed
    since). Entries are kept after they expire, to count the attempts.
    """

    radius_m: float = 0.5
    expiry_s: float = 120.0
    entries: tuple[BlacklistEntry, ...] = ()
    max_attempts: int = 3

    def add(self, goal_xy_m: tuple[float, float], now_s: float) -> Blacklist:
        """A new blacklist with this goal excluded until now_s + expiry_s, its attempts one
        more than those of the entries it replaces (those within radius_m)."""
        near = [e for e in self.entries if self._near(e, goal_xy_m)]
        attempts = 1 + max((e.attempts for e in near), default=0)
        entry = BlacklistEntry(goal_xy_m[0], goal_xy_m[1], now_s + self.expiry_s, attempts)
        kept = tuple(e for e in self.entries if e not in near)
        return replace(self, entries=(*kept, entry))

    def contains(self, goal_xy_m: tuple[float, float], now_s: float) -> bool:
        """Whether the goal lies within radius_m of an entry still in force at now_s."""
        return any(e.expires_s > now_s and self._near(e, goal_xy_m) for e in self.entries)

    def given_up(self, goal_xy_m: tuple[float, float]) -> bool:
        """Whether goals here have failed max_attempts times."""
        return any(
            e.attempts >= self.max_attempts and self._near(e, goal_xy_m) for e in self.entries
        )

    def _near(self, e: BlacklistEntry, goal_xy_m: tuple[float, float]) -> bool:
        return math.hypot(goal_xy_m[0] - e.x_m, goal_xy_m[1] - e.y_m) <= self.radius_m


@dataclass(frozen=True)
class Hysteresis:
    """Keep the current goal unless another scores at least `margin` more (score units).

    match_radius_m [m]: a scored frontier whose goal lies this close to the current goal is
    taken to be the current goal, re-scored on the new map.
    """

    margin: float = 2.0
    match_radius_m: float = 0.75


def select_goal(
    scored: list[ScoredFrontier],
    blacklist: Blacklist,
    now_s: float,
    current_goal_xy_m: tuple[float, float] | None = None,
    hysteresis: Hysteresis | None = None,
) -> ScoredFrontier:
    """The frontier to pursue: the best non-blacklisted one, or the current one when the best
    is not clearly better. When every frontier is blacklisted, the best one not yet given up
    (Blacklist.max_attempts) is tried again. Raises NoFrontierError when none is left."""
    h = hysteresis or Hysteresis()
    allowed = [s for s in scored if not blacklist.contains(s.frontier.goal_xy_m, now_s)]
    if not allowed:
        retry = [s for s in scored if not blacklist.given_up(s.frontier.goal_xy_m)]
        if retry:
            return max(retry, key=lambda s: s.score)
        raise NoFrontierError(
            f"no frontier left to explore ({len(scored)} scored, all blacklisted)"
            if scored
            else "no frontier left to explore"
        )
    best = max(allowed, key=lambda s: s.score)
    if current_goal_xy_m is None:
        return best
    same = [
        s
        for s in allowed
        if math.hypot(
            s.frontier.goal_xy_m[0] - current_goal_xy_m[0],
            s.frontier.goal_xy_m[1] - current_goal_xy_m[1],
        )
        <= h.match_radius_m
    ]
    if not same:
        return best
    current = max(same, key=lambda s: s.score)
    return best if best.score > current.score + h.margin else current


def _cell_units_to_world(geo: GridGeometry, row: float, col: float) -> tuple[float, float]:
    """Fractional (row, col) of cell centres → (x, y) [m]."""
    return (
        geo.origin_x_m + (col + 0.5) * geo.resolution_m,
        geo.origin_y_m + (row + 0.5) * geo.resolution_m,
    )


def _masks(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != np.bool_ or b.dtype != np.bool_:
        raise MappingError(f"masks must be bool, got dtypes {a.dtype} and {b.dtype}")
    if a.shape != b.shape or a.ndim != 2:
        raise MappingError(f"masks must be 2-D of one shape, got {a.shape} and {b.shape}")
    return a, b
