"""`semantic-explorer sim show|capture`: look at a simulated world and what the robot sees."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `sim` command group."""
    sim = subparsers.add_parser("sim", help="inspect the embedded simulator's worlds")
    sim_sub = sim.add_subparsers(dest="sim_command", required=True, metavar="SIM_COMMAND")
    show = sim_sub.add_parser("show", help="write world.png and world.json for a world")
    show.add_argument("--world", default="default", help="default | office:SEED | floorplan:PATH")
    show.add_argument("--out", required=True, help="output folder")
    show.set_defaults(func=_show)


def _show(args: argparse.Namespace) -> int:
    from mission.backends.sim.show import show_world

    show_world(args.world, args.out)
    return 0
