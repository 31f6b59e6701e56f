"""The base class of behaviours that use the robot: the ports arrive in `setup(robot=...)`,
so a tree can be built and rendered with no robot at all."""

from __future__ import annotations

from typing import Any

import py_trees

from behaviours.ports import RobotPorts


class RobotBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour that needs `self.robot`; `tree.setup(robot=RobotPorts(...))` provides it."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._robot: RobotPorts | None = None

    def setup(self, **kwargs: Any) -> None:
        robot = kwargs.get("robot")
        if not isinstance(robot, RobotPorts):
            raise TypeError(f"{self.name}: setup() needs robot=RobotPorts(...), got {robot!r}")
        self._robot = robot

    @property
    def robot(self) -> RobotPorts:
        """The robot's ports; a RuntimeError names the behaviour when setup() was skipped."""
        if self._robot is None:
            raise RuntimeError(f"behaviour {self.name!r} was ticked before setup(robot=...)")
        return self._robot
