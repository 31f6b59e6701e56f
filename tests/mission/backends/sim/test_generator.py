"""The procedural office generator: categories, sizes, grid, doors, reachability, seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.generator import DEFAULT_SEED, generate_office
from mission.backends.sim.materials import FURNITURE_MATERIALS
from mission.backends.sim.world import CELL_M, World
from perception.categories import CATEGORIES

SEEDS = (0, 1, 2, 5, 11)


@pytest.fixture(scope="module")
def worlds() -> dict[int, World]:
    return {seed: generate_office(seed) for seed in SEEDS}


def test_default_seed_is_a_medium_building_with_every_category() -> None:
    world = generate_office(DEFAULT_SEED)
    assert 12 <= len(world.rooms) <= 20
    present = {CATEGORIES[i] for i in np.unique(world.category_map) if i >= 0}
    assert present == set(CATEGORIES)


@pytest.mark.parametrize("seed", SEEDS)
def test_building_holds_the_required_rooms(worlds: dict[int, World], seed: int) -> None:
    world = worlds[seed]
    cats = [r.category for r in world.rooms]
    assert cats.count("great_hall") == 1
    assert cats.count("office") >= 2 and cats.count("laboratory") >= 2
    assert cats.count("seminar_room") >= 1 and cats.count("study_room") >= 1
    assert 1 <= cats.count("water_room") <= 2
    area = float(world.floor.sum()) * CELL_M**2
    assert 200.0 <= area <= 1500.0


@pytest.mark.parametrize("seed", SEEDS)
def test_walls_doors_and_heights(worlds: dict[int, World], seed: int) -> None:
    world = worlds[seed]
    assert world.geometry.resolution_m == CELL_M
    assert 2.6 <= world.wall_height_m <= 3.0
    hall = next(r for r in world.rooms if r.category == "great_hall")
    assert hall.ceiling_m > world.wall_height_m
    assert not (world.walls & (world.room_labels > 0)).any()
    for door in world.doors:
        assert 0.9 - 1e-9 <= door.width_m <= 1.2 + 1e-9
        assert "corridor" in {world.room(i).category for i in door.rooms}
    for prim in world.furniture:
        assert prim.material in FURNITURE_MATERIALS


@pytest.mark.parametrize("seed", SEEDS)
def test_every_room_is_reachable_and_the_start_is_free(worlds: dict[int, World], seed: int) -> None:
    world = worlds[seed]
    world.check_position(world.start.x_m, world.start.y_m)
    assert world.category_at(world.start.x_m, world.start.y_m) == "corridor"
    reach = world.reachable_free
    for room in world.rooms:
        cells = world.room_labels == room.id
        # a good share of each room is reachable: furniture never walls a room off
        assert (reach & cells).sum() >= 0.3 * cells.sum(), room


def test_same_seed_same_world_and_seeds_differ() -> None:
    a, b, c = generate_office(3), generate_office(3), generate_office(4)
    assert np.array_equal(a.walls, b.walls) and np.array_equal(a.room_labels, b.room_labels)
    assert a.furniture == b.furniture and a.doors == b.doors and a.start == b.start
    assert a.walls.shape != c.walls.shape or not np.array_equal(a.walls, c.walls)
    assert a.furniture != c.furniture


def test_start_yaw_is_finite_and_negative_seed_is_refused() -> None:
    assert math.isfinite(generate_office(1).start.yaw_rad)
    with pytest.raises(WorldSpecError, match="-3"):
        generate_office(-3)


@pytest.mark.parametrize("seed", (0, 7))
def test_narrow_form_has_narrow_small_rooms_and_stays_a_whole_building(seed: int) -> None:
    ordinary, narrow = generate_office(seed), generate_office(seed, narrow=True)
    assert narrow.name == f"office-narrow:{seed}" and ordinary.name == f"office:{seed}"
    assert sorted(r.category for r in narrow.rooms) == sorted(r.category for r in ordinary.rooms)

    def widths_m(world: World) -> list[float]:
        """Extent along the corridor (x) of every office, sorted (the last room of a row also
        takes the row's slack, so a few are wider)."""
        out = []
        for room in world.rooms:
            if room.category != "office":
                continue
            cols = np.nonzero((world.room_labels == room.id).any(axis=0))[0]
            out.append((cols.max() - cols.min() + 1) * CELL_M)
        return sorted(out)

    assert max(widths_m(ordinary)[:2]) >= 3.0  # the ordinary form's offices are 3.2-4.8 m
    small = [w for w in widths_m(narrow) if w <= 2.8 + 1e-9]
    assert len(small) >= 3 and min(small) >= 2.0 - 2 * CELL_M  # walls take a cell or two
    reach = narrow.reachable_free
    for room in narrow.rooms:
        cells = narrow.room_labels == room.id
        assert (reach & cells).sum() >= 0.3 * cells.sum(), room
    assert narrow.category_at(narrow.start.x_m, narrow.start.y_m) == "corridor"
