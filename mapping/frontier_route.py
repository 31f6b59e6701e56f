"""The route term of the utility: how far the robot must still travel, after a frontier, to
visit all the others, were it to go to that frontier first.

Greedy utility (gain − λ · path cost) leaves behind the frontier it passes on its way to a
slightly better one and comes back for it from across the building. Kulich et al. (2011, "On
distance utility in the exploration task") cost a frontier by the tour through all frontiers
that starts with it; here that tour after each candidate (nearest neighbour, then 2-opt with
its first stop fixed) is subtracted from the candidate's utility, weighted by
FrontierParams.route_lambda, so the gain still counts.

Path costs between frontiers come from astar.costs_between, each search stopped at
route_cap_m: a farther pair gets a lower bound instead, the largest of route_cap_m, their
straight-line distance and the difference of their path costs from the robot, clipped to the
path through the robot (the sum of those costs).
"""

from __future__ import annotations

from dataclasses import replace

import numba
import numpy as np

from mapping.astar import costs_between
from mapping.costmap import CostMap
from mapping.frontiers import Blacklist, FrontierParams, ScoredFrontier


def with_routes(
    scored: list[ScoredFrontier],
    costmap: CostMap,
    blacklist: Blacklist,
    now_s: float,
    params: FrontierParams,
) -> list[ScoredFrontier]:
    """`scored` (utility) rescored with the route term, best first: each frontier not
    blacklisted at now_s [s] loses route_lambda × the tour through the other such frontiers
    that would follow it; the blacklisted keep their scores. `costmap` is the one the
    frontiers' path costs were found on."""
    open_ = [i for i, s in enumerate(scored) if not blacklist.contains(s.frontier.goal_xy_m, now_s)]
    if len(open_) < 2 or params.route_lambda == 0.0:
        return scored
    cells = np.array([scored[i].frontier.goal_cell for i in open_], dtype=np.int64)
    legs = np.array([scored[i].path_cost_m for i in open_])
    xy = np.array([scored[i].frontier.goal_xy_m for i in open_])
    cap = params.route_cap_m
    tours = tours_after(bounded_costs(costs_between(costmap, cells, cap), xy, legs, cap))
    rescored = list(scored)
    for i, tour in zip(open_, tours, strict=True):
        rescored[i] = replace(scored[i], score=scored[i].score - params.route_lambda * tour)
    rescored.sort(key=lambda s: -s.score)
    return rescored


def bounded_costs(
    between_m: np.ndarray, xy_m: np.ndarray, legs_m: np.ndarray, cap_m: float
) -> np.ndarray:
    """(N, N) path costs [m] with the +inf pairs of `between_m` (beyond the search's cap_m
    [m]) replaced by the bound of the module docstring, from the goals' positions `xy_m`
    ((N, 2) [m]) and path costs from the robot `legs_m` ((N,) [m])."""
    straight = np.hypot(xy_m[:, None, 0] - xy_m[None, :, 0], xy_m[:, None, 1] - xy_m[None, :, 1])
    lower = np.maximum(np.maximum(straight, abs(legs_m[:, None] - legs_m[None, :])), cap_m)
    bound = np.minimum(lower, legs_m[:, None] + legs_m[None, :])
    return np.where(np.isfinite(between_m), between_m, bound)


def tours_after(between_m: np.ndarray) -> np.ndarray:
    """(N,) float64 [m]: for each of N stops, the length of a short open tour that starts
    there and visits every other stop (nearest neighbour, then 2-opt with the first stop
    fixed), given their (N, N) symmetric finite path costs [m]."""
    between_m = np.ascontiguousarray(between_m, dtype=np.float64)
    if between_m.ndim != 2 or between_m.shape[0] != between_m.shape[1]:
        raise ValueError(f"tours_after needs an (N, N) cost matrix, got shape {between_m.shape}")
    return _tours_after(between_m)


@numba.njit(cache=True)
def _tours_after(d: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """tours_after's kernel: (K,) open-tour lengths from each of the K stops of `d`."""
    k = d.shape[0]
    out = np.zeros(k)
    order = np.empty(k, dtype=np.int64)
    used = np.empty(k, dtype=np.bool_)
    for first in range(k):
        used[:] = False
        order[0] = first
        used[first] = True
        for n in range(1, k):  # nearest neighbour
            best = -1
            for j in range(k):
                if not used[j] and (best < 0 or d[order[n - 1], j] < d[order[n - 1], best]):
                    best = j
            order[n] = best
            used[best] = True
        improved = True
        while improved:  # 2-opt: reverse order[a..b] when that shortens the path
            improved = False
            for a in range(1, k - 1):
                for b in range(a + 1, k):
                    before = d[order[a - 1], order[a]]
                    after = d[order[a - 1], order[b]]
                    if b + 1 < k:
                        before += d[order[b], order[b + 1]]
                        after += d[order[a], order[b + 1]]
                    if after < before - 1e-9:
                        order[a : b + 1] = order[a : b + 1][::-1].copy()
                        improved = True
        for n in range(1, k):
            out[first] += d[order[n - 1], order[n]]
    return out
