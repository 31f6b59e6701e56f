"""A*: optimality against skimage's MCP, properties, shortcutting, errors, the wavefront, the
costs between cells."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from skimage.graph import MCP_Geometric

from mapping.astar import START_ESCAPE_M, cost_to_go, costs_between, grid_astar, plan_path
from mapping.costmap import CostMap, CostmapParams, build_costmap
from mapping.errors import MappingError, NoPathError
from mapping.geometry import GridGeometry

RES = 0.05


def _room(n: int = 60, wall_gap: bool = True) -> tuple[np.ndarray, GridGeometry]:
    occ = np.zeros((n, n), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, n // 2] = True
    if wall_gap:
        occ[n // 2 - 6 : n // 2 + 6, n // 2] = False
    return occ, GridGeometry(RES, 0.0, 0.0, n, n)


def test_matches_mcp_geometric_cost_with_wall_cost() -> None:
    occ, geo = _room()
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(wall_cost_scale=3.0))
    s, g = (10, 10), (50, 50)
    cells, cost = grid_astar(cm.cost, s, g, RES)
    mcp = MCP_Geometric(cm.cost, fully_connected=True)
    cum, _ = mcp.find_costs([s], [g], find_all_ends=True)
    assert cost == pytest.approx(cum[g] * RES, rel=1e-9)
    assert tuple(cells[0]) == s and tuple(cells[-1]) == g


def test_path_is_in_metres_and_shortcut_is_shorter() -> None:
    occ, geo = _room()
    cm = build_costmap(occ, np.zeros_like(occ), geo)
    path = plan_path(cm, (0.5, 0.5), (2.5, 2.5))
    assert path.points_m.shape[1] == 2
    assert np.allclose(path.points_m[0], (0.5, 0.5)) and np.allclose(path.points_m[-1], (2.5, 2.5))
    assert len(path.points_m) < len(path.cells)
    assert path.length_m <= path.cost + 1e-9


def test_no_path_names_start_and_goal() -> None:
    occ, geo = _room(wall_gap=False)
    cm = build_costmap(occ, np.zeros_like(occ), geo)
    with pytest.raises(NoPathError, match=r"\(0\.50, 0\.50\) to \(2\.50, 2\.50\)"):
        plan_path(cm, (0.5, 0.5), (2.5, 2.5))
    with pytest.raises(NoPathError, match="inflated obstacle"):
        plan_path(cm, (0.5, 0.5), (1.5, 1.5))
    with pytest.raises(NoPathError, match="outside"):
        plan_path(cm, (0.5, 0.5), (9.0, 9.0))


def test_start_in_inflated_zone_escapes_to_nearest_free_cell() -> None:
    occ, geo = _room()
    cm = build_costmap(occ, np.zeros_like(occ), geo)
    start = (0.08, 0.5)  # 1.6 cells from the outer wall: inside the 0.23 m lethal zone
    assert not cm.traversable[cm.cell_of(*start)]
    path = plan_path(cm, start, (1.0, 1.0))
    assert cm.traversable[tuple(path.cells[0])]
    assert np.allclose(path.points_m[0], start)


def _beside_a_wall() -> tuple[CostMap, tuple[float, float], tuple[float, float]]:
    """A wall (the cells of row 30, x 0.5–2.0 m) and a start just before its end, 0.23 m to
    the side of its line and 0.26 m from its first cell, inside the 0.28 m lethal zone, with
    the goal straight on past its far end: office_b seed 2's robot, driving along a cabinet
    it had just mapped (tests/motion drives the follower there)."""
    occ = np.zeros((60, 80), dtype=bool)
    occ[30, 10:40] = True
    geo = GridGeometry(RES, 0.0, 0.0, 80, 60)
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(inflation_margin_m=0.10))
    start = (0.525 - 0.12, 1.525 - 0.23)
    return cm, start, (3.0, start[1])


def _crosses_lethal(cm: CostMap, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the segment a–b [m] passes through a non-traversable cell (1 cm steps)."""
    n = max(2, int(np.linalg.norm(b - a) / 0.01))
    return any(not cm.traversable[cm.cell_of(*p)] for p in np.linspace(a, b, n))


def test_a_start_in_the_inflated_zone_leaves_it_by_its_escape_cell_first() -> None:
    cm, start, goal = _beside_a_wall()
    assert not cm.traversable[cm.cell_of(*start)]
    path = plan_path(cm, start, goal)
    escape = tuple(path.cells[0])
    assert cm.traversable[escape]
    centre = cm.geometry.cell_to_world(np.array([escape[0]]), np.array([escape[1]]))[0]
    assert np.allclose(path.points_m[0], start) and np.allclose(path.points_m[1], centre)
    assert np.linalg.norm(path.points_m[1] - path.points_m[0]) <= START_ESCAPE_M
    # From the escape cell on, the polyline keeps out of the zone; straight from the start
    # to the next waypoint it would run along the wall inside it.
    assert not any(
        _crosses_lethal(cm, a, b)
        for a, b in zip(path.points_m[1:-2], path.points_m[2:-1], strict=True)
    )
    assert _crosses_lethal(cm, path.points_m[0], path.points_m[2])


def test_wavefront_equals_astar_costs() -> None:
    occ, geo = _room()
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(wall_cost_scale=1.0))
    start_xy = tuple(geo.cell_to_world(10, 10))
    wave = cost_to_go(cm, (float(start_xy[0]), float(start_xy[1])))
    for goal in [(50, 50), (40, 12), (12, 45)]:
        _, cost = grid_astar(cm.cost, (10, 10), goal, RES)
        assert wave[goal] == pytest.approx(cost, rel=1e-9)
    assert np.all(np.isinf(wave[~cm.traversable]))


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    pick=st.integers(0, 2**31),
    g=st.tuples(st.integers(2, 37), st.integers(2, 37)),
)
def test_path_properties(seed: int, pick: int, g: tuple[int, int]) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.random((40, 40)) < 0.04
    geo = GridGeometry(RES, 0.0, 0.0, 40, 40)
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(inflation_margin_m=0.0))
    # The start is drawn among the traversable cells (a lethal start is escaped first:
    # tested elsewhere); drawing any cell and discarding lethal ones failed Hypothesis's
    # health check on maps where most cells are lethal.
    starts = np.argwhere(cm.traversable)
    assume(len(starts) > 0)
    s = (int(starts[pick % len(starts), 0]), int(starts[pick % len(starts), 1]))
    sxy, gxy = geo.cell_to_world(*s), geo.cell_to_world(*g)
    try:
        path = plan_path(cm, (float(sxy[0]), float(sxy[1])), (float(gxy[0]), float(gxy[1])))
    except NoPathError:
        wave = cost_to_go(cm, (float(sxy[0]), float(sxy[1])))
        assert not cm.traversable[g] or math.isinf(wave[g])
        return
    steps = np.abs(np.diff(path.cells, axis=0))
    assert np.all(steps.max(axis=1) == 1)  # 8-connected
    assert cm.traversable[path.cells[:, 0], path.cells[:, 1]].all()  # collision-free
    # every shortcut segment stays in traversable cells (sampled densely)
    for a, b in zip(path.points_m[:-1], path.points_m[1:], strict=True):
        t = np.linspace(0.0, 1.0, 200)[:, None]
        rc = geo.world_to_cell(*(a + (b - a) * t).T)
        assert cm.traversable[rc[:, 0], rc[:, 1]].all()
    straight = math.dist(path.points_m[0], path.points_m[-1])
    assert path.length_m >= straight - 1e-9
    assert path.cost >= straight - RES * math.sqrt(2)


def _heap_dijkstra(cost: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Textbook Dijkstra with heapq and the cost map's move rule (the same sum, term by term,
    as the compiled wavefront)."""
    dist = np.full(cost.shape, np.inf)
    dist[start] = 0.0
    heap = [(0.0, start)]
    done = np.zeros(cost.shape, bool)
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if done[r, c]:
            continue
        done[r, c] = True
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                inside = 0 <= nr < cost.shape[0] and 0 <= nc < cost.shape[1]
                if (dr, dc) == (0, 0) or not inside or not np.isfinite(cost[nr, nc]):
                    continue
                step = math.sqrt(2.0) if dr and dc else 1.0
                nd = d + step * RES * 0.5 * (cost[r, c] + cost[nr, nc])
                if nd < dist[nr, nc]:
                    dist[nr, nc] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return dist


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), lethal=st.floats(0.0, 0.4))
def test_wavefront_equals_the_heap_dijkstra_bit_for_bit(seed: int, lethal: float) -> None:
    rng = np.random.default_rng(seed)
    cost = 1.0 + 4.0 * rng.random((30, 41)) ** 3  # mostly cheap, some costly cells
    cost[rng.random(cost.shape) < lethal] = np.inf
    cost[15, 20] = 1.0
    geo = GridGeometry(RES, 0.0, 0.0, 41, 30)
    cm = CostMap(geo, cost, np.full(cost.shape, 1.0), CostmapParams())
    wave = cost_to_go(cm, tuple(float(v) for v in geo.cell_to_world(15, 20)))
    assert np.array_equal(wave, _heap_dijkstra(cost, (15, 20)))


def test_wavefront_refuses_a_cost_map_with_free_cells() -> None:
    geo = GridGeometry(RES, 0.0, 0.0, 8, 8)
    cm = CostMap(geo, np.zeros((8, 8)), np.ones((8, 8)), CostmapParams())
    with pytest.raises(MappingError, match="costing 0.0"):
        cost_to_go(cm, (0.2, 0.2))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), lethal=st.floats(0.0, 0.3), cap=st.floats(0.2, 3.0))
def test_costs_between_cells_are_the_heap_dijkstras_up_to_the_cap(
    seed: int, lethal: float, cap: float
) -> None:
    rng = np.random.default_rng(seed)
    cost = 1.0 + 4.0 * rng.random((30, 41)) ** 3
    cost[rng.random(cost.shape) < lethal] = np.inf
    free = np.argwhere(np.isfinite(cost))
    assume(len(free) >= 2)
    cells = free[rng.choice(len(free), min(6, len(free)), replace=False)]
    cm = CostMap(GridGeometry(RES, 0.0, 0.0, 41, 30), cost, np.ones(cost.shape), CostmapParams())
    between = costs_between(cm, cells, cap)
    # Each pair is searched from its first cell (a sum taken the other way round can differ
    # in its last bit): row i of the upper triangle is the heap Dijkstra from cell i.
    exact = np.array(
        [_heap_dijkstra(cost, (int(r), int(c)))[cells[:, 0], cells[:, 1]] for r, c in cells]
    )
    upper = np.triu(np.ones(exact.shape, dtype=bool), 1)
    within = upper & (exact <= cap)
    assert np.array_equal(between[within], exact[within])  # bit for bit
    assert np.all(np.isinf(between[upper & ~within]))  # farther, or not connected
    assert np.all(np.diag(between) == 0.0)
    assert np.array_equal(between, between.T)


def test_costs_between_refuses_a_lethal_cell_and_no_thread() -> None:
    occ, geo = _room()
    cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams())
    with pytest.raises(MappingError, match="traversable"):
        costs_between(cm, np.array([[10, 10], [0, 0]]), 5.0)
    with pytest.raises(MappingError, match="threads=0 must be ≥ 1"):
        costs_between(cm, np.array([[10, 10], [12, 12]]), 5.0, threads=0)


@pytest.mark.parametrize("threads", [3, 7, None])
def test_costs_between_do_not_depend_on_how_many_threads_search(threads: int | None) -> None:
    rng = np.random.default_rng(3)
    cost = 1.0 + 4.0 * rng.random((40, 50)) ** 3
    cost[rng.random(cost.shape) < 0.15] = np.inf
    free = np.argwhere(np.isfinite(cost))
    cells = free[rng.choice(len(free), 9, replace=False)]
    cm = CostMap(GridGeometry(RES, 0.0, 0.0, 50, 40), cost, np.ones(cost.shape), CostmapParams())
    alone = costs_between(cm, cells, 1.5, threads=1)
    shared = costs_between(cm, cells, 1.5, threads=threads)
    assert np.isfinite(alone).sum() > 9 and np.isinf(alone).any()  # some pairs beyond the cap
    assert np.array_equal(shared, alone)
