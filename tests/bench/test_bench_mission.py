"""bench.mission's seed list and path ratio over seeds, on stand-in reports (no mission runs)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest

import bench.mission
from bench.mission import _ratio_line, _run, _seeds

W = "floorplan:/plans/F79.png"


def _runs(paths: dict[tuple[int, str], float | None]) -> dict:  # type: ignore[type-arg]
    return {(W, seed, s): {"path_to_95_m": p} for (seed, s), p in paths.items()}


def test_seeds_parse_and_refuse_bad_lists() -> None:
    assert _seeds("0,3,7") == [0, 3, 7]
    for bad in ("0,x", "1,-2", "2,2"):
        with pytest.raises(argparse.ArgumentTypeError, match=repr(bad)):
            _seeds(bad)


def test_ratio_is_of_means_over_the_seeds_every_strategy_completed() -> None:
    runs = _runs(
        {
            (0, "utility"): 90.0, (0, "nearest"): 100.0, (0, "explore_lite"): 120.0,
            (1, "utility"): 110.0, (1, "nearest"): 140.0, (1, "explore_lite"): 100.0,
            (2, "utility"): 50.0, (2, "nearest"): None, (2, "explore_lite"): 80.0,
        }
    )  # fmt: skip
    # seed 0 alone: nearest is the better peer
    assert _ratio_line(runs, W, [0]).endswith("(nearest) 100.0 m = 0.90")
    # seeds 0, 1: means utility 100, nearest 120, explore_lite 110 → explore_lite, 0.91
    assert _ratio_line(runs, W, [0, 1]).endswith("(explore_lite) 110.0 m = 0.91")
    # seed 2 is left out of the means (nearest missed 95 %), and the line says so
    line = _ratio_line(runs, W, [0, 1, 2])
    assert "= 0.91 (seeds [0, 1]: the others missed 95 %)" in line


def test_no_ratio_without_a_peer_or_without_95_percent() -> None:
    assert "not both run" in _ratio_line(_runs({(0, "utility"): 90.0}), W, [0])
    assert "not both run" in _ratio_line(_runs({(0, "nearest"): 90.0}), W, [0])
    runs = _runs({(0, "utility"): None, (0, "nearest"): 90.0})
    assert "not every strategy reached 95 %" in _ratio_line(runs, W, [0])


def test_a_rerun_replaces_the_earlier_mission_of_its_world_seed_and_strategy(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The second run of one (world, seed, strategy) finds no place of the first: a stand-in
    mission writes 3 places, then 1, through the bench's own folder handling."""
    import mission.app

    def fake_mission(mission: Any, out: Path, progress: Any, on_start: Any) -> dict:  # type: ignore[type-arg]
        on_start()
        for k in range(places):
            (out / "places" / f"{k:03d}").mkdir(parents=True)
        return {"places": places}

    monkeypatch.setattr(mission.app, "run_sim_mission", fake_mission)
    run = ("default", 1, "utility")
    folder = tmp_path / "default" / "seed_1" / "utility"
    for places in (3, 1):
        _run(run, 60.0, tmp_path)
        assert sorted(p.name for p in (folder / "places").iterdir()) == [
            f"{k:03d}" for k in range(places)
        ]
        assert "seed: 1" in (folder / "config.yaml").read_text()


def test_a_folder_that_holds_no_mission_is_refused_before_any_mission(tmp_path: Path) -> None:
    stray = tmp_path / "default" / "seed_0" / "utility"
    stray.mkdir(parents=True)
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(SystemExit, match="holds no mission"):
        bench.mission.main(
            ["--worlds", "default", "--strategies", "utility", "--out", str(tmp_path)]
        )
    assert (stray / "notes.txt").read_text() == "mine"


def test_two_runs_that_would_share_a_folder_are_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="would share"):
        bench.mission.main(
            ["--worlds", "default,default", "--strategies", "utility", "--out", str(tmp_path)]
        )
    assert not any(tmp_path.iterdir())
