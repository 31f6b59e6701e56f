"""Frontiers: cells, clusters, goals, information gain, strategies, blacklist, hysteresis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from mapping.astar import cost_to_go
from mapping.costmap import build_costmap
from mapping.errors import MappingError, NoFrontierError
from mapping.frontiers import (
    Blacklist,
    Frontier,
    FrontierParams,
    Hysteresis,
    ScoredFrontier,
    find_frontiers,
    frontier_clusters,
    frontier_mask,
    information_gain_m2,
    open_unknown,
    score_frontiers,
    select_goal,
)
from mapping.geometry import GridGeometry

RES = 0.05


def _corridor_world() -> tuple[np.ndarray, np.ndarray, np.ndarray, GridGeometry]:
    """A known 4 m x 2 m room with walls, open (unknown) beyond its east and west ends."""
    h, w = 60, 200
    occ = np.zeros((h, w), bool)
    unk = np.ones((h, w), bool)
    unk[10:50, 40:120] = False
    occ[10, 40:120] = occ[49, 40:120] = True
    free = ~unk & ~occ
    return free, occ, unk, GridGeometry(RES, 0.0, 0.0, w, h)


def test_frontier_cells_and_clusters() -> None:
    free, occ, unk, geo = _corridor_world()
    mask = frontier_mask(free, unk)
    assert set(np.unique(np.nonzero(mask)[1])) == {40, 119}
    clusters = frontier_clusters(free, unk, RES, 0.75)
    assert len(clusters) == 2 and sorted(clusters.sizes) == [38, 38]
    assert sorted(np.round(clusters.centroids[:, 1]).tolist()) == [40.0, 119.0]
    assert np.allclose(clusters.centroids[:, 0], 29.5)
    for i in range(2):  # each cluster's cells form one column of the frontier
        assert len(set(clusters.cells_of(i)[:, 1].tolist())) == 1
    assert mask[clusters.cells[:, 0], clusters.cells[:, 1]].all()
    # the minimum size in metres removes short clusters
    assert len(frontier_clusters(free, unk, RES, 38 * RES + 0.01)) == 0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_clusters_equal_the_8_connected_components_of_the_frontier_cells(seed: int) -> None:
    rng = np.random.default_rng(seed)
    unk = rng.random((40, 50)) < 0.4
    free = ~unk & (rng.random((40, 50)) < 0.8)
    clusters = frontier_clusters(free, unk, RES, 0.0)
    labels, n = ndimage.label(frontier_mask(free, unk), structure=np.ones((3, 3), bool))
    assert len(clusters) == n
    assert sorted(clusters.sizes.tolist()) == sorted(np.bincount(labels.ravel())[1:].tolist())
    for i in range(len(clusters)):
        cells = clusters.cells_of(i)
        assert len(set(labels[cells[:, 0], cells[:, 1]].tolist())) == 1


def test_goal_is_reachable_and_outside_inflation() -> None:
    free, occ, unk, geo = _corridor_world()
    cm = build_costmap(occ, unk, geo)
    wave = cost_to_go(cm, (4.0, 1.5))
    fr = find_frontiers(free, unk, cm, np.isfinite(wave))
    assert len(fr) == 2
    for f in fr:
        assert cm.traversable[f.goal_cell] and np.isfinite(wave[f.goal_cell])
        assert math.dist(f.goal_xy_m, f.centroid_xy_m) <= 1.0 + 1e-9


def test_information_gain_stops_at_walls() -> None:
    geo = GridGeometry(RES, 0.0, 0.0, 200, 200)
    unk = np.ones(geo.shape, bool)
    occ = np.zeros(geo.shape, bool)
    open_gain = information_gain_m2((5.0, 5.0), unk, occ, geo, 3.5)
    assert open_gain == pytest.approx(math.pi * 3.5**2, rel=0.05)
    occ[:, 110] = True  # a wall 0.5 m east of the goal hides everything behind it
    walled = information_gain_m2((5.0, 5.0), unk, occ, geo, 3.5)
    assert walled < open_gain * 0.7


def _gain_reference(
    goal: tuple[float, float], unk: np.ndarray, occ: np.ndarray, geo: GridGeometry, range_m: float
) -> float:
    """information_gain_m2's definition spelt out: every sample of every ray, cells counted
    with np.unique."""
    res = geo.resolution_m
    n_rays = max(8, math.ceil(2.0 * math.pi * range_m / res))
    cells = set()
    for a in np.linspace(0.0, 2.0 * math.pi, n_rays, endpoint=False):
        for rad in np.arange(0.5 * res, range_m + 1e-9, 0.5 * res):
            r, c = geo.world_to_cell(goal[0] + math.cos(a) * rad, goal[1] + math.sin(a) * rad)
            if not geo.contains(r, c) or occ[r, c]:
                break
            if unk[r, c]:
                cells.add((int(r), int(c)))
    return len(cells) * res * res


def test_information_gain_counts_each_unknown_cell_in_sight_once() -> None:
    geo = GridGeometry(RES, 0.0, 0.0, 80, 60)
    rng = np.random.default_rng(4)
    unk = rng.random(geo.shape) < 0.5
    occ = ~unk & (rng.random(geo.shape) < 0.04)
    # In the middle, by the grid's edge (rays leave it) and on a 0.3 m sweep.
    for goal, range_m in (((2.0, 1.5), 1.0), ((0.1, 2.9), 1.0), ((3.0, 1.0), 0.3)):
        got = information_gain_m2(goal, unk, occ, geo, range_m)
        assert got == pytest.approx(_gain_reference(goal, unk, occ, geo, range_m), abs=1e-12)
    assert information_gain_m2((2.0, 1.5), unk, occ, geo, 0.4 * RES) == 0.0  # no sample


def test_strategies_rank_as_defined() -> None:
    free, occ, unk, geo = _corridor_world()
    unk[:, 120:] = True
    unk[5:55, 120:200] = True
    cm = build_costmap(occ, unk, geo)
    robot = (2.5, 1.5)  # near the west end
    wave = cost_to_go(cm, robot)
    fr = find_frontiers(free, unk, cm, np.isfinite(wave))
    near = score_frontiers(fr, "nearest", robot, wave, unk, occ, geo)
    assert near[0].frontier.goal_xy_m[0] < 3.0
    assert near[0].score == pytest.approx(-near[0].path_cost_m)
    lite = score_frontiers(fr, "explore_lite", robot, wave, unk, occ, geo)
    for s in lite:
        xy = geo.cell_to_world(s.frontier.cells[:, 0], s.frontier.cells[:, 1])
        d = np.min(np.hypot(xy[:, 0] - robot[0], xy[:, 1] - robot[1]))
        expected = 3.0 * d * RES - 1.0 * len(s.frontier.cells) * RES
        assert s.score == pytest.approx(-expected)
    util = score_frontiers(
        fr, "utility", robot, wave, unk, occ, geo, FrontierParams(utility_lambda=2)
    )
    for s in util:
        assert s.score == pytest.approx(s.gain_m2 - 2.0 * s.path_cost_m)
        assert s.gain_m2 > 0
    with pytest.raises(MappingError, match="'greedy'"):
        score_frontiers(fr, "greedy", robot, wave, unk, occ, geo)


def test_unknown_pockets_make_no_frontier_and_open_space_does() -> None:
    free, occ, unk, geo = _corridor_world()
    # A 0.5 m x 0.5 m pocket behind furniture in the room, walled by the furniture's faces.
    unk[25:35, 70:80] = True
    pocket = np.zeros_like(unk)
    pocket[25:35, 70:80] = True
    free &= ~pocket
    kept = open_unknown(unk, RES, 1.0)
    assert not kept[pocket].any()
    assert kept[:, :40].all() and kept[:, 120:].all()  # the open ends stay unknown space
    assert open_unknown(unk, RES, 0.2)[pocket].all()  # 0.25 m² counts under a 0.2 m² floor
    mask = frontier_mask(free, kept)
    assert not mask[24:36, 69:81].any()
    assert mask[20:40, 40].any() and mask[20:40, 119].any()


def test_utility_drops_frontiers_with_too_little_to_see() -> None:
    free, occ, unk, geo = _corridor_world()
    cm = build_costmap(occ, unk, geo)
    robot = (4.0, 1.5)
    wave = cost_to_go(cm, robot)
    fr = find_frontiers(free, unk, cm, np.isfinite(wave))
    gains = [s.gain_m2 for s in score_frontiers(fr, "utility", robot, wave, unk, occ, geo)]
    assert len(gains) == 2
    floor = (min(gains) + max(gains)) / 2
    params = FrontierParams(min_gain_m2=floor)
    kept = score_frontiers(fr, "utility", robot, wave, unk, occ, geo, params)
    assert [s.gain_m2 for s in kept] == [max(gains)]
    # The peers score without a gain, so the floor does not apply to them.
    assert len(score_frontiers(fr, "nearest", robot, wave, unk, occ, geo, params)) == 2


def test_utility_asks_more_gain_of_a_farther_frontier() -> None:
    free, occ, unk, geo = _corridor_world()
    cm = build_costmap(occ, unk, geo)
    robot = (2.5, 1.5)  # near the west end, 3 m from the east end
    wave = cost_to_go(cm, robot)
    fr = find_frontiers(free, unk, cm, np.isfinite(wave))
    flat = FrontierParams(min_gain_m2=0.0, min_gain_per_m=0.0)
    near, far = sorted(
        score_frontiers(fr, "utility", robot, wave, unk, occ, geo, flat),
        key=lambda s: s.path_cost_m,
    )
    assert near.gain_m2 / near.path_cost_m > far.gain_m2 / far.path_cost_m
    rate = (near.gain_m2 / near.path_cost_m + far.gain_m2 / far.path_cost_m) / 2
    params = FrontierParams(min_gain_m2=0.0, min_gain_per_m=rate)
    kept = score_frontiers(fr, "utility", robot, wave, unk, occ, geo, params)
    assert [s.frontier.goal_xy_m for s in kept] == [near.frontier.goal_xy_m]
    with pytest.raises(MappingError, match="min_gain_per_m -1"):
        FrontierParams(min_gain_per_m=-1)
    with pytest.raises(MappingError, match="sensor_range_m 0.0 must be > 0"):
        FrontierParams(sensor_range_m=0.0)


def _scored(x: float, score: float) -> ScoredFrontier:
    f = Frontier(np.zeros((1, 2), np.int64), (x, 0.0), (0, 0), (x, 0.0), 1.0)
    return ScoredFrontier(f, path_cost_m=1.0, gain_m2=0.0, score=score)


def test_blacklist_radius_and_expiry() -> None:
    bl = Blacklist(radius_m=0.5, expiry_s=10.0).add((1.0, 0.0), now_s=0.0)
    assert bl.contains((1.3, 0.0), 5.0) and not bl.contains((1.6, 0.0), 5.0)
    assert not bl.contains((1.0, 0.0), 10.5)
    cands = [_scored(1.0, 10.0), _scored(3.0, 5.0)]
    assert select_goal(cands, bl, 5.0).frontier.goal_xy_m[0] == 3.0
    assert select_goal(cands, bl, 11.0).frontier.goal_xy_m[0] == 1.0
    with pytest.raises(NoFrontierError):
        select_goal([], bl, 1.0)


def test_blacklisted_goals_are_retried_until_given_up() -> None:
    bl = Blacklist(radius_m=0.5, expiry_s=100.0, max_attempts=2).add((1.0, 0.0), now_s=0.0)
    assert bl.entries[0].attempts == 1 and not bl.given_up((1.0, 0.0))
    # Every frontier excluded: the best one with attempts left is tried again.
    assert select_goal([_scored(1.0, 1.0)], bl, 1.0).frontier.goal_xy_m[0] == 1.0
    bl = bl.add((1.2, 0.0), now_s=2.0)  # a second failure there replaces the first entry
    assert [e.attempts for e in bl.entries] == [2] and bl.given_up((1.0, 0.0))
    with pytest.raises(NoFrontierError, match="all blacklisted"):
        select_goal([_scored(1.0, 1.0)], bl, 3.0)
    # Given up for good, even once the entry has expired; elsewhere still counts from one.
    assert bl.given_up((1.0, 0.0)) and not bl.contains((1.0, 0.0), 200.0)
    assert bl.add((5.0, 0.0), now_s=3.0).entries[-1].attempts == 1


def test_hysteresis_keeps_goal_unless_clearly_better() -> None:
    h = Hysteresis(margin=2.0, match_radius_m=0.5)
    bl = Blacklist()
    assert select_goal([_scored(1.0, 5.0), _scored(4.0, 6.5)], bl, 0, (1.1, 0.0), h).score == 5.0
    assert select_goal([_scored(1.0, 5.0), _scored(4.0, 7.5)], bl, 0, (1.1, 0.0), h).score == 7.5
    assert select_goal([_scored(4.0, 6.5)], bl, 0, (1.1, 0.0), h).score == 6.5


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 100_000), p_unknown=st.floats(0.05, 0.6))
def test_frontier_cells_are_free_and_touch_unknown(seed: int, p_unknown: float) -> None:
    rng = np.random.default_rng(seed)
    state = rng.choice(3, size=(30, 30), p=[1 - p_unknown - 0.05, p_unknown, 0.05])
    free, unk, occ = state == 0, state == 1, state == 2
    mask = frontier_mask(free, unk)
    padded = np.pad(unk, 1)
    four = padded[:-2, 1:-1] | padded[2:, 1:-1] | padded[1:-1, :-2] | padded[1:-1, 2:]
    assert np.array_equal(mask, free & four)
    geo = GridGeometry(RES, 0.0, 0.0, 30, 30)
    cm = build_costmap(occ, unk, geo)
    if not cm.traversable.any():
        return
    r, c = np.argwhere(cm.traversable)[0]
    start = geo.cell_to_world(r, c)
    wave = cost_to_go(cm, (float(start[0]), float(start[1])))
    for f in find_frontiers(free, unk, cm, np.isfinite(wave), FrontierParams(min_size_m=0.0)):
        assert mask[f.cells[:, 0], f.cells[:, 1]].all()
        assert np.isfinite(wave[f.goal_cell]) and cm.traversable[f.goal_cell]
