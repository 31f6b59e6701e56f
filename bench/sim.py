"""Simulator figures: ms per RGB-D frame (ours, one render pass, against mujoco.Renderer's two
passes side by side), ms per 160×120 sensing depth frame (ours, culled, against
mujoco.Renderer's depth pass), the sensing frame with Mesa's rasteriser in the drawing thread
(LP_NUM_THREADS=0, our default) against Mesa's own default of one thread per core (each in a
child process: Mesa reads the variable once), seconds per 8-view sweep, seconds to build the
default world, peak memory.

    python -m bench.sim [--world default] [--frames 40]

Targets on 2 cores: a sweep ≤ 0.4 s at 320×240, the default world built in ≤ 5 s, ≤ 1 GB.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import time
from typing import Any

import numpy as np

from mapping.geometry import Pose2D
from mission.backends.sim.backend import SimBackend
from mission.backends.sim.camera import RgbdCamera, load_model
from mission.backends.sim.capture import sweep
from mission.backends.sim.render_gl import RASTERISER_THREADS, choose_gl_backend, import_mujoco
from mission.backends.sim.scene import CAMERA_NAME, ROBOT_BODY, build_scene
from mission.backends.sim.world import World
from mission.backends.sim.worldspec import load_world


def _poses(world: World, n: int, rng: np.random.Generator) -> list[Pose2D]:
    """`n` reachable poses spread over the building, random headings."""
    rows, cols = np.nonzero(world.reachable_free)
    pick = rng.choice(rows.size, size=n, replace=rows.size < n)
    xy = world.geometry.cell_to_world(rows[pick], cols[pick])
    return [Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi))) for x, y in xy]


def _ours_ms(model: Any, poses: list[Pose2D], width: int, height: int) -> float:
    with RgbdCamera(model, width=width, height=height) as cam:
        cam.set_pose(poses[0])
        cam.render()  # warm-up: texture upload, first-frame costs
        start = time.perf_counter()
        for pose in poses:
            cam.set_pose(pose)
            cam.render()
        return (time.perf_counter() - start) / len(poses) * 1e3


def _ours_depth_ms(model: Any, poses: list[Pose2D], width: int, height: int) -> float:
    """The sensing frame: depth only, exact below the robot's 0.55 m, culled."""
    with RgbdCamera(model, width=width, height=height, exact_below_m=0.55) as cam:
        cam.set_pose(poses[0])
        cam.render_depth()
        start = time.perf_counter()
        for pose in poses:
            cam.set_pose(pose)
            cam.render_depth()
        return (time.perf_counter() - start) / len(poses) * 1e3


def _peer_ms(
    model: Any, poses: list[Pose2D], width: int, height: int, colour: bool = True
) -> float:
    """mujoco.Renderer as documented: one RGB render (unless not `colour`) and one depth
    render per frame."""
    mujoco = import_mujoco()
    data = mujoco.MjData(model)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_BODY)
    mocap = int(model.body_mocapid[body])
    renderer = mujoco.Renderer(model, height=height, width=width, max_geom=model.ngeom + 100)
    try:
        total = 0.0
        for k, pose in enumerate([poses[0], *poses]):
            data.mocap_pos[mocap] = (pose.x_m, pose.y_m, 0.0)
            half = pose.yaw_rad / 2.0
            data.mocap_quat[mocap] = (math.cos(half), 0.0, 0.0, math.sin(half))
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            start = time.perf_counter()
            renderer.update_scene(data, camera=CAMERA_NAME)
            if colour:
                renderer.render()
            renderer.enable_depth_rendering()
            renderer.render()
            renderer.disable_depth_rendering()
            if k > 0:  # the first frame is the warm-up
                total += time.perf_counter() - start
        return total / len(poses) * 1e3
    finally:
        renderer.close()


def _child_depth_ms(world: str, frames: int, rasteriser_threads: int) -> float:
    """ms per sensing depth frame in a child process with LP_NUM_THREADS set."""
    env = {**os.environ, RASTERISER_THREADS: str(rasteriser_threads)}
    args = ["--world", world, "--frames", str(frames), "--sensing-only"]
    done = subprocess.run(
        [sys.executable, "-m", "bench.sim", *args],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return float(done.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="default", help="world spec (default: default)")
    parser.add_argument("--frames", type=int, default=40, help="frames per figure")
    parser.add_argument("--sweeps", type=int, default=5, help="8-view sweeps to time")
    parser.add_argument(
        "--sensing-only", action="store_true", help="print only ms per sensing depth frame"
    )
    args = parser.parse_args()
    backend_name = choose_gl_backend()
    rng = np.random.default_rng(0)

    start = time.perf_counter()
    world = load_world(args.world)
    _ = world.reachable_free, world.category_map  # the lazily derived ground truth too
    build_world_s = time.perf_counter() - start
    start = time.perf_counter()
    model = load_model(build_scene(world))
    build_scene_s = time.perf_counter() - start
    poses = _poses(world, args.frames, rng)
    if args.sensing_only:
        print(f"{_ours_depth_ms(model, poses, 160, 120):.3f}")
        return

    print(f"# Simulator ({args.world}, MUJOCO_GL={backend_name}, {model.ngeom} geoms)\n")
    print("| figure | ours | mujoco.Renderer (peer) | peer / ours |")
    print("|---|---|---|---|")
    for width, height in ((320, 240), (640, 480)):
        ours = _ours_ms(model, poses, width, height)
        peer = _peer_ms(model, poses, width, height)
        print(
            f"| ms per RGB-D frame {width}×{height} | {ours:.1f} | {peer:.1f} | {peer / ours:.2f} |"
        )

    ours = _ours_depth_ms(model, poses, 160, 120)
    peer = _peer_ms(model, poses, 160, 120, colour=False)
    print(f"| ms per sensing depth frame 160×120 | {ours:.1f} | {peer:.1f} | {peer / ours:.2f} |")
    cores = os.cpu_count() or 1
    one = _child_depth_ms(args.world, args.frames, 0)
    per_core = _child_depth_ms(args.world, args.frames, cores)
    print(
        f"| ms per sensing depth frame, LP_NUM_THREADS=0 (peer: {cores}, Mesa's default) "
        f"| {one:.2f} | {per_core:.2f} | {per_core / one:.2f} |"
    )

    with SimBackend(world) as sim:
        sweep(sim, poses[0].x_m, poses[0].y_m, 0.0)  # warm-up (starts the renderer)
        start = time.perf_counter()
        for pose in poses[1 : args.sweeps + 1]:
            sweep(sim, pose.x_m, pose.y_m, pose.yaw_rad)
        sweep_s = (time.perf_counter() - start) / args.sweeps
    print(f"| s per 8-view sweep 320×240 (target ≤ 0.4) | {sweep_s:.3f} | | |")
    print(f"| s to build the world and its ground truth (target ≤ 5) | {build_world_s:.2f} | | |")
    print(f"| s to build and compile its 3D scene | {build_scene_s:.2f} | | |")
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"| peak memory MiB (target ≤ 1024) | {peak_mib:.0f} | | |")


if __name__ == "__main__":
    main()
