"""Launch the semantic explorer on a ROS 2 robot: `ros2 launch launch/semantic_explorer.launch.py
params:=/path/to/params.yaml`. Runs `semantic-explorer ros2 run --params FILE` as a process
(the package is a Python project, not an ament package). Not run here: no ROS 2 installed."""

from __future__ import annotations

from pathlib import Path

from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

from launch import LaunchDescription  # type: ignore[attr-defined]  # ROS 2's, not this folder

DEFAULT_PARAMS = Path(__file__).resolve().parents[1] / "mission/backends/ros2/params.yaml"


def generate_launch_description() -> LaunchDescription:
    """One argument, `params` (the node's params YAML), and the node's process."""
    return LaunchDescription(
        [
            DeclareLaunchArgument("params", default_value=str(DEFAULT_PARAMS)),
            ExecuteProcess(
                cmd=["semantic-explorer", "ros2", "run", "--params", LaunchConfiguration("params")],
                output="screen",
            ),
        ]
    )
