"""The route term of the utility: tours after each frontier, bounds for far pairs, the
frontier it makes the robot take before leaving it behind."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from mapping.costmap import CostMap, CostmapParams
from mapping.errors import MappingError
from mapping.frontier_route import bounded_costs, tours_after, with_routes
from mapping.frontiers import Blacklist, Frontier, FrontierParams, ScoredFrontier
from mapping.geometry import GridGeometry

RES = 0.1


def _line(xs: list[float]) -> np.ndarray:
    x = np.asarray(xs)
    return abs(x[:, None] - x[None, :])


def test_on_a_line_each_tour_is_the_shortest() -> None:
    # from 1: back to 0, then out to 10 (1 + 10); from 2: down to 0, then out (2 + 10)
    assert tours_after(_line([0.0, 1.0, 2.0, 10.0])).tolist() == [10.0, 11.0, 12.0, 10.0]
    assert tours_after(np.zeros((1, 1))).tolist() == [0.0]
    assert tours_after(np.zeros((0, 0))).shape == (0,)


@pytest.mark.parametrize("seed", range(8))
def test_tours_lie_between_the_best_and_the_nearest_neighbours(seed: int) -> None:
    rng = np.random.default_rng(seed)
    xy = rng.random((6, 2)) * 10.0
    d = np.hypot(*(xy[:, None] - xy[None, :]).transpose(2, 0, 1))
    tours = tours_after(d)
    for first in range(6):
        rest = [j for j in range(6) if j != first]
        best = min(
            sum(d[a, b] for a, b in itertools.pairwise((first, *order)))
            for order in itertools.permutations(rest)
        )
        here, left, greedy = first, set(rest), 0.0
        while left:
            nxt = min(left, key=lambda j: d[here, j])
            greedy += d[here, nxt]
            here = nxt
            left.remove(nxt)
        assert best - 1e-9 <= tours[first] <= greedy + 1e-9


def test_tours_after_refuses_a_matrix_that_is_not_square() -> None:
    with pytest.raises(ValueError, match=r"\(N, N\)"):
        tours_after(np.zeros((2, 3)))


def test_a_pair_beyond_the_cap_gets_the_bound_clipped_to_the_way_through_the_robot() -> None:
    between = np.array([[0.0, np.inf, 3.0], [np.inf, 0.0, np.inf], [3.0, np.inf, 0.0]])
    xy = np.array([[0.0, 0.0], [30.0, 0.0], [3.0, 0.0]])
    legs = np.array([1.0, 40.0, 2.0])
    bounded = bounded_costs(between, xy, legs, cap_m=25.0)
    assert bounded[0, 2] == 3.0  # found by the search: kept
    assert bounded[0, 1] == 39.0  # |40 − 1| beats the 30 m straight line and the 25 m cap
    assert bounded[1, 2] == 38.0
    # across from the robot, nearer than the bound: the way through it (1 + 2)
    assert (
        bounded_costs(np.array([[0.0, np.inf], [np.inf, 0.0]]), xy[:2], np.array([1.0, 2.0]), 25.0)[
            0, 1
        ]
        == 3.0
    )


def _frontier(x_m: float, gain_m2: float, robot_x_m: float) -> ScoredFrontier:
    """A frontier goal on the corridor's axis (y = 0.55 m), scored by the greedy utility."""
    cell = (5, int(x_m / RES))
    xy = ((cell[1] + 0.5) * RES, (cell[0] + 0.5) * RES)
    f = Frontier(np.array([cell]), xy, cell, xy, 1.0)
    cost = abs(xy[0] - (int(robot_x_m / RES) + 0.5) * RES)
    return ScoredFrontier(f, cost, gain_m2, gain_m2 - cost)


def test_the_frontier_behind_is_taken_before_the_robot_goes_on() -> None:
    # A 25 m × 1.1 m open corridor; the robot at 2 m; A behind it at 0.5 m, B ahead at 5 m
    # with 2 m² more to see, C far ahead at 20 m. Greedily B is better (1 − 1.5 vs 2 − 3),
    # but after B the robot must come back for A and go out again.
    geo = GridGeometry(RES, 0.0, 0.0, 250, 11)
    cm = CostMap(geo, np.ones((11, 250)), np.full((11, 250), 1.0), CostmapParams())
    a, b, c = _frontier(0.5, 10.0, 2.0), _frontier(5.0, 12.0, 2.0), _frontier(20.0, 10.0, 2.0)
    greedy = sorted([a, b, c], key=lambda s: -s.score)
    assert greedy[0] is b
    params = FrontierParams(route_lambda=0.25)
    routed = with_routes(greedy, cm, Blacklist(), 0.0, params)
    assert routed[0].frontier is a.frontier
    # A then B then C: 4.5 + 15 m after A; B then A then C: 4.5 + 19.5 m after B
    assert routed[0].score == pytest.approx(a.score - 0.25 * 19.5, abs=0.2)
    assert with_routes(greedy, cm, Blacklist(), 0.0, FrontierParams(route_lambda=0.0)) == greedy
    # A blacklisted keeps its greedy score and is no stop of the others' tours
    blacklist = Blacklist().add(a.frontier.goal_xy_m, 0.0)
    kept = with_routes(greedy, cm, blacklist, 1.0, params)
    by_goal = {s.frontier.goal_xy_m: s for s in kept}
    assert by_goal[a.frontier.goal_xy_m].score == a.score
    assert by_goal[b.frontier.goal_xy_m].score == pytest.approx(b.score - 0.25 * 15.0, abs=0.2)


@pytest.mark.parametrize("field", ["route_lambda", "route_cap_m"])
def test_a_negative_route_parameter_is_refused_by_name(field: str) -> None:
    with pytest.raises(MappingError, match=f"{field} -1"):
        FrontierParams(**{field: -1.0})
