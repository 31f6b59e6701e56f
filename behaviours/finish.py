"""Ending the mission: clear a handled failure, mark the end and hand the results over."""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.robot_behaviour import RecordingBehaviour


class ClearFailure(py_trees.behaviour.Behaviour):
    """After recovery: reset EXPLORE_FAILURE to "" (writes it). SUCCESS."""

    def __init__(self, name: str = "Clear failure") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_FAILURE, access=Access.WRITE)

    def update(self) -> Status:
        self.bb.set(keys.EXPLORE_FAILURE, "")
        self.feedback_message = "recovered"
        return Status.SUCCESS


class FinishMission(RecordingBehaviour):
    """Set MISSION_TERMINATION from EXPLORE_EXHAUSTED (the reason no frontier is left) and
    give the Recorder from setup() the final blackboard. Reads EXPLORE_EXHAUSTED; writes
    MISSION_TERMINATION. SUCCESS."""

    def __init__(self, name: str = "Save outputs") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.EXPLORE_EXHAUSTED, access=Access.READ)
        self.bb.register_key(key=keys.MISSION_TERMINATION, access=Access.WRITE)

    def update(self) -> Status:
        reason = self.bb.get(keys.EXPLORE_EXHAUSTED) or "no_frontiers"
        self.bb.set(keys.MISSION_TERMINATION, reason)
        self.recorder.mission_finished(dict(py_trees.blackboard.Blackboard.storage))
        self.feedback_message = f"mission finished: {reason}"
        return Status.SUCCESS


class IsFirstPlace(py_trees.behaviour.Behaviour):
    """Condition "First place?": SUCCESS while no place has been recorded (PLACE_COUNT 0 or
    absent), else FAILURE — the robot classifies its start place first. Reads PLACE_COUNT."""

    def __init__(self, name: str = "First place?") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.PLACE_COUNT, access=Access.READ)

    def update(self) -> Status:
        count = self.bb.get(keys.PLACE_COUNT) if self.bb.exists(keys.PLACE_COUNT) else 0
        self.feedback_message = f"{count} places so far"
        return Status.SUCCESS if count == 0 else Status.FAILURE
