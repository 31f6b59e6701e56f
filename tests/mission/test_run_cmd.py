"""`semantic-explorer run`: a short mission writes every output, a small building is explored
and named to the end; bad input is one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from mission.backends.sim.worldspec import load_world
from mission.cli import main
from mission.config import load_config
from perception.categories import CATEGORIES


def test_a_short_mission_writes_its_outputs(tmp_path: Path) -> None:
    out = tmp_path / "run"
    config = tmp_path / "mission.yaml"
    config.write_text(
        "mission: {world: 'office:3', max_sim_time_s: 600}\nfollower: {lookahead_m: 0.5}\n"
    )
    args = ["run", "--config", str(config), "--max-sim-time", "40", "--out", str(out)]
    assert main(args) == 0
    effective = load_config(out / "config.yaml")
    assert effective.world == "office:3" and effective.max_sim_time_s == 40.0
    assert effective.params.follower.lookahead_m == 0.5
    report = json.loads((out / "report.json").read_text())
    for key in (
        "coverage",
        "semantic_accuracy",
        "path_length_m",
        "sim_time_s",
        "wall_time_s",
        "cpu_time_s",
        "places",
        "t90_s",
        "collisions",
        "termination_reason",
        "median_stage_s",
    ):
        assert key in report
    assert report["termination_reason"] == "time_limit" and report["sim_time_s"] >= 40.0
    assert report["places"] >= 1 and 0.0 < report["coverage"] < 1.0
    assert report["collisions"] == 0
    assert 0.0 < report["cpu_time_s"] < 10.0 * report["wall_time_s"]
    home = report["distance_to_start_m"]
    assert isinstance(home, float) and home >= 0.0
    assert (
        f"mission ended: time_limit, {home:.2f} m from the start"
        in (out / "mission.log").read_text()
    )
    for name in (
        "semantic_map.png",
        "semantic_map.json",
        "map.yaml",
        "map.pgm",
        "tree.dot",
        "mission.log",
        "config.yaml",
    ):
        assert (out / name).is_file(), name
    place = out / "places" / "000"
    assert (place / "panorama.png").is_file() and (place / "view_7.png").is_file()
    assert json.loads((place / "place.json").read_text())["label"]
    assert "tree after place 0" in (out / "mission.log").read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--world", "mars:1"], "mars:1"),
        (["--model", "/nonexistent/model.safetensors"], "/nonexistent/model.safetensors"),
        (["--max-sim-time", "-5"], "--max-sim-time -5"),
    ],
)
def test_bad_input_is_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mission.cli", "run", "--out", str(tmp_path / "o"), *args],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode != 0
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], done.stderr


def test_a_bad_config_value_is_one_line(tmp_path: Path) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text("mission:\n  seed: 2\nexploration:\n  costmap: {robot_radius_m: big}\n")
    done = subprocess.run(
        [sys.executable, "-m", "mission.cli", "run", "--config", str(config), "--seed", "1"],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert done.returncode != 0
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert "bad.yaml" in lines[0] and "exploration.costmap.robot_radius_m 'big'" in lines[0]
    assert not (tmp_path / "out").exists()


def _place_poses(out: Path) -> list[dict[str, float]]:
    return [
        json.loads((p / "place.json").read_text())["pose"]
        for p in sorted((out / "places").iterdir())
    ]


def test_resume_after_an_interrupt_ends_with_the_same_places(tmp_path: Path) -> None:
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert main(["run", "--world", "office:3", "--max-sim-time", "70", "--out", str(whole)]) == 0
    # Stopped early (as by Ctrl-C): everything up to the last finished place is on disk.
    assert main(["run", "--world", "office:3", "--max-sim-time", "35", "--out", str(cut)]) == 0
    before = _place_poses(cut)
    assert main(["run", "--resume", str(cut), "--max-sim-time", "70"]) == 0
    after = _place_poses(cut)
    assert len(after) > len(before) >= 1
    assert after == _place_poses(whole)
    report = json.loads((cut / "report.json").read_text())
    assert report["places"] == len(after) and report["sim_time_s"] >= 70.0
    assert "resumed after place" in (cut / "mission.log").read_text()


def _small_plan(folder: Path) -> Path:
    """A 12 m x 2 m corridor and three 3.6 m x 4 m rooms off it behind 1 m doors, as a floor
    plan (0.05 m/px) with its ground truth (the door lines grey)."""
    plan = np.zeros((160, 260), np.uint8)
    plan[110:150, 10:250] = 255
    for c0 in (10, 94, 178):
        plan[28:108, c0 : c0 + 72] = 255
        plan[108:110, c0 + 26 : c0 + 46] = 255
    truth = plan.copy()
    for c0 in (10, 94, 178):
        truth[108:110, c0 + 26 : c0 + 46] = 128
    cv2.imwrite(str(folder / "small.png"), plan)
    cv2.imwrite(str(folder / "small_gt_segmentation.png"), truth)
    return folder / "small.png"


def test_a_small_building_is_explored_and_named_to_the_end(tmp_path: Path) -> None:
    # The whole mission, shipped classifier included, in about 10 s on 2 cores.
    spec = f"floorplan:{_small_plan(tmp_path)}"
    out = tmp_path / "run"
    assert main(["run", "--world", spec, "--max-sim-time", "1200", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["termination_reason"] == "no_frontiers"
    assert report["coverage"] >= 0.95 and report["collisions"] == 0
    assert report["semantic_accuracy"] >= 0.85
    assert report["distance_to_start_m"] <= 0.2
    places = sorted((out / "places").iterdir())
    assert len(places) == report["places"] >= 4
    assert all(json.loads((p / "place.json").read_text())["label"] in CATEGORIES for p in places)
    truth = {room.category for room in load_world(spec, 0).rooms}
    named = {room["label"] for room in json.loads((out / "semantic_map.json").read_text())["rooms"]}
    assert len(truth) == 4 and len(truth & named) >= 3, (truth, named)


def test_resume_of_a_folder_without_a_mission_is_one_line(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mission.cli", "run", "--resume", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode != 0 and "no config.yaml there" in done.stderr
    assert len([line for line in done.stderr.splitlines() if line.strip()]) == 1


def test_an_existing_mission_is_never_mixed_with_a_new_one_nor_changed_by_a_refusal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--world", "office:3", "--max-sim-time", "25", "--out", str(out)]) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"\x00garbage" * 10)
    refused = {
        "holds a mission: --resume": ["--world", "office:5"],  # no --overwrite
        "office seed -1": ["--world", "office:-1", "--overwrite"],  # a bad world
        "does not exist": ["--model", str(tmp_path / "none.safetensors"), "--overwrite"],
        "not a readable safetensors": ["--model", str(corrupt), "--overwrite"],  # loaded first
    }
    for expected, flags in refused.items():
        assert main(["run", "--max-sim-time", "10", "--out", str(out), *flags]) == 1
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert len(err) == 1 and expected in err[0], err
        after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
        assert after == before  # config.yaml, places, state: all as they were
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    (tmp_path / "other" / "config.yaml").write_text("mine: too\n")  # a config, not a run's
    assert main(["run", "--out", str(tmp_path / "other"), "--overwrite"]) == 1
    assert "holds no mission" in capsys.readouterr().err
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"
    # --overwrite replaces the whole mission: none of the old places stay beside the new
    assert main(["run", "--world", "office:5", "--max-sim-time", "12", "--out", str(out),
                 "--overwrite"]) == 0  # fmt: skip
    report = json.loads((out / "report.json").read_text())
    assert report["places"] == len(list((out / "places").iterdir()))
    assert "office:5" in (out / "config.yaml").read_text()


def test_a_mission_that_ends_in_error_says_why_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from perception.classifier.classifier import PlaceClassifier

    def broken(self: object, *_: object, **__: object) -> None:
        raise RuntimeError("the classifier broke")

    # Both ways of classifying a place (its views early, on a background thread, or all at
    # once) go through log_probabilities.
    monkeypatch.setattr(PlaceClassifier, "log_probabilities", broken)
    out = tmp_path / "run"
    assert main(["run", "--world", "office:3", "--max-sim-time", "30", "--out", str(out)]) == 1
    # the live progress line (t= …, rewritten with \r) comes first; then the one error line
    err = [e for e in capsys.readouterr().err.splitlines() if e.strip() and "t=" not in e]
    assert len(err) == 1 and "the mission stopped" in err[0] and "classifier broke" in err[0]
    assert json.loads((out / "report.json").read_text())["termination_reason"] == "error"


@pytest.mark.parametrize("damage", ["empty", "truncated", "other world", "counts", "overwrite"])
def test_resume_of_a_damaged_or_mismatched_mission_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: str
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--world", "office:3", "--max-sim-time", "15", "--out", str(out)]) == 0
    state = out / "state.npz"
    flags: list[str] = []
    if damage == "empty":
        state.write_bytes(b"")
        expected = "state.npz is unreadable"
    elif damage == "truncated":
        state.write_bytes(state.read_bytes()[:500])
        expected = "state.npz is unreadable"
    elif damage == "counts":  # more places than there are on disk
        with np.load(state) as d:
            saved = {k: d[k] for k in d.files}
        saved["places"] = np.array(999)
        np.savez(state, **saved)
        expected = "counts 999 places, but places/998 is missing"
    elif damage == "overwrite":
        flags, expected = ["--overwrite"], "drop --overwrite"
    else:
        flags, expected = ["--world", "office:5"], "--world office:5: --resume continues"
    kept = sorted(p.name for p in (out / "places").iterdir())
    capsys.readouterr()
    assert main(["run", "--resume", str(out), *flags]) != 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and expected in err[0], err
    assert sorted(p.name for p in (out / "places").iterdir()) == kept  # nothing lost


@pytest.mark.slow
def test_the_default_world_is_explored_to_its_targets(tmp_path: Path) -> None:
    # The targets on the default building (about 2 minutes on 2 cores).
    out = tmp_path / "run"
    assert main(["run", "--world", "default", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["termination_reason"] == "no_frontiers"
    assert report["coverage"] >= 0.95 and report["semantic_accuracy"] >= 0.90
    assert report["collisions"] == 0
    assert report["distance_to_start_m"] <= 0.2  # back home (the follower's tolerance 0.15 m)
    assert report["places"] == len(list((out / "places").iterdir()))
    errors = report["semantic_errors"]  # the largest confusions, largest first
    assert errors and [e["cells"] for e in errors] == sorted(
        (e["cells"] for e in errors), reverse=True
    )
    assert all(e["truth"] != e["painted"] and e["cells"] > 0 for e in errors)
    assert sum(e["fraction"] for e in errors) <= 1.0 - report["semantic_accuracy"] + 1e-9


def test_an_out_folder_under_a_file_is_named_in_words(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "afile").write_text("not a folder")
    out = tmp_path / "afile" / "run"
    assert main(["run", "--world", "office:1", "--max-sim-time", "5", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"semantic-explorer: error: {str(out)!r}: a part of this path is a file, not a folder"
    ]
