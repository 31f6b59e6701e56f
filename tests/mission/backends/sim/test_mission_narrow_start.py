"""A mission started in a corridor narrower than twice the camera's minimum range."""

from __future__ import annotations

from pathlib import Path

import pytest
from worlds3d import box_world

from mapping.geometry import Pose2D
from mission import app
from mission.app import SimMission, run_sim_mission
from mission.backends.sim.world import World


def _corridor() -> World:
    """A corridor 1.05 m wide and 10 m long, the robot 3 m from its west end: the walls beside
    it are nearer than the Xtion's 0.8 m, and its first sweep sees the west end."""
    return box_world(
        inner_x_m=10.0, inner_y_m=1.05, category="corridor", start=Pose2D(3.025, 0.525, 0.0)
    )


def test_started_in_a_narrow_corridor_the_robot_explores_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(app, "load_world", lambda spec, seed=0: _corridor())
    report = run_sim_mission(
        SimMission(world="narrow-corridor", max_sim_time_s=600.0), tmp_path, progress=None
    )
    log = (tmp_path / "mission.log").read_text()
    first = next(line for line in log.splitlines() if "Select frontier [" in line)
    assert "only along the trail" in first  # it left its start through the unseen zone
    assert report["places"] >= 3
    assert report["coverage"] >= 0.9
    assert report["collisions"] == 0
    assert report["termination_reason"] == "no_frontiers"
