"""GridGeometry: world ↔ cell round trips (Hypothesis) and the cell convention."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapping.errors import MappingError
from mapping.geometry import GridGeometry, Pose2D

coords = st.floats(-500.0, 500.0, allow_nan=False)
geometries = st.builds(
    GridGeometry,
    resolution_m=st.sampled_from([0.01, 0.025, 0.05, 0.1, 0.5]),
    origin_x_m=coords,
    origin_y_m=coords,
    width=st.integers(1, 2000),
    height=st.integers(1, 2000),
)


@given(geometries, st.integers(0, 1999), st.integers(0, 1999))
def test_cell_centre_maps_back_to_its_cell(g: GridGeometry, row: int, col: int) -> None:
    xy = g.cell_to_world(row, col)
    assert g.world_to_cell(xy[0], xy[1]).tolist() == [row, col]


@given(geometries, coords, coords)
def test_a_point_lies_in_the_cell_it_maps_to(g: GridGeometry, x: float, y: float) -> None:
    row, col = g.world_to_cell(x, y).tolist()
    cx, cy = g.cell_to_world(row, col).tolist()
    half = g.resolution_m / 2.0 * (1.0 + 1e-9) + 1e-9
    assert abs(x - cx) <= half
    assert abs(y - cy) <= half


@given(geometries, coords, coords)
def test_one_cell_at_a_time_is_the_cell_world_to_cell_gives(
    g: GridGeometry, x: float, y: float
) -> None:
    row, col = g.cell_at(x, y)
    assert type(row) is int and type(col) is int
    assert [row, col] == g.world_to_cell(x, y).tolist()


def test_a_position_that_is_not_finite_has_no_cell() -> None:
    with pytest.raises(MappingError, match=r"\(nan, 1.0\) m is not finite"):
        GridGeometry(0.05, 0.0, 0.0, 10, 10).cell_at(float("nan"), 1.0)


def test_row_zero_is_the_smallest_y() -> None:
    g = GridGeometry(0.05, -1.0, 2.0, 10, 20)
    assert g.world_to_cell(-1.0 + 0.01, 2.0 + 0.01).tolist() == [0, 0]
    assert g.world_to_cell(-0.51, 2.99).tolist() == [19, 9]
    assert not bool(g.contains(20, 0))
    assert g.shape == (20, 10)


def test_bad_geometry_and_pose_raise() -> None:
    with pytest.raises(MappingError, match="resolution"):
        GridGeometry(0.0, 0.0, 0.0, 1, 1)
    with pytest.raises(MappingError, match="not finite"):
        Pose2D(float("nan"), 0.0, 0.0)


def test_compose_is_inverse_consistent() -> None:
    a = Pose2D(1.0, 2.0, np.pi / 2)
    b = Pose2D(1.0, 0.0, 0.0)
    c = a.compose(b)
    assert (round(c.x_m, 9), round(c.y_m, 9)) == (1.0, 3.0)
