"""Furniture per category: each room holds the pieces that tell its kind, and every category
shares the same wall detail (so none is told by it)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from mission.backends.sim.generator import generate_office
from mission.backends.sim.materials import FURNITURE_MATERIALS
from mission.backends.sim.rasterise import rasterise_primitives
from mission.backends.sim.world import ROBOT_HEIGHT_M, World
from mission.backends.sim.worldspec import load_world

SEEDS = (0, 1, 2, 3)

DEFINING: dict[str, list[set[str]]] = {
    # a room of the category holds every group of at least one of these sets
    "office": [{"desk", "chair", "filing_cabinet"}],
    "laboratory": [{"lab_bench", "fume_hood", "stool"}],
    "study_room": [{"table", "chair", "bookshelf"}],
    "seminar_room": [{"seat", "screen"}, {"seat", "whiteboard"}],
    "great_hall": [{"pillar", "reception_desk"}],
    "water_room": [
        {"toilet_stall", "washbasin", "tiles", "hand_dryer", "towel_dispenser"},
        {"kitchen_counter", "fridge", "water_dispenser", "table"},
    ],
    "corridor": [{"notice_board"}, {"door"}],
}
SHARED = {"skirting", "socket", "switch", "door_sign", "picture", "window", "ceiling_light"}


@pytest.fixture(scope="module")
def worlds() -> dict[int, World]:
    return {seed: generate_office(seed) for seed in SEEDS}


def _groups_by_room(world: World) -> dict[int, Counter[str]]:
    """Furniture groups counted per room id, by the cell under each primitive's centre."""
    out: dict[int, Counter[str]] = {r.id: Counter() for r in world.rooms}
    geo = world.geometry
    for prim in world.furniture:
        row, col = (int(v) for v in geo.world_to_cell(prim.center_m[0], prim.center_m[1]))
        if bool(geo.contains(row, col)) and world.room_labels[row, col] > 0:
            out[int(world.room_labels[row, col])][prim.group] += 1
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_every_room_holds_the_pieces_of_its_category(worlds: dict[int, World], seed: int) -> None:
    world = worlds[seed]
    groups = _groups_by_room(world)
    for room in world.rooms:
        have = set(groups[room.id])
        options = DEFINING[room.category]
        assert any(need <= have for need in options), (
            f"{world.name} room {room.id} ({room.category}) lacks "
            f"{min((need - have for need in options), key=len)}"
        )


def test_study_rooms_are_lined_with_shelves_and_offices_are_not(worlds: dict[int, World]) -> None:
    shelves: dict[str, list[float]] = {"study_room": [], "office": []}
    for world in worlds.values():
        groups = _groups_by_room(world)
        for room in world.rooms:
            if room.category in shelves:
                area = float((world.room_labels == room.id).sum()) * world.geometry.resolution_m**2
                shelves[room.category].append(groups[room.id]["bookshelf"] / area)
    assert min(shelves["study_room"]) > 2.0 * max(shelves["office"])


def test_wall_detail_is_shared_by_every_category(worlds: dict[int, World]) -> None:
    per_category: dict[str, set[str]] = {}
    for world in worlds.values():
        groups = _groups_by_room(world)
        for room in world.rooms:
            per_category.setdefault(room.category, set()).update(set(groups[room.id]) & SHARED)
    for category, have in per_category.items():
        assert {"skirting", "switch", "door_sign", "ceiling_light"} <= have, (category, have)
    # pictures and windows turn up in rooms of most categories, not of one alone
    for group in ("picture", "window", "socket"):
        assert sum(group in have for have in per_category.values()) >= 5, group


def test_every_material_is_in_the_palette_and_the_same_seed_repeats(
    worlds: dict[int, World],
) -> None:
    for world in worlds.values():
        assert {p.material for p in world.furniture} <= set(FURNITURE_MATERIALS)
    again = generate_office(SEEDS[1])
    assert again.furniture == worlds[SEEDS[1]].furniture


def test_wall_pieces_keep_doors_clear(worlds: dict[int, World]) -> None:
    """Nothing but the door's own frame stands in a door opening, and the robot reaches
    every door's centre."""
    for world in worlds.values():
        low = [p for p in world.furniture if p.bottom_m < ROBOT_HEIGHT_M and p.group != "door"]
        blocked = rasterise_primitives(low, world.geometry) & world.opening_mask
        assert not blocked.any(), f"{world.name}: furniture in {int(blocked.sum())} opening cells"
        for door in world.doors:
            row, col = world.geometry.world_to_cell(door.x_m, door.y_m)
            assert world.reachable_free[row, col], f"{world.name}: door at {door.x_m, door.y_m}"


@pytest.mark.parametrize(("plan", "seed"), [("Freiburg79_scan", 1501), ("lab_c_scan", 1500)])
def test_wall_detail_fits_short_wall_runs(shared_data: Path, plan: str, seed: int) -> None:
    """These seeds once drew an extinguisher position from an empty interval."""
    world = load_world(f"floorplan:{shared_data / 'floorplans' / plan}.png", seed)
    assert len(world.rooms) > 10 and len(world.furniture) > 100
