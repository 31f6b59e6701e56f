"""`semantic-explorer segment`: outputs, scores, and one-line errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from mission.cli import main


def _plan(tmp_path: Path) -> tuple[Path, Path]:
    img = np.zeros((100, 180), np.uint8)
    img[10:90, 10:90] = 255
    img[10:90, 92:172] = 255
    img[41:59, 90:92] = 255
    gt = img.copy()
    gt[41:59, 90:92] = 0  # the door closed, as in the shared ground truth
    cv2.imwrite(str(tmp_path / "plan.png"), cv2.cvtColor(img, cv2.COLOR_GRAY2BGRA))
    cv2.imwrite(str(tmp_path / "gt.png"), gt)
    return tmp_path / "plan.png", tmp_path / "gt.png"


def test_segment_writes_rooms_and_score(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan, gt = _plan(tmp_path)
    out = tmp_path / "out"
    assert main(["segment", str(plan), "--out", str(out), "--truth", str(gt)]) == 0
    rooms = json.loads((out / "rooms.json").read_text())
    assert len(rooms["rooms"]) == 2
    assert rooms["rooms"][0]["bbox_m"][0] == pytest.approx(0.5)
    score = json.loads((out / "score.json").read_text())
    for key in ("precision_micro", "recall_micro", "precision_macro", "recall_macro"):
        assert score[key] > 0.97
    assert "precision_macro" in capsys.readouterr().out
    assert cv2.imread(str(out / "rooms.png")).shape == (100, 180, 3)


def test_segment_shared_plan(tmp_path: Path, shared_data: Path) -> None:
    d = shared_data / "floorplans"
    out = tmp_path / "o"
    args = ["segment", str(d / "Freiburg52_scan.png"), "--out", str(out)]
    assert main([*args, "--truth", str(d / "Freiburg52_scan_gt_segmentation.png")]) == 0
    assert json.loads((out / "score.json").read_text())["precision_macro"] >= 0.85


def test_bad_inputs_give_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan, _ = _plan(tmp_path)
    other = tmp_path / "small.png"
    cv2.imwrite(str(other), np.zeros((10, 10), np.uint8))
    wide = tmp_path / "deep.png"
    cv2.imwrite(str(wide), np.zeros((10, 10), np.uint16))
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    broken = tmp_path / "map.yaml"
    broken.write_text("image: [unclosed\n")
    cases = [
        (["segment", str(plan), "--out", str(tmp_path / "a"), "--truth", str(other)], "10x10"),
        (["segment", str(wide), "--out", str(tmp_path / "b")], "uint16"),
        (["segment", str(broken), "--out", str(tmp_path / "c")], "map.yaml"),
        (["segment", str(tmp_path / "none.png"), "--out", str(tmp_path / "d")], "none.png"),
        (["segment", str(empty), "--out", str(tmp_path / "e")], "empty.png: an empty file"),
        (["segment", str(other), "--out", str(tmp_path / "f")], "small.png: no free space"),
    ]
    for argv, needle in cases:
        assert main(argv) == 1
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and needle in err, err
    assert not (tmp_path / "f").exists()
