"""Semantic map files: the PNG has the map, colours, legend and path; the JSON round-trips."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from mapping.errors import MapFileError
from mapping.geometry import GridGeometry, Pose2D
from mapping.semantic import PlaceObservation, fuse_rooms
from mapping.semantic_map_files import (
    CATEGORY_COLOURS,
    load_semantic_map_json,
    render_semantic_map,
    save_semantic_map_json,
    save_semantic_map_png,
    semantic_map_document,
)

GEO = GridGeometry(0.1, -1.0, -2.0, 40, 20)


def _scene():  # type: ignore[no-untyped-def]
    rooms = np.zeros(GEO.shape, np.int32)
    rooms[1:19, 1:19] = 1
    rooms[1:19, 21:39] = 2
    free = rooms > 0
    occ = ~free
    p = np.full(8, 0.02)
    p[4] = 0.86
    obs = [PlaceObservation(Pose2D(0.0, -1.0, 0.5), p)]
    return rooms, free, occ, fuse_rooms(rooms, GEO, obs)


def test_png_shows_category_colour_and_is_written(tmp_path: Path) -> None:
    rooms, free, occ, beliefs = _scene()
    path = np.array([[-0.5, -1.5], [0.0, -1.0], [2.0, -1.0]])
    img = render_semantic_map(free, occ, GEO, rooms, beliefs, path)
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    office = np.asarray(CATEGORY_COLOURS["office"], float)
    tint = 0.45 * 255 + 0.55 * office
    close = np.abs(img.astype(float) - tint).sum(axis=2) < 6
    assert close.sum() > 500  # the office room is tinted
    for category, rgb in CATEGORY_COLOURS.items():  # the legend: a swatch per category
        assert np.all(img == rgb, axis=2).sum() >= 16 * 12, category
    map_part = img[:, : img.shape[1] - 190].astype(float)  # left of the legend
    assert (np.abs(map_part - (220, 20, 60)).sum(axis=2) < 30).sum() > 20  # the path
    assert np.all(img[0, 0] == 255)  # white margins round the map
    out = save_semantic_map_png(tmp_path / "semantic_map.png", img)
    assert cv2.imread(str(out)).shape == img.shape


def test_an_empty_map_still_gives_a_picture_with_its_legend() -> None:
    empty = GridGeometry(0.05, 0.0, 0.0, 0, 0)
    none = np.zeros((0, 0), bool)
    img = render_semantic_map(none, none, empty, np.zeros((0, 0), np.int32), {})
    assert img.dtype == np.uint8 and img.shape[2] == 3
    assert np.all(img == CATEGORY_COLOURS["office"], axis=2).sum() >= 16 * 12


def test_json_round_trip(tmp_path: Path) -> None:
    rooms, _, _, beliefs = _scene()
    doc = semantic_map_document(GEO, rooms, beliefs)
    p = save_semantic_map_json(tmp_path / "semantic_map.json", doc)
    raw = json.loads(p.read_text())
    assert [r["id"] for r in raw["rooms"]] == [1, 2]
    assert raw["rooms"][0]["bbox_m"] == pytest.approx([-0.9, -1.9, 0.9, -0.1])  # outer cell edges
    assert raw["rooms"][0]["label"] == "office" and raw["rooms"][1]["label"] is None
    back = load_semantic_map_json(p)
    assert list(back) == [1]
    assert np.allclose(back[1].distribution, beliefs[1].distribution)
    assert back[1].observations[0].pose == beliefs[1].observations[0].pose


def test_broken_json_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    with pytest.raises(MapFileError, match="x.json"):
        load_semantic_map_json(bad)
    bad.write_bytes(b"\xff\xfe{}")  # not UTF-8
    with pytest.raises(MapFileError, match="cannot read the semantic map"):
        load_semantic_map_json(bad)
    bad.write_text(json.dumps({"schema": "other"}))
    with pytest.raises(MapFileError, match="schema"):
        load_semantic_map_json(bad)


def test_a_failed_write_keeps_the_previous_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rooms, free, occ, beliefs = _scene()
    png, doc_path = tmp_path / "semantic_map.png", tmp_path / "semantic_map.json"
    first = render_semantic_map(free, occ, GEO, rooms, beliefs)
    save_semantic_map_png(png, first)
    save_semantic_map_json(doc_path, semantic_map_document(GEO, rooms, beliefs))
    before = png.read_bytes(), doc_path.read_bytes()

    def disk_full(src: object, dst: object) -> None:
        raise OSError("No space left on device")

    monkeypatch.setattr("mapping.map_files.os.replace", disk_full)
    with pytest.raises(MapFileError, match="semantic_map.png.*No space left"):
        save_semantic_map_png(png, np.zeros_like(first))
    with pytest.raises(MapFileError, match="semantic_map.json.*No space left"):
        save_semantic_map_json(doc_path, semantic_map_document(GEO, rooms, {}))
    assert (png.read_bytes(), doc_path.read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["semantic_map.json", "semantic_map.png"]
