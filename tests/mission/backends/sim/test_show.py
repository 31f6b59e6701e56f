"""`sim show`: world.png and world.json."""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from mission.backends.sim.generator import DEFAULT_SEED
from mission.cli import main


def test_show_default_writes_plan_and_json(tmp_path: Path) -> None:
    assert main(["sim", "show", "--world", "default", "--out", str(tmp_path)]) == 0
    image = cv2.imread(str(tmp_path / "world.png"))
    assert image is not None and image.shape[0] > 300 and image.shape[1] > 500
    data = json.loads((tmp_path / "world.json").read_text())
    cats = {r["category"] for r in data["rooms"]}
    assert cats == {
        "corridor",
        "doorway",
        "great_hall",
        "laboratory",
        "office",
        "seminar_room",
        "study_room",
        "water_room",
    }
    assert data["seed"] == DEFAULT_SEED and set(data["start"]) == {"x", "y", "yaw"}
    rooms = [r for r in data["rooms"] if r["category"] != "doorway"]
    assert 12 <= len(rooms) <= 20
    for r in data["rooms"]:
        xmin, ymin, xmax, ymax = r["bbox_m"]
        assert xmin < xmax and ymin < ymax and r["area_m2"] > 0
        assert r["area_m2"] <= (xmax - xmin) * (ymax - ymin) + 0.01  # areas are rounded to 0.01
    s = data["start"]
    start_room = [
        r
        for r in rooms
        if r["bbox_m"][0] <= s["x"] <= r["bbox_m"][2] and r["bbox_m"][1] <= s["y"] <= r["bbox_m"][3]
    ]
    assert start_room and start_room[0]["category"] == "corridor"
