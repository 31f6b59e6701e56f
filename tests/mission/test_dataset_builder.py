"""`dataset build`: places of the right category, distinct, complete, read back by the
manifest reader, the same for any number of workers, resumable; bad input refused."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from _place_set import TINY_ARGS, tiny_place_set

from mission.cli import main
from mission.dataset_builder import (
    DOORWAY_PLACE_RADIUS_M,
    Building,
    DatasetBuildError,
    floorplans_in,
    load_building,
    plan_buildings,
    plan_places,
)
from perception.categories import CATEGORIES
from perception.classifier.dataset import load_manifest, read_rgb, read_scan


def test_tiny_set_reads_back_with_every_file_and_the_true_category() -> None:
    data = tiny_place_set()
    records = load_manifest(data)
    assert len(records) == 16
    assert sorted(r.category for r in records) == sorted(CATEGORIES * 2)
    worlds = {}
    lines = [json.loads(x) for x in (data / "manifest.jsonl").read_text().splitlines()]
    for record, raw in zip(records, lines, strict=True):
        spec = raw["world_spec"]
        if spec not in worlds:
            worlds[spec] = load_building(Building(spec, raw["world_seed"]))
        x, y, _ = record.pose
        assert worlds[spec].category_at(x, y) == record.category
        assert read_rgb(record.views[0]).shape == (120, 160, 3)
        depth = cv2.imread(str(data / raw["depths"][3]), cv2.IMREAD_UNCHANGED)
        assert depth is not None and depth.dtype == np.uint16 and depth.shape == (120, 160)
        pano = read_rgb(record.panorama)
        assert pano.shape[1] == raw["stitch"]["width_px"] > 900  # 360° at fx ≈ 144 px
        scan = read_scan(record.scan)
        assert scan.ranges.shape == (360,)
        assert np.isfinite(scan.ranges).any()
        assert len(raw["stitch"]["methods"]) == 8
    # every place is at least 1 m from the others of its building
    by_building: dict[str, list[tuple[float, float]]] = {}
    for r in records:
        by_building.setdefault(r.building, []).append(r.pose[:2])
    for poses in by_building.values():
        for i, a in enumerate(poses):
            for b in poses[i + 1 :]:
                assert math.dist(a, b) >= 1.0


def test_same_set_with_two_workers_and_after_resume(tmp_path: Path) -> None:
    data = tiny_place_set()
    out = tmp_path / "two"
    assert main(["dataset", "build", "--out", str(out), "--workers", "2", *TINY_ARGS]) == 0
    assert (out / "manifest.jsonl").read_bytes() == (data / "manifest.jsonl").read_bytes()
    for name in ("view_5.png", "depth_1.png", "panorama.png", "scan.npz"):
        a = (data / "places" / "office_0001" / name).read_bytes()
        assert (out / "places" / "office_0001" / name).read_bytes() == a
    # an interrupted build: one place and its line gone, a cut line at the end
    shutil.rmtree(out / "places" / "doorway_0000")
    lines = (out / "manifest.jsonl").read_text().splitlines()
    kept = [line for line in lines if '"doorway_0000"' not in line]
    (out / "manifest.jsonl").write_text("\n".join(kept) + '\n{"place_id": "cut')
    (out / "places" / "office_0001" / "view_4.png").unlink()  # its line is there, a view not
    # and written before --narrow-buildings existed
    identity = json.loads((out / "build.json").read_text())
    assert identity.pop("narrow_buildings") == 0
    (out / "build.json").write_text(json.dumps(identity))
    assert main(["dataset", "build", "--out", str(out), "--resume", *TINY_ARGS]) == 0
    assert (out / "manifest.jsonl").read_bytes() == (data / "manifest.jsonl").read_bytes()
    assert len(load_manifest(out)) == 16  # every file of every place there again
    a = (data / "places" / "office_0001" / "view_4.png").read_bytes()
    assert (out / "places" / "office_0001" / "view_4.png").read_bytes() == a


def test_plan_spreads_places_and_refuses_impossible_counts() -> None:
    buildings = plan_buildings(5, 2, ())
    assert [b.spec for b in buildings] == ["office:5000", "office:5001"]
    worlds = [load_building(b) for b in buildings]
    jobs = plan_places(buildings, worlds, 3, np.random.default_rng(0))
    assert len({j.place_id for j in jobs}) == 24
    for c in CATEGORIES:
        assert len({j.building for j in jobs if j.category == c}) == 2  # spread over both
    with pytest.raises(DatasetBuildError, match="hold only"):
        plan_places(buildings, worlds, 100_000, np.random.default_rng(0))


def test_plan_seeds_draw_each_plan_several_times_without_overlap() -> None:
    plans = (Path("a.png"), Path("b.png"))
    once = plan_buildings(2, 1, plans)
    assert [b.seed for b in once] == [0, 2500, 2501]
    thrice = plan_buildings(2, 1, plans, plan_seeds=3)
    assert [(Path(b.spec.split(":", 1)[1]).name, b.seed) for b in thrice[1:]] == [
        ("a.png", 2500), ("a.png", 2501), ("a.png", 2502),
        ("b.png", 2503), ("b.png", 2504), ("b.png", 2505),
    ]  # fmt: skip
    assert {b.seed for b in plan_buildings(3, 0, plans, 250)}.isdisjoint(
        {b.seed for b in plan_buildings(2, 0, plans, 250)}
    )
    for bad in (0, 251):
        with pytest.raises(DatasetBuildError, match=f"--plan-seeds {bad} "):
            plan_buildings(2, 1, plans, plan_seeds=bad)


def test_narrow_buildings_follow_the_ordinary_ones_with_their_own_seeds() -> None:
    buildings = plan_buildings(4, 2, (Path("a.png"),), n_narrow=3)
    assert [b.spec for b in buildings[:5]] == [
        "office:4000", "office:4001",
        "office-narrow:4002", "office-narrow:4003", "office-narrow:4004",
    ]  # fmt: skip
    assert buildings[5].seed == 4500
    assert [b.spec for b in plan_buildings(1, 0, (), n_narrow=1)] == ["office-narrow:1000"]
    for bad in (-1, 498):
        with pytest.raises(DatasetBuildError, match=f"--narrow-buildings {bad} "):
            plan_buildings(4, 2, (), n_narrow=bad)


def test_doorway_places_stand_in_a_door() -> None:
    """A doorway place is within DOORWAY_PLACE_RADIUS_M of a door's centre (plus the half-cell
    jitter), not anywhere in the world's 1 m doorway zone."""
    buildings = plan_buildings(6, 2, ())
    worlds = [load_building(b) for b in buildings]
    jobs = plan_places(buildings, worlds, 6, np.random.default_rng(1))
    doorway = [j for j in jobs if j.category == "doorway"]
    assert len(doorway) == 6
    for job in doorway:
        world = worlds[buildings.index(job.building)]
        nearest = min(math.hypot(d.x_m - job.x_m, d.y_m - job.y_m) for d in world.doors)
        assert nearest <= DOORWAY_PLACE_RADIUS_M + world.geometry.resolution_m, (job, nearest)
    # the other categories keep clear of the zone, as before
    for job in jobs:
        if job.category != "doorway":
            world = worlds[buildings.index(job.building)]
            assert world.category_at(job.x_m, job.y_m) == job.category


def test_floorplan_selection(shared_data: Path) -> None:
    plans = floorplans_in(shared_data / "floorplans")
    assert plans and all(not p.stem.endswith(("_gt_segmentation", "_furnitures")) for p in plans)
    one = floorplans_in(f"{plans[0]},{plans[1]}")
    assert one == plans[:2]
    assert floorplans_in("none") == ()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--per-category", "0"], "--per-category 0 must be > 0"),
        (["--per-category", "1", "--floorplans", "/nonexistent/plans"], "no such folder"),
        (["--per-category", "1", "--workers", "0"], "--workers 0 must be > 0"),
        (["--per-category", "1", "--narrow-buildings", "-1"], "--narrow-buildings -1 must be"),
    ],
)
def test_bad_arguments_give_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    rc = main(["dataset", "build", "--out", str(tmp_path / "d"), "--buildings", "1", *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and len(err) == 1, err  # no progress bar before the work starts
    assert message in err[0] and err[0].startswith("semantic-explorer: error:")


@pytest.mark.parametrize("text", ["[1, 2]", "{not json"])
def test_a_broken_build_file_is_one_line_on_resume(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str
) -> None:
    (tmp_path / "build.json").write_text(text)
    rc = main(["dataset", "build", "--out", str(tmp_path), "--per-category", "1", "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and err[-1].startswith("semantic-explorer: error: --resume: "), err
    assert "build.json" in err[-1]
    assert (tmp_path / "build.json").read_text() == text


def test_existing_folder_is_not_overwritten_silently(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    rc = main(["dataset", "build", "--out", str(tmp_path), "--per-category", "1"])
    assert rc != 0
    assert "--overwrite" in capsys.readouterr().err
    assert (tmp_path / "keep.txt").read_text() == "mine"
    # nor replaced by --overwrite when it holds no data set (a mission, say)
    rc = main(["dataset", "build", "--out", str(tmp_path), "--per-category", "1", "--overwrite"])
    assert rc != 0 and "holds no data set" in capsys.readouterr().err
    assert (tmp_path / "keep.txt").read_text() == "mine"
