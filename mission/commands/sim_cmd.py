"""`semantic-explorer sim show|capture`: look at a simulated world and what the robot sees."""

from __future__ import annotations

import argparse
import math


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `sim` command group."""
    sim = subparsers.add_parser("sim", help="inspect the embedded simulator's worlds")
    sim_sub = sim.add_subparsers(dest="sim_command", required=True, metavar="SIM_COMMAND")
    show = sim_sub.add_parser("show", help="write world.png and world.json for a world")
    show.add_argument(
        "--world",
        default="default",
        help="default | office:SEED | office-narrow:SEED | floorplan:PATH",
    )
    show.add_argument("--seed", type=int, default=0, help=SEED_HELP)
    show.add_argument("--out", required=True, help="output folder")
    show.set_defaults(func=_show)
    cap = sim_sub.add_parser("capture", help="write the 8 views of a panorama at one place")
    cap.add_argument(
        "--world",
        default="default",
        help="default | office:SEED | office-narrow:SEED | floorplan:PATH",
    )
    cap.add_argument("--seed", type=int, default=0, help=SEED_HELP)
    cap.add_argument("--x", type=float, help="position x [m] (default: the start pose)")
    cap.add_argument("--y", type=float, help="position y [m] (default: the start pose)")
    cap.add_argument("--yaw", type=float, help="yaw of the first view [rad] (default: start's)")
    cap.add_argument("--width", type=int, default=320, help="image width [px] (default 320)")
    cap.add_argument("--height", type=int, default=240, help="image height [px] (default 240)")
    cap.add_argument("--out", required=True, help="output folder")
    cap.set_defaults(func=_capture)


SEED_HELP = (
    "the world's seed, as run's --seed: a floor plan's furniture, room categories and start; "
    "a generated building's start (0: its own; default 0)"
)


def _show(args: argparse.Namespace) -> int:
    from mission.backends.sim.show import show_world

    show_world(args.world, args.out, args.seed)
    return 0


MIN_IMAGE_PX, MAX_IMAGE_PX = 16, 4096
"""The image sizes `sim capture` renders (an off-screen buffer larger than this fails)."""


def _capture(args: argparse.Namespace) -> int:
    from mission.backends.sim.render_gl import choose_gl_backend
    from mission.errors import UsageError

    choose_gl_backend()  # fail on an unusable MUJOCO_GL before building the world
    from mission.backends.sim.capture import capture_views
    from mission.backends.sim.errors import PositionError
    from mission.backends.sim.worldspec import load_world

    if (args.x is None) != (args.y is None):
        raise PositionError("give both --x and --y, or neither for the start pose")
    for flag, value in (("--x", args.x), ("--y", args.y), ("--yaw", args.yaw)):
        if value is not None and not math.isfinite(value):
            raise UsageError(f"{flag} {value} must be a finite number")
    for flag, value in (("--width", args.width), ("--height", args.height)):
        if not MIN_IMAGE_PX <= value <= MAX_IMAGE_PX:
            raise UsageError(f"{flag} {value} must be {MIN_IMAGE_PX}..{MAX_IMAGE_PX} px")
    world = load_world(args.world, args.seed)
    x = world.start.x_m if args.x is None else args.x
    y = world.start.y_m if args.y is None else args.y
    yaw = world.start.yaw_rad if args.yaw is None else args.yaw
    capture_views(world, x, y, yaw, args.out, width=args.width, height=args.height)
    return 0
