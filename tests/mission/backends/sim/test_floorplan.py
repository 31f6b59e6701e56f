"""The floor-plan builder: rooms equal the ground truth, doors from door lines, bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.floorplan import (
    MIN_ROOM_AREA_M2,
    RoomShape,
    assign_categories,
    build_floorplan,
    room_shapes,
)
from mission.backends.sim.world import CELL_M

BUILDINGS = (
    "Freiburg52_scan",
    "Freiburg79_scan",
    "lab_a_scan",
    "lab_b_scan",
    "lab_c_scan",
    "lab_d_scan",
    "office_a",
    "office_b",
    "office_c",
    "office_d",
)


def _truth_regions(gt_file: Path) -> set[frozenset[int]]:
    """White 8-connected regions of a ground truth of at least MIN_ROOM_AREA_M2, as sets of
    flat cell indices of the world grid (rows flipped: world row 0 is the image's last)."""
    grey = cv2.imread(str(gt_file), cv2.IMREAD_GRAYSCALE)[::-1]
    labels, n = ndimage.label(grey >= 250, structure=np.ones((3, 3), bool))
    flat = labels.ravel()
    order = np.argsort(flat, kind="stable")
    bounds = np.searchsorted(flat[order], np.arange(n + 2))
    regions = set()
    for k in range(1, n + 1):
        cells = order[bounds[k] : bounds[k + 1]]
        if cells.size * CELL_M**2 >= MIN_ROOM_AREA_M2:
            regions.add(frozenset(cells.tolist()))
    return regions


@pytest.mark.parametrize("name", BUILDINGS)
def test_rooms_equal_the_ground_truth_regions(shared_data: Path, name: str) -> None:
    plan = shared_data / "floorplans" / f"{name}.png"
    world = build_floorplan(plan, seed=1)
    flat = world.room_labels.ravel()
    rooms = {frozenset(np.flatnonzero(flat == r.id).tolist()) for r in world.rooms}
    assert rooms == _truth_regions(plan.with_name(f"{name}_gt_segmentation.png"))
    # doors join two distinct rooms, and furniture never cuts a room off its doors
    assert world.doors and all(a != b for a, b in (d.rooms for d in world.doors))
    world.check_position(world.start.x_m, world.start.y_m)
    assert {r.category for r in world.rooms} >= {"great_hall", "water_room", "office"}


def test_one_building_with_its_door_lines(shared_data: Path) -> None:
    world = build_floorplan(shared_data / "floorplans" / "Freiburg52_scan.png", seed=0)
    assert len(world.rooms) == 10 and len(world.doors) >= 9
    # the door lines became openings: floor that belongs to no room, inside doorway zones
    assert world.opening_mask.any()
    assert (world.doorway_mask[world.opening_mask]).all()
    reach = world.reachable_free
    for room in world.rooms:
        assert (reach & (world.room_labels == room.id)).any(), room


def test_categories_follow_shape_and_size() -> None:
    shapes = [
        RoomShape(1, 40.0, 2.0, 10.0),  # long and narrow
        RoomShape(2, 120.0, 9.0, 1.5),  # the largest open room
        RoomShape(3, 8.0, 2.4, 1.4),
        RoomShape(4, 9.0, 2.6, 1.3),
        RoomShape(5, 35.0, 5.0, 1.4),
        RoomShape(6, 30.0, 4.8, 1.3),
        RoomShape(7, 12.0, 3.0, 1.3),
    ]
    cats = assign_categories(shapes, np.random.default_rng(0))
    assert cats[1] == "corridor" and cats[2] == "great_hall"
    assert "water_room" in {cats[3], cats[4], cats[7]}
    assert {cats[5], cats[6]} & {"laboratory", "seminar_room"}


def test_a_wide_branching_hallway_is_a_corridor_not_the_hall() -> None:
    """office_d's hallway network: 352 m², 3.22 m wide, elongation 34 (measured on the plan)."""
    shapes = [
        RoomShape(1, 352.0, 3.22, 34.0),
        RoomShape(2, 60.0, 4.0, 3.8),
        RoomShape(3, 8.0, 2.4, 1.4),
        RoomShape(4, 30.0, 4.8, 1.3),
        RoomShape(5, 40.0, 3.4, 8.0),  # elongated but wide and short: stays a room
    ]
    cats = assign_categories(shapes, np.random.default_rng(0))
    assert cats[1] == "corridor" and cats[2] == "great_hall" and cats[5] != "corridor"


def test_a_passage_between_doors_is_a_corridor() -> None:
    """A small room mostly made of doorway zones is a corridor; a room of the same size with
    one door, or with its doors' zones under half its floor, is not."""
    shapes = [
        RoomShape(1, 120.0, 9.0, 1.5),
        RoomShape(2, 16.9, 1.8, 5.3, doors=5, door_zone_fraction=0.59),  # lab_d_scan's room 7
        RoomShape(3, 16.9, 1.8, 5.3, doors=1, door_zone_fraction=0.59),  # a dead end
        RoomShape(4, 16.9, 1.8, 5.3, doors=3, door_zone_fraction=0.30),
        RoomShape(5, 30.0, 4.8, 1.3),
    ]
    cats = assign_categories(shapes, np.random.default_rng(0))
    assert cats[2] == "corridor"
    assert cats[3] != "corridor" and cats[4] != "corridor"


def test_lab_d_scans_passages_are_corridors(shared_data: Path) -> None:
    """lab_d_scan's room 7 (16.9 m², five doors) and room 8 (a 5.8 m² wedge between two
    doors) have more doorway zone than floor beside it (measured: 59 % and 69 %); room 11
    (four doors, 49 %) and room 14 (two doors, 43 %) stay rooms."""
    world = build_floorplan(shared_data / "floorplans" / "lab_d_scan.png", seed=0)
    shapes = {s.room_id: s for s in room_shapes(world.room_labels, world.doors, world.doorway_mask)}
    assert shapes[7].doors == 5 and shapes[7].door_zone_fraction == pytest.approx(0.59, abs=0.02)
    assert shapes[8].doors == 2 and shapes[8].door_zone_fraction == pytest.approx(0.69, abs=0.02)
    assert shapes[11].doors == 4 and shapes[11].door_zone_fraction == pytest.approx(0.49, abs=0.01)
    assert shapes[14].doors == 2 and shapes[14].door_zone_fraction == pytest.approx(0.43, abs=0.02)
    categories = {room.id: room.category for room in world.rooms}
    assert categories[7] == categories[8] == "corridor"
    assert categories[11] != "corridor" and categories[14] != "corridor"


def test_bad_input_names_the_file(tmp_path: Path, shared_data: Path) -> None:
    with pytest.raises(WorldSpecError, match="nope.png"):
        build_floorplan(tmp_path / "nope.png")
    corrupt = tmp_path / "corrupt.png"
    corrupt.write_bytes(b"not a png at all")
    cv2.imwrite(str(tmp_path / "corrupt_gt_segmentation.png"), np.full((4, 4), 255, np.uint8))
    with pytest.raises(WorldSpecError, match="corrupt.png"):
        build_floorplan(corrupt)
    plan = tmp_path / "plan.png"
    cv2.imwrite(str(plan), np.full((20, 30), 255, np.uint8))
    with pytest.raises(WorldSpecError, match="plan_gt_segmentation.png"):
        build_floorplan(plan)  # no ground truth beside it
    cv2.imwrite(str(tmp_path / "plan_gt_segmentation.png"), np.full((21, 30), 255, np.uint8))
    with pytest.raises(WorldSpecError, match="30x21"):
        build_floorplan(plan)


def test_a_plan_whose_floor_reaches_its_edge_is_refused(tmp_path: Path) -> None:
    plan = tmp_path / "white.png"  # all floor: no wall round the building
    cv2.imwrite(str(plan), np.full((40, 60), 255, np.uint8))
    cv2.imwrite(str(tmp_path / "white_gt_segmentation.png"), np.full((40, 60), 255, np.uint8))
    with pytest.raises(WorldSpecError, match="white.png' has floor on its edge"):
        build_floorplan(plan)
