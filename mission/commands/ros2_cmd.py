"""`semantic-explorer ros2 run --params FILE`: the mission tree on a ROS 2 robot (rclpy)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mission.backends.ros2.ports import NodeParams
    from trees.exploration import TreeParams

EXIT_NO_ROS = 2


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `ros2` command with its `run` subcommand."""
    ros2 = subparsers.add_parser("ros2", help="run the mission on a ROS 2 robot")
    sub = ros2.add_subparsers(dest="ros2_command", required=True, metavar="SUBCOMMAND")
    run = sub.add_parser("run", help="start the node (needs a sourced ROS 2 Humble or Jazzy)")
    run.add_argument(
        "--params",
        default=None,
        help="the node's params YAML (default: mission/backends/ros2/params.yaml)",
    )
    run.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mission.backends.ros2.ports import load_params
    from mission.errors import UsageError

    default = Path(__file__).resolve().parents[1] / "backends" / "ros2" / "params.yaml"
    params = load_params(args.params or default)  # all checked before ROS 2 is needed
    tree_params = node_tree_params(params)
    if params.model and not Path(params.model).is_file():
        raise UsageError(f"params model {params.model!r} does not exist")
    if Path(params.out_dir).exists() and not Path(params.out_dir).is_dir():
        raise UsageError(f"params out_dir {params.out_dir!r} is a file, not a folder")
    from mission.backends.ros2.node import ros2_missing, run_node

    missing = ros2_missing()
    if missing is not None:
        print(f"semantic-explorer: ros2: {missing}", file=sys.stderr)
        return EXIT_NO_ROS
    return run_node(params, tree_params)


def node_tree_params(params: NodeParams) -> TreeParams:
    """The tree's parameters of the node: its `mission_config` file's, or the defaults;
    ConfigError naming the file, key and value for a bad one."""
    from mission.config import load_config
    from trees.exploration import TreeParams

    if not params.mission_config:
        return TreeParams()
    return load_config(params.mission_config).params
