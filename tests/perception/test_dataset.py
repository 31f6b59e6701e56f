"""Reading a place data set and refusing broken ones with the line and file named."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.classifier.dataset import load_manifest, read_rgb, read_scan
from perception.errors import ClassifierError


def _write_place(root: Path, place_id: str, category: str) -> dict[str, object]:
    folder = root / "places" / place_id
    folder.mkdir(parents=True)
    views = []
    for i in range(8):
        cv2.imwrite(str(folder / f"view_{i}.png"), np.full((24, 32, 3), 40 + i, np.uint8))
        views.append(f"places/{place_id}/view_{i}.png")
    cv2.imwrite(str(folder / "panorama.png"), np.full((24, 200, 3), 90, np.uint8))
    np.savez(
        folder / "scan.npz",
        ranges=np.full(360, 2.0, np.float32),
        angle_min=-np.pi,
        angle_increment=2 * np.pi / 360,
        range_max=3.5,
    )
    return {
        "place_id": place_id,
        "category": category,
        "building": "office:1",
        "room": 3,
        "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5},
        "views": views,
        "panorama": f"places/{place_id}/panorama.png",
        "scan": f"places/{place_id}/scan.npz",
    }


def _dataset(tmp_path: Path, n: int = 2) -> Path:
    lines = [_write_place(tmp_path, f"{i:06d}", "great hall" if i else "office") for i in range(n)]
    (tmp_path / "manifest.jsonl").write_text("\n".join(json.dumps(x) for x in lines) + "\n")
    return tmp_path


def test_a_data_set_reads_back(tmp_path: Path) -> None:
    records = load_manifest(_dataset(tmp_path))
    assert [r.category for r in records] == ["office", "great_hall"]
    assert records[1].label == 2 and records[0].pose == (1.0, 2.0, 0.5)
    assert read_rgb(records[0].views[3]).shape == (24, 32, 3)
    scan = read_scan(records[0].scan)
    assert scan.ranges.shape == (360,) and scan.range_max == 3.5


def test_a_missing_file_is_named_with_its_line(tmp_path: Path) -> None:
    root = _dataset(tmp_path)
    (root / "places" / "000001" / "view_5.png").unlink()
    with pytest.raises(ClassifierError, match=r"manifest.jsonl:2: missing file .*view_5.png"):
        load_manifest(root)


def test_an_unknown_category_and_bad_json_are_named(tmp_path: Path) -> None:
    root = _dataset(tmp_path)
    text = (root / "manifest.jsonl").read_text().replace('"office"', '"kitchen"')
    (root / "manifest.jsonl").write_text(text)
    with pytest.raises(ClassifierError, match=":1: bad place record .*kitchen"):
        load_manifest(root)
    (root / "manifest.jsonl").write_text("{not json\n")
    with pytest.raises(ClassifierError, match=":1: bad place record"):
        load_manifest(root)
    (root / "manifest.jsonl").write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(ClassifierError, match="manifest.jsonl cannot be read as UTF-8"):
        load_manifest(root)


def test_a_place_listed_twice_is_named(tmp_path: Path) -> None:
    root = _dataset(tmp_path)
    lines = (root / "manifest.jsonl").read_text().splitlines()
    (root / "manifest.jsonl").write_text("\n".join([*lines, lines[0]]) + "\n")
    with pytest.raises(ClassifierError, match=f":{len(lines) + 1}: place .* listed again .*line 1"):
        load_manifest(root)


def test_no_manifest_is_named(tmp_path: Path) -> None:
    with pytest.raises(ClassifierError, match="has no manifest.jsonl"):
        load_manifest(tmp_path)
