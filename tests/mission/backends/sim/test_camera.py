"""The simulated Xtion: metric depth, field of view, range cut-off, noise, determinism."""

from __future__ import annotations

import ctypes.util
import math
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from worlds3d import box_world, two_room_world

from mapping.geometry import Pose2D
from mission.backends.sim.camera import DepthNoise, RgbdCamera, load_model
from mission.backends.sim.errors import RenderError
from mission.backends.sim.scene import build_scene
from mission.backends.sim.world import Primitive, World

ROOT = Path(__file__).resolve().parents[4]
# A box room (inner floor x ∈ [0, 6], y ∈ [0, 4]) with one crate whose left edge (+y side,
# seen from the camera) is at y = 2.5 and front face at x = 5.
CRATE = Primitive("box", (5.3, 2.2, 0.6), (0.3, 0.3, 0.6), 0.0, "wood_dark", "crate")


@pytest.fixture(scope="module")
def world() -> World:
    return box_world(furniture=(CRATE,), seed=3)


@pytest.fixture(scope="module")
def camera(world: World) -> Iterator[RgbdCamera]:
    cam = RgbdCamera(load_model(build_scene(world)))
    yield cam
    cam.close()


def test_a_wall_at_known_distance_reads_within_1_cm(camera: RgbdCamera) -> None:
    # Looking +y from y = 1.5: the wall face at y = 4 is 2.5 m away, flat across the image.
    camera.set_pose(Pose2D(1.5, 1.5, math.pi / 2))
    depth = camera.render().depth_m
    h, w = depth.shape
    centre = depth[h // 2 - 1 : h // 2 + 1, w // 2 - 1 : w // 2 + 1]
    assert np.all(np.abs(centre - 2.5) < 0.01)
    # Depth is along the optical axis, so a wall facing the camera reads the same everywhere.
    row = depth[h // 2, :]
    assert np.all(np.abs(row - 2.5) < 0.01)


def test_depth_follows_the_distance_as_the_robot_moves(camera: RgbdCamera) -> None:
    for x in (1.0, 2.0, 3.5):
        camera.set_pose(Pose2D(x, 2.0, math.pi))  # facing the wall at x = 0
        depth = camera.render().depth_m
        assert abs(float(depth[119, 160]) - x) < 0.01


def test_intrinsics_match_the_field_of_view_and_the_rendering(camera: RgbdCamera) -> None:
    k = camera.intrinsics
    assert (k.width, k.height) == (320, 240)
    assert k.hfov_deg == pytest.approx(58.0)
    assert k.vfov_deg == pytest.approx(45.0, abs=0.3)
    # The crate's left edge (y = 2.5) seen from (2, 2) facing +x lies 0.5 m left of the axis
    # at 3 m: it must appear at column cx − fx·0.5/3.
    camera.set_pose(Pose2D(2.0, 2.0, 0.0))
    depth = camera.render().depth_m
    row = depth[k.height // 2 + 10]
    on_crate = np.abs(row - 3.0) < 0.02
    first_col = int(np.argmax(on_crate))
    assert abs(first_col - (k.cx - k.fx * 0.5 / 3.0)) <= 1.0


def test_depth_outside_the_reliable_range_reads_zero(camera: RgbdCamera) -> None:
    camera.set_pose(Pose2D(0.5, 2.0, math.pi))  # wall 0.5 m away: too close
    assert np.all(camera.render().depth_m == 0.0)
    camera.set_pose(Pose2D(0.4, 1.0, 0.0))  # far wall 5.6 m away: too far
    depth = camera.render().depth_m
    assert depth[119, 160] == 0.0
    assert np.all((depth == 0.0) | ((depth >= 0.8) & (depth <= 3.5)))


def test_rgb_is_a_lit_textured_image(camera: RgbdCamera) -> None:
    camera.set_pose(Pose2D(2.0, 2.0, 0.0))
    frame = camera.render(stamp_s=12.5)
    assert frame.rgb.dtype == np.uint8 and frame.rgb.shape == (240, 320, 3)
    assert frame.stamp_s == 12.5
    assert 40 < frame.rgb.mean() < 230 and frame.rgb.std() > 5
    assert frame.mount.z_m == pytest.approx(0.5)


def test_the_same_seed_gives_identical_images(world: World, camera: RgbdCamera) -> None:
    pose = Pose2D(2.0, 1.2, 0.4)
    camera.set_pose(pose)
    first = camera.render()
    with RgbdCamera(load_model(build_scene(box_world(furniture=(CRATE,), seed=3)))) as other:
        other.set_pose(pose)
        second = other.render()
    assert np.array_equal(first.rgb, second.rgb)
    assert np.array_equal(first.depth_m, second.depth_m)


def test_depth_noise_grows_with_range_and_repeats_with_the_seed(world: World) -> None:
    model = load_model(build_scene(world))
    noise = DepthNoise()
    frames = []
    for _ in range(2):
        with RgbdCamera(model, depth_noise=noise, rng=np.random.default_rng(7)) as cam:
            cam.set_pose(Pose2D(1.5, 1.0, math.pi / 2))  # wall at 3.0 m
            far = cam.render().depth_m[100:140, 100:220]
            cam.set_pose(Pose2D(1.5, 3.0, math.pi / 2))  # wall at 1.0 m
            near = cam.render().depth_m[100:140, 100:220]
            frames.append(far)
    assert np.array_equal(frames[0], frames[1])
    assert float(np.std(far)) == pytest.approx(float(noise.sigma_m(np.array(3.0))), rel=0.2)
    assert float(np.std(near)) < float(np.std(far)) / 3.0


def test_depth_noise_without_a_generator_is_refused(world: World) -> None:
    with pytest.raises(RenderError, match="Generator"):
        RgbdCamera(load_model(build_scene(world)), depth_noise=DepthNoise())


def test_640_by_480_is_available_and_larger_is_refused() -> None:
    model = load_model(build_scene(two_room_world()))
    with RgbdCamera(model, width=640, height=480) as cam:
        cam.set_pose(Pose2D(1.0, 1.0, 0.0))
        frame = cam.render()
    assert frame.rgb.shape == (480, 640, 3) and frame.depth_m.shape == (480, 640)
    assert frame.intrinsics.hfov_deg == pytest.approx(58.0)
    with pytest.raises(RenderError, match="1280x960"):
        RgbdCamera(model, width=1280, height=960)


def test_a_renderer_refuses_another_thread(camera: RgbdCamera) -> None:
    errors: list[BaseException] = []

    def render() -> None:
        try:
            camera.render()
        except RenderError as err:
            errors.append(err)

    thread = threading.Thread(target=render)
    thread.start()
    thread.join()
    assert len(errors) == 1 and "thread" in str(errors[0])


def test_an_unusable_mujoco_gl_is_named() -> None:
    code = "from mission.backends.sim.render_gl import import_mujoco; import_mujoco()"
    env = {**os.environ, "MUJOCO_GL": "bogus"}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode != 0
    assert "RenderError" in done.stderr and "'bogus'" in done.stderr


def _env_without_gl_choice() -> dict[str, str]:
    """This process's environment minus MUJOCO_GL and the PYOPENGL_PLATFORM that importing
    mujoco here has set."""
    return {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}


def test_an_unset_mujoco_gl_picks_a_backend_that_starts() -> None:
    code = (
        "import os\n"
        "from mission.backends.sim.render_gl import choose_gl_backend, import_mujoco\n"
        "backend = choose_gl_backend(); mujoco = import_mujoco()\n"
        "ctx = mujoco.GLContext(8, 8); ctx.make_current(); ctx.free()\n"
        "print(backend, os.environ['MUJOCO_GL'])\n"
    )
    env = _env_without_gl_choice()
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    backend, env_value = done.stdout.split()
    assert backend in ("egl", "osmesa") and env_value == backend


@pytest.mark.parametrize(("given", "expected"), [(None, "0"), ("3", "3")])
def test_mesa_rasterises_in_the_drawing_thread_unless_told_otherwise(
    given: str | None, expected: str
) -> None:
    code = (
        "import os\n"
        "from mission.backends.sim.render_gl import choose_gl_backend\n"
        "choose_gl_backend(); print(os.environ['LP_NUM_THREADS'])\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"}
    if given is not None:
        env["LP_NUM_THREADS"] = given
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == expected


@pytest.mark.skipif(
    ctypes.util.find_library("OSMesa") is None, reason="OSMesa (libosmesa6) is not installed"
)
def test_osmesa_takes_over_when_egl_cannot_start() -> None:
    code = (
        "from mission.backends.sim.render_gl import choose_gl_backend\nprint(choose_gl_backend())\n"
    )
    env = _env_without_gl_choice()
    env["MUJOCO_EGL_DEVICE_ID"] = "999"  # no such EGL device: EGL cannot start
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "osmesa"


def test_depth_frames_see_through_glass_and_leave_the_views_lit() -> None:
    # A glass pane 1 m ahead, the wall 3 m ahead: the lit render writes no depth for the
    # transparent pane, and the flat depth-only pass must read the same.
    pane = Primitive("box", (4.0, 2.0, 0.6), (0.01, 0.8, 0.5), 0.0, "glass", "pane")
    world = box_world(furniture=(pane,), seed=3)
    with RgbdCamera(load_model(build_scene(world)), cull=False) as cam:
        cam.set_pose(Pose2D(3.0, 2.0, 0.0))
        before = cam.render()
        depth = cam.render_depth().depth_m
        after = cam.render()
    np.testing.assert_array_equal(depth, before.depth_m)
    h, w = depth.shape
    assert depth[h // 2, w // 2] == pytest.approx(3.0, abs=0.02)
    np.testing.assert_array_equal(after.rgb, before.rgb)  # the views stay lit and textured
    assert len(np.unique(before.rgb.reshape(-1, 3), axis=0)) > 50


def test_culled_frames_equal_the_full_render() -> None:
    # The default building: geoms out of view are left out of every frame, and shelves,
    # tables and wall decor above 0.55 m and rooms beyond the range out of depth frames; the
    # views must not change at all, and a depth frame nowhere below 0.55 m.
    from mission.backends.sim.worldspec import load_world
    from perception.virtual_laser import VirtualLaser

    world = load_world("default")
    model = load_model(build_scene(world))
    rng = np.random.default_rng(5)
    free = np.argwhere(world.reachable_free)
    with RgbdCamera(model, exact_below_m=0.55) as culled:
        culled.set_pose(world.start)
        assert culled.render_depth().exact_below_m == 0.55
        # A views camera made after a depth frame, on the same model, leaves out only what is
        # out of view: compared with one on a model of its own that draws every geom.
        alone_model = load_model(build_scene(world))
        with RgbdCamera(model) as full, RgbdCamera(alone_model, cull=False) as alone:
            laser = VirtualLaser(full.intrinsics, full.mount)
            for r, c in free[rng.choice(len(free), 12, replace=False)]:
                x, y = world.geometry.cell_to_world(int(r), int(c))
                pose = Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
                for cam in (full, culled, alone):
                    cam.set_pose(pose)
                depth = culled.render_depth().depth_m
                frame = full.render()
                reference = alone.render()
                np.testing.assert_array_equal(frame.depth_m, reference.depth_m)
                np.testing.assert_array_equal(frame.rgb, reference.rgb)
                z = laser.points_base(reference.depth_m)[:, 2].reshape(depth.shape)
                low = (reference.depth_m > 0) & (z <= 0.55)
                np.testing.assert_array_equal(depth[low], reference.depth_m[low])
                # What changed was above 0.55 m, or out of range, in both renders.
                changed = depth != reference.depth_m
                z_now = laser.points_base(depth)[:, 2].reshape(depth.shape)
                assert np.all((z[changed] > 0.55) | (reference.depth_m[changed] == 0))
                assert np.all((z_now[changed] > 0.55) | (depth[changed] == 0))


def test_the_coarse_floor_grid_draws_the_views_and_depth_of_a_fine_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The floor plane is drawn as quads FLOOR_GRID_M apart (far fewer than at 0.1 m, which
    # software GL pays for); under directional lights the pictures must stay the same.
    from mission.backends.sim import scene
    from mission.backends.sim.worldspec import load_world

    world = load_world("default")
    coarse = load_model(build_scene(world))
    plane = int(np.flatnonzero(coarse.geom_type == 0)[0])  # mjGEOM_PLANE
    assert coarse.geom_size[plane, 2] == pytest.approx(scene.FLOOR_GRID_M) == 1.0
    monkeypatch.setattr(scene, "FLOOR_GRID_M", 0.1)
    fine = load_model(build_scene(world))
    assert fine.geom_size[plane, 2] == pytest.approx(0.1)
    rng = np.random.default_rng(8)
    free = np.argwhere(world.reachable_free)
    with RgbdCamera(coarse) as a, RgbdCamera(fine) as b:
        for r, c in free[rng.choice(len(free), 10, replace=False)]:
            x, y = world.geometry.cell_to_world(int(r), int(c))
            pose = Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
            a.set_pose(pose)
            b.set_pose(pose)
            fa, fb = a.render(), b.render()
            diff = np.abs(fa.rgb.astype(np.int16) - fb.rgb.astype(np.int16))
            assert diff.max() <= 2 and np.mean(diff.max(axis=2) > 0) < 1e-3
            np.testing.assert_allclose(fa.depth_m, fb.depth_m, atol=1e-5)
            np.testing.assert_allclose(
                a.render_depth().depth_m, b.render_depth().depth_m, atol=1e-5
            )
