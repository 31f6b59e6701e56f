"""World specs: default, office:SEED, office-narrow:SEED, floorplan:PATH, and unknown specs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.generator import DEFAULT_SEED
from mission.backends.sim.worldspec import load_world
from mission.cli import main


def test_default_is_the_fixed_seed() -> None:
    world = load_world("default")
    assert world.name == "default" and world.seed == DEFAULT_SEED
    assert np.array_equal(world.walls, load_world(f"office:{DEFAULT_SEED}").walls)


def test_office_and_floorplan_specs(shared_data: Path) -> None:
    assert load_world("office:4").seed == 4
    narrow = load_world("office-narrow:4")
    assert narrow.name == "office-narrow:4" and narrow.seed == 4
    assert narrow.walls.shape != load_world("office:4").walls.shape
    plan = shared_data / "floorplans" / "Freiburg52_scan.png"
    world = load_world(f"floorplan:{plan}", seed=2)
    assert world.name == "floorplan:Freiburg52_scan" and world.seed == 2


def test_a_generated_buildings_seed_draws_only_its_start() -> None:
    own = load_world("office:4")
    assert load_world("office:4", seed=0).start == own.start
    starts = {own.start}
    for seed in (1, 2, 3):
        world = load_world("office:4", seed=seed)
        assert np.array_equal(world.walls, own.walls) and world.rooms == own.rooms
        assert world.category_at(world.start.x_m, world.start.y_m) == "corridor"
        world.check_position(world.start.x_m, world.start.y_m)  # raises off free floor
        assert load_world("office:4", seed=seed).start == world.start  # drawn, not random
        starts.add(world.start)
    assert len(starts) == 4
    assert load_world("default", seed=1).start != load_world("default").start


def test_a_negative_world_seed_is_refused() -> None:
    with pytest.raises(WorldSpecError, match="world seed -1 must be >= 0"):
        load_world("default", seed=-1)


@pytest.mark.parametrize("spec", ["castle", "office:x", "floorplan:", "office", "office-narrow:x2"])
def test_unknown_specs_are_refused_naming_them(spec: str) -> None:
    with pytest.raises(WorldSpecError) as err:
        load_world(spec)
    assert spec.split(":")[-1] in str(err.value) and "\n" not in str(err.value)


def test_cli_prints_one_line_and_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        ["sim", "show", "--world", "floorplan:/nonexistent/plan.png", "--out", str(tmp_path)]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and "/nonexistent/plan.png" in err[0]
