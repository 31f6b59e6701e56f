"""The 8-view capture: files, metadata, 13° overlap between neighbours, bad positions, CLI."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from worlds3d import two_room_world

from mapping.geometry import wrap_angle
from mission.backends.sim.capture import N_VIEWS, Capture, capture_views, view_yaws
from mission.backends.sim.errors import PositionError

ROOT = Path(__file__).resolve().parents[4]
POSITION = (2.0, 1.8)


@pytest.fixture(scope="module")
def captured(tmp_path_factory: pytest.TempPathFactory) -> tuple[Capture, Path]:
    out = tmp_path_factory.mktemp("capture")
    return capture_views(two_room_world(), *POSITION, 0.3, out), out


def test_files_and_metadata_are_written(captured: tuple[Capture, Path]) -> None:
    capture, out = captured
    doc = json.loads((out / "capture.json").read_text())
    k = capture.frames[0].intrinsics
    assert doc["intrinsics"] == {
        "fx": k.fx,
        "fy": k.fy,
        "cx": k.cx,
        "cy": k.cy,
        "width": 320,
        "height": 240,
    }
    assert doc["category"] == "office"
    assert doc["camera_height_m"] == pytest.approx(0.5)
    assert doc["position"] == {"x": POSITION[0], "y": POSITION[1]}
    assert [v["yaw_rad"] for v in doc["views"]] == pytest.approx(list(capture.yaws_rad))
    for i in range(N_VIEWS):
        rgb = cv2.imread(str(out / f"view_{i}.png"), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(out / f"depth_{i}.png"), cv2.IMREAD_UNCHANGED)
        assert rgb is not None and depth is not None
        assert rgb.shape == (240, 320, 3)
        assert np.array_equal(rgb[..., ::-1], capture.frames[i].rgb)
        assert depth.dtype == np.uint16
        expected = np.round(capture.frames[i].depth_m.astype(np.float64) * 1000.0)
        assert np.array_equal(depth, expected.astype(np.uint16))
        assert ((depth == 0) | ((depth >= 800) & (depth <= 3500))).all()


def test_views_are_45_degrees_apart_turning_counter_clockwise(
    captured: tuple[Capture, Path],
) -> None:
    capture, _ = captured
    assert np.diff(capture.yaws_rad) == pytest.approx([math.pi / 4] * (N_VIEWS - 1))
    assert capture.yaws_rad[0] == pytest.approx(0.3)
    assert view_yaws(0.0)[2] == pytest.approx(math.pi / 2)
    assert len(capture.frames) == N_VIEWS


def _rotation_homography(capture: Capture, turn_rad: float) -> np.ndarray:
    """Pixel map from a view into the view taken after the base turned by `turn_rad`."""
    frame = capture.frames[0]
    k = frame.intrinsics.matrix()
    r_bo = frame.mount.rotation_base_from_optical()
    c, s = math.cos(-turn_rad), math.sin(-turn_rad)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return k @ r_bo.T @ rz @ r_bo @ np.linalg.inv(k)


def test_neighbouring_views_overlap_by_13_degrees(captured: tuple[Capture, Path]) -> None:
    capture, _ = captured
    k = capture.frames[0].intrinsics
    step_deg = math.degrees(capture.yaws_rad[1] - capture.yaws_rad[0])
    overlap_deg = k.hfov_deg - step_deg
    assert overlap_deg == pytest.approx(13.0)
    size = (k.width, k.height)
    h_true = _rotation_homography(capture, math.radians(step_deg))
    # View i's left edge strip lands on the right strip of view i + 1 (turned 45° left),
    # 13° wide.
    mask = cv2.warpPerspective(np.ones((k.height, k.width), np.uint8), h_true, size)
    strip_px = k.cx + 0.5 - k.fx * math.tan(math.radians(k.hfov_deg / 2 - overlap_deg))
    assert abs(int(mask[k.height // 2].sum()) - strip_px) <= 2
    assert mask[:, : k.width // 2].sum() == 0
    inner = cv2.erode(mask, np.ones((5, 5), np.uint8)).astype(bool)
    h_wrong = _rotation_homography(capture, math.radians(step_deg - 4.0))
    errors_true: list[float] = []
    errors_wrong: list[float] = []
    for i in range(N_VIEWS):
        a = cv2.cvtColor(capture.frames[i].rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
        b = cv2.cvtColor(capture.frames[(i + 1) % N_VIEWS].rgb, cv2.COLOR_RGB2GRAY)
        for h, errors in ((h_true, errors_true), (h_wrong, errors_wrong)):
            warped = cv2.warpPerspective(a, h, size)
            errors.append(float(np.abs(warped - b)[inner].mean()))
    assert max(errors_true) < 3.0
    assert np.mean(errors_true) < 0.5 * np.mean(errors_wrong)


def test_a_position_inside_a_wall_is_refused(tmp_path: Path) -> None:
    world = two_room_world()
    with pytest.raises(PositionError, match=r"\(4.07, 0.50\)"):
        capture_views(world, 4.07, 0.5, 0.0, tmp_path)
    assert not (tmp_path / "capture.json").exists()


def test_cli_names_an_unusable_mujoco_gl(tmp_path: Path) -> None:
    env = {**os.environ, "MUJOCO_GL": "nonsense"}
    done = subprocess.run(
        [sys.executable, "-m", "mission.cli", "sim", "capture", "--out", str(tmp_path)],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "'nonsense'" in lines[0]


def test_cli_captures_at_the_start_pose_of_a_generated_world(tmp_path: Path) -> None:
    from mission.backends.sim.worldspec import load_world
    from mission.cli import main

    assert main(["sim", "capture", "--world", "office:1", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "capture.json").read_text())
    world = load_world("office:1")
    assert doc["position"] == {"x": world.start.x_m, "y": world.start.y_m}
    assert doc["category"] == world.category_at(world.start.x_m, world.start.y_m)
    assert doc["views"][0]["yaw_rad"] == pytest.approx(wrap_angle(world.start.yaw_rad))
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(
        [f"view_{i}.png" for i in range(N_VIEWS)] + [f"depth_{i}.png" for i in range(N_VIEWS)]
    )


def test_cli_wants_both_coordinates(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mission.cli import main

    assert main(["sim", "capture", "--x", "1.0", "--out", str(tmp_path)]) != 0
    assert "--x and --y" in capsys.readouterr().err


def test_cli_refuses_an_image_size_it_cannot_render(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mission.cli import main

    assert main(["sim", "capture", "--width", "100000", "--out", str(tmp_path)]) != 0
    assert "--width 100000 must be 16..4096 px" in capsys.readouterr().err


@pytest.mark.parametrize(("flag", "args"), [("--x", ["--x", "nan", "--y", "1"]),
                                             ("--yaw", ["--yaw", "inf"])])  # fmt: skip
def test_cli_refuses_a_pose_that_is_no_number(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flag: str, args: list[str]
) -> None:
    from mission.cli import main

    assert main(["sim", "capture", *args, "--out", str(tmp_path / "c")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{flag} " in err[0] and "must be a finite number" in err[0]
    assert not (tmp_path / "c").exists()


def test_cli_capture_takes_the_worlds_seed(tmp_path: Path) -> None:
    from mission.backends.sim.worldspec import load_world
    from mission.cli import main

    assert (
        main(["sim", "capture", "--world", "office:1", "--seed", "2", "--out", str(tmp_path)]) == 0
    )
    doc = json.loads((tmp_path / "capture.json").read_text())
    start = load_world("office:1", seed=2).start
    assert (
        doc["position"]
        == {"x": start.x_m, "y": start.y_m}
        != {"x": load_world("office:1").start.x_m, "y": load_world("office:1").start.y_m}
    )
