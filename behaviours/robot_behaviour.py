"""Base classes of behaviours that need middleware — the robot's ports, the recorder — which
arrive in `setup(robot=..., recorder=...)`, so a tree can be built and rendered without them."""

from __future__ import annotations

from typing import Any

import py_trees

from behaviours.ports import Recorder, RobotPorts


def needs(kwargs: dict[str, Any], key: str, kind: type, owner: str) -> Any:
    """`kwargs[key]` when it is a `kind` (a class or a runtime-checkable Protocol); a TypeError
    naming the behaviour and the value else."""
    value = kwargs.get(key)
    if not isinstance(value, kind):
        raise TypeError(f"{owner}: setup() needs {key}=..., got {value!r}")
    return value


class RobotBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour that needs `self.robot`; `tree.setup(robot=RobotPorts(...))` provides it."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._robot: RobotPorts | None = None

    def setup(self, **kwargs: Any) -> None:
        self._robot = needs(kwargs, "robot", RobotPorts, self.name)

    @property
    def robot(self) -> RobotPorts:
        """The robot's ports; a RuntimeError names the behaviour when setup() was skipped."""
        if self._robot is None:
            raise RuntimeError(f"behaviour {self.name!r} was ticked before setup(robot=...)")
        return self._robot


class RecordingBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour that hands results to `self.recorder`, given as `setup(recorder=...)`."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._recorder: Recorder | None = None

    def setup(self, **kwargs: Any) -> None:
        self._recorder = needs(kwargs, "recorder", Recorder, self.name)

    @property
    def recorder(self) -> Recorder:
        """The recorder; a RuntimeError names the behaviour when setup() was skipped."""
        if self._recorder is None:
            raise RuntimeError(f"behaviour {self.name!r} was ticked before setup(recorder=...)")
        return self._recorder
