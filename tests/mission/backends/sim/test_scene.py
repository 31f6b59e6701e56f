"""The 3D scene: wall boxes cover exactly the wall cells, textures, materials, determinism."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from worlds3d import box_world, two_room_world

from mission.backends.sim.camera import load_model
from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.render_gl import import_mujoco
from mission.backends.sim.scene import (
    CAMERA_NAME,
    TEXTURE_PX,
    WALL_SEGMENT_M,
    build_scene,
    cube_faces,
    fovy_deg,
    merge_rectangles,
    texture_image,
    wall_segments,
)
from mission.backends.sim.world import Primitive


def _paint(shape: tuple[int, int], rects: list[tuple[int, int, int, int]]) -> np.ndarray:
    count = np.zeros(shape, dtype=np.int32)
    for r0, c0, r1, c1 in rects:
        count[r0:r1, c0:c1] += 1
    return count


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_merged_rectangles_cover_the_mask_exactly_once(mask: np.ndarray) -> None:
    rects = merge_rectangles(mask)
    count = _paint(mask.shape, rects)
    assert np.array_equal(count, mask.astype(np.int32))
    assert all(r1 > r0 and c1 > c0 for r0, c0, r1, c1 in rects)


def test_walls_of_a_box_room_become_four_boxes_cut_into_segments() -> None:
    world = box_world()
    scene = build_scene(world)
    assert scene.n_wall_boxes == 4
    wall_geoms = re.findall(r'<geom type="box"[^>]*material="wall_\d"', scene.xml)
    assert len(wall_geoms) == scene.n_wall_segments
    # two 6.3 m and two 4 m walls, in pieces of about WALL_SEGMENT_M
    assert scene.n_wall_segments == 2 * round(6.3 / WALL_SEGMENT_M) + 2 * round(
        4.3 / WALL_SEGMENT_M
    )


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 90), st.integers(1, 90), st.floats(1.0, 40.0))
def test_wall_segments_tile_a_rectangle_exactly(height: int, width: int, length: float) -> None:
    rect = (2, 3, 2 + height, 3 + width)
    segments = wall_segments([rect], length)
    count = _paint((height + 5, width + 6), segments)
    expected = np.zeros_like(count)
    expected[2 : 2 + height, 3 : 3 + width] = 1
    assert np.array_equal(count, expected)
    for r0, c0, r1, c1 in segments:  # cut across the longer side only, into ~length pieces
        if width >= height:
            assert (r0, r1) == (2, 2 + height) and c1 - c0 <= 1.5 * length + 1
        else:
            assert (c0, c1) == (3, 3 + width) and r1 - r0 <= 1.5 * length + 1


@pytest.mark.parametrize("kind", ["plaster", "masonry", "veneer"])
def test_wall_textures_carry_corners_everywhere(kind: str) -> None:
    """A feature matcher finds corners on every part of a wall texture at 320x240 scale."""
    import cv2

    img = texture_image(
        kind, (0.85, 0.84, 0.8), np.random.default_rng(3), size_px=192, face_m=(1.5, 2.8)
    )
    assert img.shape == (192, 192, 3)
    mean = img.reshape(-1, 3).mean(axis=0) / 255.0
    assert np.allclose(mean, (0.85, 0.84, 0.8), atol=0.08)
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    fast = cv2.FastFeatureDetector.create(threshold=8)
    points = np.array([k.pt for k in fast.detect(grey)])
    assert len(points) > 0
    cells = {(int(x) // 48, int(y) // 48) for x, y in points}
    assert len(cells) == 16  # corners in every quarter-by-quarter cell of the image


def test_door_opening_is_left_open() -> None:
    world = two_room_world()
    door = world.doors[0]
    rects = merge_rectangles(world.walls)
    row, col = world.geometry.world_to_cell(door.x_m, door.y_m)
    assert _paint(world.geometry.shape, rects)[row, col] == 0
    # The separating wall is split into a piece below and a piece above the door.
    assert build_scene(world).n_wall_boxes == 6


def test_scene_compiles_with_camera_ceilings_and_furniture() -> None:
    world = two_room_world()
    scene = build_scene(world)
    model = load_model(scene)
    mujoco = import_mujoco()
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME) >= 0
    assert model.vis.global_.offwidth >= 640 and model.vis.global_.offheight >= 480
    # The laboratory's ceiling (3.5 m) is higher than the office's (2.8 m).
    ceilings = re.findall(r'pos="[^"]* [^"]* ([0-9.]+)" size="[^"]*" material="ceiling"', scene.xml)
    assert {round(float(z), 3) for z in ceilings} == {2.825, 3.525}
    assert len(re.findall(r'material="m_', scene.xml)) == len(world.furniture)
    assert 'castshadow="true"' not in scene.xml


def _floor_boxes(xml: str) -> list[tuple[str, str, str]]:
    """(pos, size, material) of every room floor box of a scene's MJCF."""
    return re.findall(
        r'<geom type="box" pos="([^"]*)" size="([^"]*)" material="(floor_\d+)"/>', xml
    )


def test_every_room_gets_a_floor_finish_of_its_own_drawn_whatever_its_category() -> None:
    world = two_room_world()
    scene = build_scene(world)
    boxes = _floor_boxes(scene.xml)
    geo = world.geometry
    covered = np.zeros(geo.shape, dtype=np.int32)
    finish: dict[int, set[str]] = {}
    for pos, size, mat in boxes:
        x, y, z = (float(v) for v in pos.split())
        hx, hy, hz = (float(v) for v in size.split())
        assert z - hz >= 0.0 and z + hz <= 0.01  # far below the laser band's 3 cm
        r0, c0 = geo.world_to_cell(x - hx + 1e-6, y - hy + 1e-6)
        r1, c1 = geo.world_to_cell(x + hx - 1e-6, y + hy - 1e-6)
        covered[r0 : r1 + 1, c0 : c1 + 1] += 1
        finish.setdefault(int(world.room_labels[r0, c0]), set()).add(mat)
    rooms = world.room_labels > 0
    assert (covered[rooms] == 1).all() and (covered[~rooms] == 0).all()
    assert set(finish) == {r.id for r in world.rooms}
    assert all(len(m) == 1 for m in finish.values())  # one finish per room
    # across seeds, each category meets several finishes
    seen: dict[str, set[str]] = {}
    for seed in range(8):
        w = two_room_world(seed=seed)
        xml = build_scene(w).xml
        for room in w.rooms:
            rows, cols = np.nonzero(w.room_labels == room.id)
            x, y = (float(v) for v in w.geometry.cell_to_world(rows[0], cols[0]))
            for pos, size, mat in _floor_boxes(xml):
                px, py, _ = (float(v) for v in pos.split())
                hx, hy, _ = (float(v) for v in size.split())
                if abs(px - x) <= hx and abs(py - y) <= hy:
                    seen.setdefault(room.category, set()).add(mat)
    assert all(len(m) >= 3 for m in seen.values()), seen


def test_the_same_seed_gives_the_same_scene_and_another_seed_other_textures() -> None:
    a, b = build_scene(two_room_world(seed=4)), build_scene(two_room_world(seed=4))
    assert a.xml == b.xml and a.assets == b.assets
    c = build_scene(two_room_world(seed=5))
    assert c.assets["tex_m_books.png"] != a.assets["tex_m_books.png"]


def test_unknown_furniture_material_is_named() -> None:
    bad = Primitive("box", (1.0, 1.0, 0.5), (0.2, 0.2, 0.5), 0.0, "unobtainium", "crate")
    with pytest.raises(WorldSpecError, match="unobtainium"):
        build_scene(box_world(furniture=(bad,)))


@pytest.mark.parametrize(
    "kind",
    [
        None,
        "noise",
        "grain",
        "planks",
        "checker",
        "stripes",
        "books",
        "screen",
        "tiles",
        "poster",
        "mirror",
        "fins",
        "sign",
        "window",
    ],
)
def test_every_texture_kind_is_an_image_around_its_colour(kind: str | None) -> None:
    img = texture_image(kind, (0.5, 0.4, 0.3), np.random.default_rng(1))
    assert img.shape == (TEXTURE_PX, TEXTURE_PX, 3) and img.dtype == np.uint8
    if kind in (None, "noise", "grain", "planks", "checker", "tiles"):
        mean = img.reshape(-1, 3).mean(axis=0) / 255.0
        assert np.allclose(mean, (0.5, 0.4, 0.3), atol=0.12)


def test_unknown_texture_kind_is_named() -> None:
    with pytest.raises(WorldSpecError, match="plaid"):
        texture_image("plaid", (0.5, 0.5, 0.5), np.random.default_rng(0))


def test_cube_faces_hold_six_copies_of_the_image() -> None:
    img = texture_image("books", (0.5, 0.3, 0.2), np.random.default_rng(0))
    grid = cube_faces(img)
    n = TEXTURE_PX
    assert grid.shape == (3 * n, 4 * n, 3)
    front = grid[n : 2 * n, n : 2 * n]  # "F" (+z) keeps the image as it is
    assert np.array_equal(front, img)
    right = grid[n : 2 * n, 2 * n : 3 * n]  # "R" (+x) is pre-rotated
    assert np.array_equal(np.rot90(right, -1), img)


def test_fovy_gives_58_degrees_horizontally() -> None:
    fovy = fovy_deg(320, 240)
    hfov = np.degrees(2 * np.arctan(np.tan(np.radians(fovy) / 2) * 320 / 240))
    assert hfov == pytest.approx(58.0)
    assert fovy == pytest.approx(45.0, abs=0.3)
