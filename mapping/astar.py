"""A* path planning and a Dijkstra wavefront on an inflated cost map.

8-connected moves cost step_length · mean(cost of the two cells) (MCP_Geometric's rule); the
octile distance is the heuristic (admissible because every cell costs ≥ 1 per metre). The grid
path is then shortened by line-of-sight shortcuts through traversable cells (not across the
cost map's unvouched cells where the path did not go). The wavefront,
which costs every frontier of a decision at once, runs Dijkstra on a bucket queue. The inner
loops are compiled with numba; they are compiled on first call, not at import.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from mapping.costmap import CostMap
from mapping.errors import MappingError, NoPathError

_SQRT2 = math.sqrt(2.0)
_DR = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
_DC = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
_LEN = np.array([_SQRT2, 1.0, _SQRT2, 1.0, 1.0, _SQRT2, 1.0, _SQRT2])
START_ESCAPE_M = 0.5
"""A start inside the inflated zone is moved to the nearest traversable cell within this [m]."""


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """A collision-free path in the map frame.

    points_m: (N, 2) float64 (x, y) [m], from the start position to the goal position, after
    line-of-sight shortcutting; a start inside the inflated zone is followed by the centre of
    the traversable cell it escapes to. cells: (M, 2) int64 (row, col) of the optimal grid
    path before shortcutting. cost: that grid path's cost [m weighted by the cost map].
    """

    points_m: np.ndarray
    cells: np.ndarray
    cost: float

    @property
    def length_m(self) -> float:
        """Length of the shortcut polyline [m]."""
        return float(np.linalg.norm(np.diff(self.points_m, axis=0), axis=1).sum())


def plan_path(
    costmap: CostMap,
    start_xy_m: tuple[float, float],
    goal_xy_m: tuple[float, float],
    shortcut: bool = True,
) -> PlannedPath:
    """Plan from start to goal (map-frame positions [m]).

    Raises NoPathError naming both positions when the goal is lethal or unreachable, or the
    start is lethal with no traversable cell within START_ESCAPE_M.
    """
    where = f"from ({start_xy_m[0]:.2f}, {start_xy_m[1]:.2f}) to ({goal_xy_m[0]:.2f}, "
    where += f"{goal_xy_m[1]:.2f}) m"
    try:
        start = costmap.cell_of(*start_xy_m)
        goal = costmap.cell_of(*goal_xy_m)
    except ValueError as err:
        raise NoPathError(f"no path {where}: {err}") from err
    if not np.isfinite(costmap.cost[goal]):
        raise NoPathError(f"no path {where}: the goal lies in an inflated obstacle")
    first = _escape(costmap, start, where)
    cells, cost = grid_astar(costmap.cost, first, goal, costmap.geometry.resolution_m)
    if cells.shape[0] == 0:
        raise NoPathError(f"no path {where}: the goal is not reachable")
    if shortcut:
        ok = np.isfinite(costmap.cost)
        if costmap.unvouched is not None:
            # A shortcut is a straight line through what the path's cost steered round.
            ok &= ~costmap.unvouched
            ok[cells[:, 0], cells[:, 1]] = True
        keep = _shortcut(ok, cells)
        pts_cells = cells[keep]
    else:
        pts_cells = cells
    points = costmap.geometry.cell_to_world(pts_cells[:, 0], pts_cells[:, 1])
    points[-1] = goal_xy_m
    if first == start:
        points[0] = start_xy_m
    else:
        # Leave the inflated zone by the escape cell first: a straight line from the start to
        # the next waypoint would run on through the zone, beside the obstacle that made it.
        points = np.vstack([np.asarray(start_xy_m, dtype=np.float64), points])
    return PlannedPath(points_m=points, cells=cells, cost=cost)


def grid_astar(
    cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int], resolution_m: float
) -> tuple[np.ndarray, float]:
    """Optimal 8-connected path on a cost grid.

    cost: (H, W) float64 ≥ 1 per metre, +inf lethal. start, goal: (row, col).
    Returns ((M, 2) int64 cells from start to goal, path cost [m]); an empty (0, 2) array and
    +inf when the goal cannot be reached (the caller raises).
    """
    cost = np.ascontiguousarray(cost, dtype=np.float64)
    h, w = cost.shape
    s = start[0] * w + start[1]
    g = goal[0] * w + goal[1]
    dist, parent = _search(cost, s, g, resolution_m)
    if not np.isfinite(dist[g]):
        return np.zeros((0, 2), dtype=np.int64), math.inf
    flat = _trace(parent, s, g)
    return np.stack([flat // w, flat % w], axis=1), float(dist[g])


def cost_to_go(costmap: CostMap, start_xy_m: tuple[float, float]) -> np.ndarray:
    """One Dijkstra wavefront from the robot: path cost [m] to every cell.

    Returns (H, W) float64, +inf where unreachable; the same costs A* would find, so every
    frontier goal is costed by one lookup.
    """
    where = f"from ({start_xy_m[0]:.2f}, {start_xy_m[1]:.2f}) m"
    try:
        start = costmap.cell_of(*start_xy_m)
    except ValueError as err:
        raise NoPathError(f"no wavefront {where}: {err}") from err
    start = _escape(costmap, start, where)
    cost = np.ascontiguousarray(costmap.cost, dtype=np.float64)
    s = start[0] * cost.shape[1] + start[1]
    res = costmap.geometry.resolution_m
    width = 0.999 * res * _cheapest(cost)
    return _wavefront(cost, s, res, width).reshape(cost.shape)


def _cheapest(cost: np.ndarray) -> float:
    """The cheapest finite cost per metre of a cost map (MappingError unless > 0). Every move
    costs at least one cell of it: buckets a little narrower than that hold cells that cannot
    improve one another (see _wavefront)."""
    cheapest = float(cost[np.isfinite(cost)].min())
    if not cheapest > 0.0:
        raise MappingError(f"cost map has a cell costing {cheapest}: every cost must be > 0")
    return cheapest


def costs_between(
    costmap: CostMap, cells: np.ndarray, cap_m: float, threads: int | None = None
) -> np.ndarray:
    """Path costs [m] between every two of N traversable cells ((N, 2) int64 (row, col)):
    (N, N) float64, symmetric, the costs the wavefront would find, +inf where a pair lies
    farther apart than `cap_m` [m] (each search stops there) or is not connected. `threads`:
    how many threads share the searches (default: the cores this process may run on); the
    costs are the same for any number."""
    if threads is not None and threads < 1:
        raise MappingError(f"costs_between threads={threads} must be ≥ 1")
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    cost = np.ascontiguousarray(costmap.cost, dtype=np.float64)
    if not bool(np.all(np.isfinite(cost[cells[:, 0], cells[:, 1]]))):
        raise MappingError("costs_between needs traversable cells")
    if cells.shape[0] == 0:
        return np.zeros((0, 0))
    res = costmap.geometry.resolution_m
    cheapest = _cheapest(cost)
    flat = cells[:, 0] * cost.shape[1] + cells[:, 1]
    width, step, cap = 0.999 * res * cheapest, res * cheapest, float(cap_m)

    def search(part: np.ndarray) -> np.ndarray:
        return _capped_between(cost, flat, part, res, width, cap, step)

    # Every source but the last starts a search; the kernel releases the GIL, so the searches
    # are shared out, interleaved, among threads (each pair is still searched from the
    # source that comes first, so the costs do not depend on how many threads there are).
    searches = np.arange(cells.shape[0] - 1, dtype=np.int64)
    n_threads = max(1, min(threads or len(os.sched_getaffinity(0)), searches.size))
    if n_threads == 1:
        return search(searches)
    with ThreadPoolExecutor(n_threads) as pool:
        return np.minimum.reduce(
            list(pool.map(search, [searches[t::n_threads] for t in range(n_threads)]))
        )


def _escape(costmap: CostMap, start: tuple[int, int], where: str) -> tuple[int, int]:
    """The start cell, or the nearest traversable cell within START_ESCAPE_M when lethal."""
    if np.isfinite(costmap.cost[start]):
        return start
    res = costmap.geometry.resolution_m
    r = max(1, int(math.ceil(START_ESCAPE_M / res)))
    r0, c0 = max(0, start[0] - r), max(0, start[1] - r)
    window = np.isfinite(costmap.cost[r0 : start[0] + r + 1, c0 : start[1] + r + 1])
    rows, cols = np.nonzero(window)
    if rows.size == 0:
        raise NoPathError(f"no path {where}: the start lies in an inflated obstacle")
    d2 = (rows + r0 - start[0]) ** 2 + (cols + c0 - start[1]) ** 2
    k = int(np.argmin(d2))
    if math.sqrt(float(d2[k])) * res > START_ESCAPE_M:
        raise NoPathError(f"no path {where}: the start lies in an inflated obstacle")
    return int(rows[k] + r0), int(cols[k] + c0)


@numba.njit(cache=True, nogil=True, inline="always")
def _relax(
    flat: np.ndarray,
    w: int,
    cur: int,
    dist: np.ndarray,
    closed: np.ndarray,
    res: float,
    improved: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Relax the 8 neighbours of cell `cur` (flat index; `flat` the cost map raveled, `w` its
    width): lower `dist` where the move from `cur` is cheaper, put those cells in `improved`
    ((8,) int64) and return how many. The one move rule of the A* and the wavefront."""
    h = flat.size // w
    r, c = cur // w, cur % w
    count = 0
    for j in range(8):
        nr = r + _DR[j]
        nc = c + _DC[j]
        if nr < 0 or nr >= h or nc < 0 or nc >= w:
            continue
        nb = nr * w + nc
        if closed[nb]:
            continue
        cn = flat[nb]
        if not cn < np.inf:
            continue
        nd = dist[cur] + _LEN[j] * res * 0.5 * (flat[cur] + cn)
        if nd < dist[nb]:
            dist[nb] = nd
            improved[count] = nb
            count += 1
    return count


@numba.njit(cache=True, nogil=True)
def _search(
    cost: np.ndarray, start: int, goal: int, res: float
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    h, w = cost.shape
    flat = cost.ravel()
    n = h * w
    dist = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    improved = np.empty(8, dtype=np.int64)
    cap = 1024
    hf = np.empty(cap)  # priority f
    hh = np.empty(cap)  # tie-break: smaller heuristic first
    hi = np.empty(cap, dtype=np.int64)
    size = 0
    gr, gc = goal // w, goal % w
    dist[start] = 0.0
    hf[0], hh[0], hi[0] = 0.0, 0.0, start
    size = 1
    k = math.sqrt(2.0) - 1.0
    while size > 0:
        # pop the minimum
        cur = hi[0]
        size -= 1
        if size > 0:
            lf, lh, li = hf[size], hh[size], hi[size]
            pos = 0
            while True:
                child = 2 * pos + 1
                if child >= size:
                    break
                if child + 1 < size and (
                    hf[child + 1] < hf[child]
                    or (hf[child + 1] == hf[child] and hh[child + 1] < hh[child])
                ):
                    child += 1
                if hf[child] < lf or (hf[child] == lf and hh[child] < lh):
                    hf[pos], hh[pos], hi[pos] = hf[child], hh[child], hi[child]
                    pos = child
                else:
                    break
            hf[pos], hh[pos], hi[pos] = lf, lh, li
        if closed[cur]:
            continue
        closed[cur] = True
        if cur == goal:
            break
        for m in range(_relax(flat, w, cur, dist, closed, res, improved)):
            nb = improved[m]
            parent[nb] = cur
            nd = dist[nb]
            ar = abs(nb // w - gr)
            ac = abs(nb % w - gc)
            hv = res * (max(ar, ac) + k * min(ar, ac))
            if size == cap:
                cap *= 2
                nf = np.empty(cap)
                nh = np.empty(cap)
                ni = np.empty(cap, dtype=np.int64)
                nf[:size] = hf[:size]
                nh[:size] = hh[:size]
                ni[:size] = hi[:size]
                hf, hh, hi = nf, nh, ni
            fv = nd + hv
            pos = size
            size += 1
            while pos > 0:
                par = (pos - 1) // 2
                if fv < hf[par] or (fv == hf[par] and hv < hh[par]):
                    hf[pos], hh[pos], hi[pos] = hf[par], hh[par], hi[par]
                    pos = par
                else:
                    break
            hf[pos], hh[pos], hi[pos] = fv, hv, nb
    return dist, parent


@numba.njit(cache=True, nogil=True)
def _bucket_count(flat: np.ndarray, res: float, width: float) -> int:  # pragma: no cover
    """How many buckets of `width` [m] a ring needs: one move never reaches further ahead
    than the dearest finite cell's diagonal step."""
    max_move = 0.0
    for i in range(flat.size):
        if flat[i] < np.inf and flat[i] > max_move:
            max_move = flat[i]
    max_move *= math.sqrt(2.0) * res
    return int(max_move / width) + 2


@numba.njit(cache=True, nogil=True, inline="always")
def _push(
    buckets: np.ndarray, sizes: np.ndarray, target: int, cell: int
) -> np.ndarray:  # pragma: no cover - compiled
    """Put `cell` in bucket `target`; the buckets, twice as deep when that one was full."""
    depth = buckets.shape[1]
    if sizes[target] == depth:
        grown = np.empty((buckets.shape[0], 2 * depth), dtype=np.int64)
        grown[:, :depth] = buckets
        buckets = grown
    buckets[target, sizes[target]] = cell
    sizes[target] += 1
    return buckets


@numba.njit(cache=True, nogil=True)
def _wavefront(
    cost: np.ndarray, start: int, res: float, width: float
) -> np.ndarray:  # pragma: no cover - compiled
    """Dijkstra from `start` with a bucket queue: cells are kept in buckets of `width` [m] of
    path cost, narrower than the cheapest move, so no cell of a bucket can improve another
    and a bucket's cells are final in any order (Dial's algorithm). The costs equal _search's
    bit for bit: each is the minimum over its neighbours of the same sum (`_relax`)."""
    h, w = cost.shape
    flat = cost.ravel()
    n = h * w
    dist = np.full(n, np.inf)
    closed = np.zeros(n, dtype=np.bool_)
    improved = np.empty(8, dtype=np.int64)
    n_buckets = _bucket_count(flat, res, width)
    buckets = np.empty((n_buckets, 1024), dtype=np.int64)
    sizes = np.zeros(n_buckets, dtype=np.int64)
    dist[start] = 0.0
    buckets[0, 0] = start
    sizes[0] = 1
    queued = 1
    k = 0
    while queued > 0:
        b = k % n_buckets
        count = sizes[b]
        sizes[b] = 0
        queued -= count
        for e in range(count):
            cur = buckets[b, e]
            if closed[cur]:
                continue
            closed[cur] = True
            for m in range(_relax(flat, w, cur, dist, closed, res, improved)):
                nb = improved[m]
                buckets = _push(buckets, sizes, int(dist[nb] / width) % n_buckets, nb)
                queued += 1
        k += 1
    return dist


@numba.njit(cache=True, nogil=True)
def _capped_between(
    cost: np.ndarray,
    sources: np.ndarray,
    searches: np.ndarray,
    res: float,
    width: float,
    cap: float,
    step: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """(K, K) path costs between the K flat cells `sources`, +inf but where found: from each
    source i of `searches` (indices into sources), _wavefront's bucket queue run until every
    later source that may lie within `cap` [m] is final or the buckets pass cap, filling
    entries (i, j) and (j, i) for j > i; only the cells a search touched are reset for the
    next. A source may lie within cap unless its octile distance in cells × `step` (the
    cheapest move per cell [m]) exceeds cap: no path is shorter."""
    h, w = cost.shape
    flat = cost.ravel()
    n = h * w
    k = sources.size
    out = np.full((k, k), np.inf)
    dist = np.full(n, np.inf)
    closed = np.zeros(n, dtype=np.bool_)
    index = np.full(n, -1, dtype=np.int64)
    for j in range(k):
        index[sources[j]] = j
        out[j, j] = 0.0
    improved = np.empty(8, dtype=np.int64)
    n_buckets = _bucket_count(flat, res, width)
    buckets = np.empty((n_buckets, 1024), dtype=np.int64)
    sizes = np.zeros(n_buckets, dtype=np.int64)
    touched = np.empty(1024, dtype=np.int64)
    possible = np.zeros(k, dtype=np.bool_)
    # The loop below is _wavefront's, with the touched cells kept; sharing it through a
    # numba helper returning the (possibly deepened) buckets slowed the wavefront from 30 to
    # 52 ms on office_a's plan, so the two are spelled out.
    for i in searches:
        start = sources[i]
        left = 0  # the later sources that may lie within the cap, still to reach
        for j in range(i + 1, k):
            dr = abs(sources[j] // w - start // w)
            dc = abs(sources[j] % w - start % w)
            octile = max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)
            possible[j] = octile * step * (1.0 - 1e-9) <= cap
            left += possible[j]
        sizes[:] = 0
        dist[start] = 0.0
        touched[0] = start
        n_touched = 1
        buckets[0, 0] = start
        sizes[0] = 1
        queued = 1
        b_k = 0
        while queued > 0 and left > 0 and b_k * width <= cap:
            b = b_k % n_buckets
            count = sizes[b]
            sizes[b] = 0
            queued -= count
            for e in range(count):
                cur = buckets[b, e]
                if closed[cur]:
                    continue
                closed[cur] = True
                j = index[cur]
                if j > i and dist[cur] <= cap:
                    out[i, j] = dist[cur]
                    out[j, i] = dist[cur]
                    left -= possible[j]
                for m in range(_relax(flat, w, cur, dist, closed, res, improved)):
                    nb = improved[m]
                    if n_touched == touched.size:
                        more = np.empty(2 * touched.size, dtype=np.int64)
                        more[:n_touched] = touched
                        touched = more
                    touched[n_touched] = nb
                    n_touched += 1
                    buckets = _push(buckets, sizes, int(dist[nb] / width) % n_buckets, nb)
                    queued += 1
            b_k += 1
        for t in range(n_touched):
            dist[touched[t]] = np.inf
            closed[touched[t]] = False
    return out


@numba.njit(cache=True)
def _trace(parent: np.ndarray, start: int, goal: int) -> np.ndarray:  # pragma: no cover
    n = 1
    cur = goal
    while cur != start:
        cur = parent[cur]
        n += 1
    out = np.empty(n, dtype=np.int64)
    cur = goal
    for i in range(n - 1, -1, -1):
        out[i] = cur
        if i > 0:
            cur = parent[cur]
    return out


@numba.njit(cache=True)
def _line_clear(ok: np.ndarray, r0: int, c0: int, r1: int, c1: int) -> bool:  # pragma: no cover
    """Whether the segment between two cell centres crosses only `ok` cells: an exact grid
    traversal (every cell the segment touches); through a corner both side cells count."""
    nr, nc = abs(r1 - r0), abs(c1 - c0)
    sr = 1 if r1 > r0 else -1
    sc = 1 if c1 > c0 else -1
    r, c = r0, c0
    if not ok[r, c]:
        return False
    ir = ic = 0
    while ir < nr or ic < nc:
        # Which boundary comes first along the segment: row at (ir+½)/nr, column at (ic+½)/nc.
        decision = (1 + 2 * ir) * nc - (1 + 2 * ic) * nr
        if decision == 0:
            if not ok[r + sr, c] or not ok[r, c + sc]:
                return False
            r += sr
            c += sc
            ir += 1
            ic += 1
        elif decision < 0:
            r += sr
            ir += 1
        else:
            c += sc
            ic += 1
        if not ok[r, c]:
            return False
    return True


@numba.njit(cache=True)
def _shortcut_kernel(ok: np.ndarray, cells: np.ndarray) -> np.ndarray:  # pragma: no cover
    m = cells.shape[0]
    keep = np.zeros(m, dtype=np.bool_)
    keep[0] = True
    keep[m - 1] = True
    anchor = 0
    j = 1
    while j < m:
        if not _line_clear(ok, cells[anchor, 0], cells[anchor, 1], cells[j, 0], cells[j, 1]):
            anchor = j - 1
            keep[anchor] = True
        j += 1
    return keep


def _shortcut(traversable: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Indices of the grid-path cells kept after greedy line-of-sight shortcutting."""
    if cells.shape[0] <= 2:
        return np.arange(cells.shape[0])
    keep = _shortcut_kernel(np.ascontiguousarray(traversable), np.ascontiguousarray(cells))
    return np.flatnonzero(keep)
