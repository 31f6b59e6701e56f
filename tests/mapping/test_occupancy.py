"""OccupancyGrid: ray casting on synthetic scenes with known answers, growth, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.errors import GridError
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from perception.sensors import LaserScan

RES = 0.05


def _scan(
    ranges: list[float] | np.ndarray,
    angle_min: float = -math.pi,
    span: float = 2 * math.pi,
    range_min: float = 0.05,
    range_max: float = 3.5,
) -> LaserScan:
    r = np.asarray(ranges, dtype=np.float32)
    inc = span / r.size
    return LaserScan(angle_min, angle_min + span, inc, range_min, range_max, r)


def _box_ranges(pose: Pose2D, angles: np.ndarray, half: float) -> np.ndarray:
    """Exact ranges from `pose` to the walls of the square [-half, half]² (ray–box exit)."""
    dx, dy = np.cos(angles + pose.yaw_rad), np.sin(angles + pose.yaw_rad)
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, (half - pose.x_m) / dx, (-half - pose.x_m) / dx)
        ty = np.where(dy > 0, (half - pose.y_m) / dy, (-half - pose.y_m) / dy)
    return np.minimum(np.abs(tx), np.abs(ty))


def test_single_beam_marks_free_cells_then_the_hit() -> None:
    g = OccupancyGrid.fixed(GridGeometry(RES, 0.0, 0.0, 40, 3))
    # One beam along +x from the centre of cell (1, 0), hitting at x = 1.025 (cell col 20).
    scan = LaserScan(0.0, 0.0, 0.1, 0.0, 3.5, np.array([1.0], dtype=np.float32))
    assert g.update(scan, Pose2D(0.025, 0.075, 0.0)) == 1
    row = g.to_ros()[1]
    assert np.all(row[:20] == round(100 / (1 + math.exp(0.4))))  # free once: p = 0.40
    assert row[20] == round(100 / (1 + math.exp(-0.85)))  # hit once: p = 0.70
    assert np.all(row[21:] == -1)
    assert np.all(g.to_ros()[[0, 2]] == -1)
    assert g.occupied_mask()[1].nonzero()[0].tolist() == [20]


def test_circle_of_hits_around_the_robot() -> None:
    g = OccupancyGrid.growing(RES)
    g.update(_scan(np.full(720, 1.0)), Pose2D(0.0, 0.0, 0.0))
    rows, cols = np.nonzero(g.occupied_mask())
    xy = g.geometry.cell_to_world(rows, cols)
    d = np.hypot(xy[:, 0], xy[:, 1])
    assert np.all(np.abs(d - 1.0) <= RES * math.sqrt(2) / 2 + 1e-9)
    fr, fc = np.nonzero(g.free_mask())
    fd = np.hypot(*g.geometry.cell_to_world(fr, fc).T)
    assert fd.max() < 1.0 + RES
    assert g.free_mask()[
        g.geometry.world_to_cell(0.5, 0.0)[0], g.geometry.world_to_cell(0.5, 0.0)[1]
    ]


def test_box_room_from_several_poses_is_mapped_with_walls_on_the_walls() -> None:
    half = 1.51  # the walls run through cell centres, away from cell borders
    g = OccupancyGrid.fixed(GridGeometry(RES, -2.0, -2.0, 80, 80))
    angles = -math.pi + 2 * math.pi / 720 * np.arange(720)
    for pose in (Pose2D(0.0, 0.0, 0.0), Pose2D(0.7, -0.4, 1.0), Pose2D(-0.6, 0.8, -2.0)):
        g.update(_scan(_box_ranges(pose, angles, half)), pose)
    rows, cols = np.nonzero(g.occupied_mask())
    xy = g.geometry.cell_to_world(rows, cols)
    to_wall = half - np.maximum(np.abs(xy[:, 0]), np.abs(xy[:, 1]))
    assert np.all(np.abs(to_wall) <= RES / 2)  # every occupied cell is a wall cell
    inside = g.geometry.world_to_cell(np.array([0.0, 1.2, -1.2]), np.array([0.0, -1.2, 1.2]))
    assert np.all(g.free_mask()[inside[:, 0], inside[:, 1]])
    outside = g.geometry.world_to_cell(1.8, 1.8)
    assert g.unknown_mask()[outside[0], outside[1]]
    # The walls are closed: along the top wall every column has a wall cell.
    top = g.occupied_mask()[g.geometry.world_to_cell(0.0, half)[0]]
    assert top[g.geometry.world_to_cell(-1.4, 0)[1] : g.geometry.world_to_cell(1.4, 0)[1]].all()


def test_no_return_clears_only_up_to_range_max() -> None:
    g = OccupancyGrid.fixed(GridGeometry(RES, -5.0, -5.0, 200, 200))
    g.update(_scan([math.inf] * 4, range_max=2.0), Pose2D(0.0, 0.0, 0.0))
    rows, cols = np.nonzero(g.free_mask())
    d = np.hypot(*g.geometry.cell_to_world(rows, cols).T)
    assert 2.0 - RES < d.max() <= 2.0 + RES
    assert not g.occupied_mask().any()
    # range_max + inf_epsilon (use_inf false) reads as no return too.
    h = OccupancyGrid.fixed(g.geometry)
    h.update(_scan([3.0] * 4, range_max=2.0), Pose2D(0.0, 0.0, 0.0))
    assert not h.occupied_mask().any()
    assert np.array_equal(h.free_mask(), g.free_mask())


def test_no_return_clear_m_zero_skips_those_rays() -> None:
    g = OccupancyGrid.growing(RES)
    used = g.update(
        _scan([math.inf, 1.0, math.inf, math.inf]), Pose2D(0, 0, 0), no_return_clear_m=0
    )
    assert used == 1
    assert g.occupied_mask().sum() == 1


def test_invalid_beams_are_skipped_and_an_empty_scan_changes_nothing() -> None:
    g = OccupancyGrid.growing(RES)
    g.update(_scan([1.0] * 8), Pose2D(0, 0, 0))
    before = g.log_odds.copy()
    empty = LaserScan(0.0, 1.0, 0.1, 0.0, 3.5, np.zeros(0, np.float32))
    assert g.update(empty, Pose2D(0, 0, 0)) == 0
    assert g.update(_scan([math.nan, -math.inf, 0.01, math.nan]), Pose2D(0, 0, 0)) == 0
    assert np.array_equal(g.log_odds, before)


def test_the_revision_counts_the_updates_that_integrated_beams() -> None:
    g = OccupancyGrid.growing(RES)
    assert g.revision == 0
    g.update(_scan([1.0] * 8), Pose2D(0, 0, 0))
    g.update(_scan([2.0] * 8), Pose2D(0, 0, 0))
    assert g.revision == 2
    empty = LaserScan(0.0, 1.0, 0.1, 0.0, 3.5, np.zeros(0, np.float32))
    g.update(empty, Pose2D(0, 0, 0))
    g.update(_scan([math.nan] * 4), Pose2D(0, 0, 0))
    assert g.revision == 2  # nothing integrated
    assert g.copy().revision == 0


def test_a_cell_is_updated_once_per_scan_and_a_hit_wins_over_a_pass() -> None:
    g = OccupancyGrid.fixed(GridGeometry(RES, 0.0, 0.0, 40, 40))
    pose = Pose2D(0.025, 0.025, 0.0)
    # Three nearly parallel beams ending in the same cell; a fourth passing through it.
    scan = LaserScan(0.0, 0.002, 0.001, 0.0, 3.5, np.array([1.0, 1.0, 1.0], np.float32))
    g.update(scan, pose)
    end = g.geometry.world_to_cell(1.025, 0.025)
    assert g.log_odds[end[0], end[1]] == pytest.approx(0.85)
    g2 = OccupancyGrid.fixed(g.geometry)
    g2.update(LaserScan(0.0, 0.001, 0.001, 0.0, 3.5, np.array([1.0, 1.5], np.float32)), pose)
    assert g2.log_odds[end[0], end[1]] == pytest.approx(0.85)


def test_log_odds_are_clamped() -> None:
    p = OccupancyParams()
    g = OccupancyGrid.growing(RES, p)
    for _ in range(50):
        g.update(_scan([1.0] * 90), Pose2D(0, 0, 0))
    assert g.log_odds.max() == pytest.approx(p.log_odds_max)
    assert g.log_odds.min() == pytest.approx(p.log_odds_min)


def test_growth_keeps_old_cells_where_they_were() -> None:
    g = OccupancyGrid.growing(RES)
    g.update(_scan([1.0] * 90), Pose2D(0, 0, 0))
    first = g.geometry
    occupied_xy = {
        tuple(np.round(v, 6)) for v in first.cell_to_world(*np.nonzero(g.occupied_mask()))
    }
    g.update(_scan([1.0] * 90), Pose2D(10.0, -7.0, 0.3))
    assert g.geometry.width > first.width and g.geometry.height > first.height
    for origin in (g.geometry.origin_x_m, g.geometry.origin_y_m):
        assert abs(origin / RES - round(origin / RES)) < 1e-6  # on the lattice
    now = g.geometry.cell_to_world(*np.nonzero(g.occupied_mask()))
    now_xy = {tuple(np.round(v, 6)) for v in now}
    assert occupied_xy <= now_xy


def test_a_growing_grid_keeps_unknown_space_beyond_what_was_seen() -> None:
    # Driving along a corridor in small steps: each scan ends inside the grid, but the grid
    # grows before seen space comes within half the margin (1 m) of an edge, so there is
    # always unknown space beyond it for a frontier to face.
    g = OccupancyGrid.growing(RES)
    scan = LaserScan(-0.2, 0.2, 0.1, 0.0, 3.5, np.full(5, np.inf, np.float32))
    for step in range(40):
        g.update(scan, Pose2D(0.1 * step, 0.0, 0.0), no_return_clear_m=3.0)
        seen = np.nonzero(g.free_mask())
        x_far = g.geometry.cell_to_world(seen[0], seen[1])[:, 0].max()
        edge = g.geometry.origin_x_m + g.geometry.width * RES
        assert edge - x_far >= 0.5 * g.params.grow_margin_m - RES, step


def test_fixed_grid_cuts_rays_at_its_bounds() -> None:
    geometry = GridGeometry(RES, 0.0, 0.0, 20, 20)
    g = OccupancyGrid.fixed(geometry)
    g.update(_scan([3.0] * 90), Pose2D(0.5, 0.5, 0.0))
    assert g.geometry == geometry
    assert not g.occupied_mask().any()
    assert g.free_mask().sum() > 200


def test_to_ros_matches_the_masks() -> None:
    g = OccupancyGrid.growing(RES)
    g.update(_scan([1.0] * 180), Pose2D(0, 0, 0))
    g.update(_scan([1.3] * 180), Pose2D(0.1, 0, 0))
    ros = g.to_ros()
    assert ros.dtype == np.int8
    assert np.array_equal(ros == -1, g.unknown_mask())
    assert np.all(ros[g.occupied_mask()] >= 65)
    assert np.all(ros[g.free_mask()] <= 45)


def test_bad_parameters_raise() -> None:
    with pytest.raises(GridError, match="log_odds_free"):
        OccupancyParams(log_odds_free=0.2)
    with pytest.raises(GridError, match="thresholds"):
        OccupancyParams(free_thresh=0.6)
    g = OccupancyGrid.growing(RES)
    with pytest.raises(GridError, match="max_range_m"):
        g.update(_scan([1.0]), Pose2D(0, 0, 0), max_range_m=-1.0)
    with pytest.raises(GridError, match="does not match"):
        OccupancyGrid(GridGeometry(RES, 0, 0, 3, 3), np.zeros((2, 2), np.float32))


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.floats(-math.pi, math.pi),
    st.lists(st.floats(0.1, 4.0), min_size=1, max_size=64),
)
def test_every_hit_cell_holds_a_beam_end(
    x: float, y: float, yaw: float, ranges: list[float]
) -> None:
    g = OccupancyGrid.growing(RES)
    scan = _scan(ranges)
    g.update(scan, Pose2D(x, y, yaw))
    r = scan.ranges.astype(np.float64)
    a = scan.angles_rad() + yaw
    hits = r < scan.range_max
    ends = g.geometry.world_to_cell(x + r[hits] * np.cos(a[hits]), y + r[hits] * np.sin(a[hits]))
    expected = {tuple(c) for c in ends.tolist()}
    assert {tuple(c) for c in np.argwhere(g.occupied_mask()).tolist()} == expected


def test_no_return_clearing_per_beam() -> None:
    grid = OccupancyGrid.fixed(GridGeometry(0.05, -5.0, -5.0, 200, 200))
    scan = LaserScan(
        0.0, math.pi / 2, math.pi / 2, 0.1, 3.0, np.array([np.inf, np.inf], np.float32)
    )
    grid.update(scan, Pose2D(0.0, 0.0, 0.0), no_return_clear_m=np.array([2.0, 0.0]))
    east = grid.geometry.world_to_cell(1.5, 0.0)
    north = grid.geometry.world_to_cell(0.0, 1.5)
    assert grid.free_mask()[east[0], east[1]]
    assert grid.unknown_mask()[north[0], north[1]]  # that beam cleared nothing
    with pytest.raises(GridError, match="3 values for a scan of 2 beams"):
        grid.update(scan, Pose2D(0.0, 0.0, 0.0), no_return_clear_m=np.zeros(3))


def test_clearing_starts_where_asked_and_keeps_what_was_believed_nearer() -> None:
    g = OccupancyGrid.fixed(GridGeometry(RES, 0.0, 0.0, 60, 3))
    pose = Pose2D(0.025, 0.075, 0.0)
    # First an obstacle at x = 0.5 (col 10) is seen; then, blind near the robot, a beam
    # returns from x = 2.0 past it, clearing only from 0.8 m on.
    g.update(LaserScan(0.0, 0.0, 0.1, 0.0, 3.5, np.array([0.5], np.float32)), pose)
    g.update(LaserScan(0.0, 0.0, 0.1, 0.0, 3.5, np.array([0.5], np.float32)), pose)
    far = LaserScan(0.0, 0.0, 0.1, 0.0, 3.5, np.array([2.0], np.float32))
    before = g.log_odds[1].copy()
    for _ in range(30):
        g.update(far, pose, clear_from_m=0.8)
    after = g.log_odds[1].copy()
    assert g.occupied_mask()[1, 10]  # the obstacle survives 30 blind scans
    np.testing.assert_array_equal(after[:16], before[:16])  # nothing nearer 0.8 m changed
    assert np.all(g.free_mask()[1, 17:40]) and g.occupied_mask()[1, 40]
    g.update(far, pose)  # a scan that can vouch for the near space clears it
    assert after[10] > g.log_odds[1, 10]
    with pytest.raises(GridError, match="clear_from_m"):
        g.update(far, pose, clear_from_m=np.array([0.1, 0.2]))
    with pytest.raises(GridError, match="must be ≥ 0"):
        g.update(far, pose, clear_from_m=-1.0)


def _array_cast(
    grid: OccupancyGrid,
    layer: np.ndarray,
    pose: Pose2D,
    end_x: np.ndarray,
    end_y: np.ndarray,
    hit: np.ndarray,
    clear_from_frac: np.ndarray,
) -> None:
    """OccupancyGrid._cast as NumPy array code (what the compiled kernel replaced, kept as
    its reference): every ray's samples at once, fancy-index writes into `layer`."""
    g, p = grid.geometry, grid._params
    res = g.resolution_m
    c0, r0 = (pose.x_m - g.origin_x_m) / res, (pose.y_m - g.origin_y_m) / res
    dc, dr = (end_x - g.origin_x_m) / res - c0, (end_y - g.origin_y_m) / res - r0
    steps = np.maximum(np.ceil(np.maximum(np.abs(dc), np.abs(dr))), 1.0)
    n_free = np.where(hit, steps, steps + 1.0).astype(np.int64)
    k = int(n_free.max())
    t = np.arange(k, dtype=np.float32)[None, :] / steps.astype(np.float32)[:, None]
    cols_f = np.float32(c0) + t * dc.astype(np.float32)[:, None]
    rows_f = np.float32(r0) + t * dr.astype(np.float32)[:, None]
    take = (np.arange(k)[None, :] < n_free[:, None]) & (
        t >= clear_from_frac.astype(np.float32)[:, None]
    )
    end_c = np.floor(c0 + dc[hit]).astype(np.int64)
    end_r = np.floor(r0 + dr[hit]).astype(np.int64)
    if not grid._grows:
        take &= (rows_f >= 0) & (rows_f < g.height) & (cols_f >= 0) & (cols_f < g.width)
        inside = (end_r >= 0) & (end_r < g.height) & (end_c >= 0) & (end_c < g.width)
        end_r, end_c = end_r[inside], end_c[inside]
    cols, rows = cols_f.astype(np.int32), rows_f.astype(np.int32)
    if grid._grows:
        np.minimum(cols, g.width - 1, out=cols)
        np.minimum(rows, g.height - 1, out=rows)
        end_r, end_c = np.clip(end_r, 0, g.height - 1), np.clip(end_c, 0, g.width - 1)
    free_flat = (rows * np.int32(g.width) + cols)[take]
    hit_flat = end_r * g.width + end_c
    flat = layer.reshape(-1)
    before_hit = flat[hit_flat]
    flat[free_flat] = np.maximum(flat[free_flat] + np.float32(p.log_odds_free), p.log_odds_min)
    flat[hit_flat] = np.minimum(before_hit + np.float32(p.log_odds_hit), p.log_odds_max)


@pytest.mark.parametrize("grows", [True, False], ids=["growing", "fixed"])
def test_the_kernel_casts_the_cells_of_the_array_code(
    grows: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    # 60 scans from random poses (some near and past a fixed grid's border) with hits, no
    # returns, per-beam clearing limits and starts (of both layers): the same log-odds, bit
    # for bit.
    rng = np.random.default_rng(11)
    geometry = GridGeometry(RES, -2.0, -1.5, 90, 70)
    params = OccupancyParams(log_odds_min=-1.0)  # reached after 3 passes: clamping matters
    fast = OccupancyGrid.growing(RES, params) if grows else OccupancyGrid(geometry, params=params)
    slow = OccupancyGrid.growing(RES, params) if grows else OccupancyGrid(geometry, params=params)
    monkeypatch.setattr(slow, "_cast", lambda *args: _array_cast(slow, *args))
    for _ in range(60):
        pose = Pose2D(*rng.uniform(-2.5, 3.0, 2), float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.0, 4.0, 161)
        ranges[rng.random(161) < 0.2] = math.inf
        scan = _scan(ranges, -0.5, 1.0, 0.1, 3.5)
        kwargs = {
            "no_return_clear_m": rng.choice([0.0, 1.6, 3.5], 161),
            "clear_from_m": rng.choice([0.0, 0.0, 0.8], 161),
            "vouch_from_m": rng.choice([0.0, 1.1, 1.3], 161),
        }
        assert fast.update(scan, pose, **kwargs) == slow.update(scan, pose, **kwargs)
        assert fast.geometry == slow.geometry
        np.testing.assert_array_equal(fast._log_odds, slow._log_odds)
        np.testing.assert_array_equal(fast.vouched_log_odds, slow.vouched_log_odds)
    assert (fast._log_odds == params.log_odds_min).any() and (fast._log_odds > 0).any()


def test_a_grid_from_a_fortran_ordered_layer_updates_like_any_other() -> None:
    # The kernel writes through a flat view, so the grid keeps its layer C-contiguous.
    geometry = GridGeometry(RES, -1.0, -1.0, 40, 40)
    layer = np.linspace(-1.0, 1.0, 1600, dtype=np.float32).reshape(40, 40)
    scan = _scan([0.6, 0.9, math.inf, 1.2], -1.0, 2.0)
    grids = [OccupancyGrid(geometry, np.asfortranarray(layer)), OccupancyGrid(geometry, layer)]
    for grid in grids:
        grid.update(scan, Pose2D(0.0, 0.0, 0.3))
    np.testing.assert_array_equal(grids[0].log_odds, grids[1].log_odds)
    assert not np.array_equal(grids[0].log_odds, layer)


def test_contacts_stay_occupied_through_clearing_scans_growth_and_copies() -> None:
    g = OccupancyGrid.growing(RES)
    # a beam along +x to 2.0 m clears through a contact at x = 1.0 m, which stays occupied
    g.mark_contacts(np.array([[1.0, 0.0]]))
    beam = LaserScan(0.0, 0.0, 0.1, 0.05, 3.5, np.array([2.0], dtype=np.float32))
    for _ in range(20):
        g.update(beam, Pose2D(0.0, 0.0, 0.0))
    r, c = g.geometry.world_to_cell(1.0, 0.0)
    before = g.geometry.world_to_cell(0.8, 0.0)
    assert g.log_odds[r, c] == g.params.log_odds_max
    assert g.free_mask()[before[0], before[1]]  # the rest of the beam was cleared
    # growth moves the cell, the contact goes with it; copies keep it
    g.update(beam, Pose2D(-6.0, 0.0, 0.0))
    r, c = g.geometry.world_to_cell(1.0, 0.0)
    assert g.occupied_mask()[r, c]
    copy = g.copy()
    assert copy.revision == 0  # a copy starts at 0, contacts or not
    copy.update(beam, Pose2D(0.0, 0.0, 0.0))
    assert copy.occupied_mask()[r, c] and copy.contacts.tolist() == [[1.0, 0.0]]
    assert not g.contacts.flags.writeable


def test_contacts_refuse_bad_points() -> None:
    g = OccupancyGrid.fixed(GridGeometry(RES, 0.0, 0.0, 10, 10))
    with pytest.raises(GridError, match=r"contact points \[\[nan, 0.1\]\] must be finite"):
        g.mark_contacts(np.array([[np.nan, 0.1]]))
    with pytest.raises(GridError, match=r"contact points \[\[5.0, 0.1\]\] lie outside the grid"):
        g.mark_contacts(np.array([[5.0, 0.1]]))
    assert g.contacts.shape == (0, 2) and g.revision == 0


def _cell(grid: OccupancyGrid, x_m: float, y_m: float = 0.0) -> tuple[int, int]:
    row, col = grid.geometry.world_to_cell(x_m, y_m)
    return int(row), int(col)


def _ahead(range_m: float) -> LaserScan:
    """One beam straight ahead of the scan frame."""
    return _scan([range_m], 0.0, 1e-3)


def test_without_vouch_from_there_is_no_vouched_layer_and_nothing_is_unvouched() -> None:
    grid = OccupancyGrid.growing(RES)
    grid.update(_ahead(2.0), Pose2D(0.0, 0.0, 0.0))
    assert grid.vouched_log_odds is None
    assert not grid.unvouched_mask().any() and not grid.vouched_occupied_mask().any()
    assert grid.free_mask()[_cell(grid, 1.0)]


def test_the_vouched_layer_is_cleared_only_from_where_a_beam_vouches_for_the_floor() -> None:
    grid = OccupancyGrid.growing(RES)
    grid.update(_ahead(2.0), Pose2D(0.0, 0.0, 0.0), vouch_from_m=1.2)
    vouched = grid.vouched_log_odds
    assert vouched is not None and vouched.shape == grid.geometry.shape
    assert not vouched.flags.writeable
    near, far, wall = _cell(grid, 0.6), _cell(grid, 1.6), _cell(grid, 2.02)
    # The main layer is cleared all along; the vouched one only from 1.2 m on.
    assert grid.free_mask()[near] and grid.free_mask()[far]
    assert vouched[near] == 0.0 and vouched[far] < 0.0
    assert grid.unvouched_mask()[near] and not grid.unvouched_mask()[far]
    # The hit is marked in both layers.
    assert grid.occupied_mask()[wall] and grid.vouched_occupied_mask()[wall]


def test_an_obstacle_looked_over_from_too_near_stays_an_obstacle_in_the_vouched_layer() -> None:
    # A seat 1.5 m ahead is seen from afar; then, 0.6 m from it, the camera's beams pass
    # over it to the far wall: they clear it in the main layer, not in the vouched one.
    grid = OccupancyGrid.growing(RES, OccupancyParams(log_odds_hit=0.85, log_odds_free=-0.4))
    grid.update(_ahead(1.5), Pose2D(0.0, 0.0, 0.0), vouch_from_m=1.2)
    seat = _cell(grid, 1.52)
    assert grid.occupied_mask()[seat] and grid.vouched_occupied_mask()[seat]
    for _ in range(5):
        grid.update(_ahead(3.0), Pose2D(0.9, 0.0, 0.0), vouch_from_m=1.2)
    assert grid.free_mask()[seat]
    assert grid.vouched_occupied_mask()[seat] and grid.unvouched_mask()[seat]
    # Seen from afar again (2 m back) with nothing there, it is vouched free.
    for _ in range(5):
        grid.update(_ahead(3.0), Pose2D(-0.5, 0.0, 0.0), vouch_from_m=1.2)
    assert not grid.vouched_occupied_mask()[seat] and not grid.unvouched_mask()[seat]


def test_a_grid_with_a_vouched_layer_gives_it_scans_without_vouch_from_too() -> None:
    # Such a scan (a planar laser's) vouches for all it clears, and its hits are marked.
    grid = OccupancyGrid.growing(RES)
    grid.update(_ahead(2.0), Pose2D(0.0, 0.0, 0.0), vouch_from_m=1.2)
    near, seat = _cell(grid, 0.6), _cell(grid, 1.52)
    assert grid.unvouched_mask()[near] and grid.vouched_log_odds is not None
    seat_before = float(grid.vouched_log_odds[seat])  # cleared by the first scan
    grid.update(_ahead(1.5), Pose2D(0.0, 0.0, 0.0), clear_from_m=0.3)
    vouched = grid.vouched_log_odds  # kept, and grown with the grid
    assert vouched is not None and vouched.shape == grid.log_odds.shape
    assert vouched[near] < 0.0 and vouched[_cell(grid, 0.2)] == 0.0
    assert vouched[seat] == pytest.approx(seat_before + grid.params.log_odds_hit)


def test_the_vouched_layer_grows_copies_and_keeps_contacts_with_the_grid() -> None:
    grid = OccupancyGrid.growing(RES)
    grid.update(_ahead(1.0), Pose2D(0.0, 0.0, 0.0), vouch_from_m=0.5)
    grid.update(_ahead(3.0), Pose2D(5.0, 4.0, 0.0), vouch_from_m=0.5)  # grows
    assert grid.vouched_log_odds is not None
    assert grid.vouched_log_odds.shape == grid.geometry.shape
    assert grid.vouched_occupied_mask()[_cell(grid, 1.02)]  # kept where it was
    grid.mark_contacts(np.array([[6.0, 4.0]]))
    assert grid.vouched_occupied_mask()[_cell(grid, 6.0, 4.0)]
    copy = grid.copy()
    grid.update(_ahead(3.0), Pose2D(0.0, 0.0, 0.0), vouch_from_m=0.0)
    assert copy.vouched_log_odds is not None
    assert not np.array_equal(copy.vouched_log_odds, grid.vouched_log_odds)


def test_a_wrong_vouched_layer_or_vouch_range_names_the_value() -> None:
    geometry = GridGeometry(RES, 0.0, 0.0, 10, 10)
    with pytest.raises(GridError, match=r"vouched log-odds shape \(3, 3\)"):
        OccupancyGrid(geometry, vouched_log_odds=np.zeros((3, 3), np.float32))
    with pytest.raises(GridError, match="vouched log-odds layer contains NaN"):
        OccupancyGrid(geometry, vouched_log_odds=np.full((10, 10), np.nan, np.float32))
    grid = OccupancyGrid.growing(RES)
    with pytest.raises(GridError, match="vouch_from_m has 2 values for a scan of 3 beams"):
        grid.update(_scan([1.0, 1.0, 1.0]), Pose2D(0.0, 0.0, 0.0), vouch_from_m=[1.0, 1.0])
    with pytest.raises(GridError, match=r"vouch_from_m -1.0 must be ≥ 0"):
        grid.update(_scan([1.0]), Pose2D(0.0, 0.0, 0.0), vouch_from_m=-1.0)
