"""Map files: YAML + PGM round trip, map_server's reading rules, and bad files."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from mapping.errors import MapFileError
from mapping.geometry import GridGeometry, Pose2D
from mapping.map_files import MapFile, load_map, save_map
from mapping.occupancy import OccupancyGrid
from perception.sensors import LaserScan


def _grid() -> OccupancyGrid:
    g = OccupancyGrid.growing(0.05)
    n = 360
    ranges = np.where(np.arange(n) % 7 == 0, np.inf, 1.0 + 0.3 * np.sin(np.arange(n) / 9.0))
    scan = LaserScan(-math.pi, math.pi, 2 * math.pi / n, 0.1, 3.0, ranges.astype(np.float32))
    g.update(scan, Pose2D(0.3, -0.2, 0.4))
    return g


def _map_server_values(yaml_path: Path) -> np.ndarray:
    """nav2 map_server's trinary rule, applied independently to the written files."""
    doc = yaml.safe_load(yaml_path.read_text())
    img = cv2.imread(str(yaml_path.parent / doc["image"]), cv2.IMREAD_UNCHANGED)
    occ = (255 - img.astype(np.float64)) / 255.0
    out = np.full(img.shape, -1, np.int8)
    out[occ > doc["occupied_thresh"]] = 100
    out[occ < doc["free_thresh"]] = 0
    return out[::-1]


def test_round_trip_keeps_cells_and_geometry(tmp_path: Path) -> None:
    grid = _grid()
    yaml_path = save_map(grid, tmp_path / "out" / "map.yaml")
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"map.yaml", "map.pgm", "map.png"}
    loaded = load_map(yaml_path)
    assert loaded.geometry == grid.geometry
    assert np.array_equal(loaded.free_mask(), grid.free_mask())
    assert np.array_equal(loaded.occupied_mask(), grid.occupied_mask())
    assert np.array_equal(loaded.unknown_mask(), grid.unknown_mask())
    # What nav2's map_server would make of the files agrees too.
    assert np.array_equal(_map_server_values(yaml_path), MapFile.from_grid(grid).occupancy)
    assert grid.occupied_mask().any() and grid.free_mask().any() and grid.unknown_mask().any()


def test_written_files_are_map_server_format(tmp_path: Path) -> None:
    grid = _grid()
    save_map(grid, tmp_path / "map.yaml")
    doc = yaml.safe_load((tmp_path / "map.yaml").read_text())
    assert doc["image"] == "map.pgm" and doc["mode"] == "trinary" and doc["negate"] == 0
    assert doc["origin"] == [grid.geometry.origin_x_m, grid.geometry.origin_y_m, 0.0]
    for name in ("map.yaml", "map.pgm"):  # readable by others (mkstemp alone gives 0600)
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644
    raw = (tmp_path / "map.pgm").read_bytes()
    h, w = grid.geometry.shape
    header = f"P5\n{w} {h}\n255\n".encode()
    assert raw.startswith(header) and len(raw) == len(header) + w * h
    png = cv2.imread(str(tmp_path / "map.png"), cv2.IMREAD_UNCHANGED)
    pgm = np.frombuffer(raw[len(header) :], np.uint8).reshape(h, w)
    assert np.array_equal(png, pgm)
    assert set(np.unique(pgm).tolist()) == {0, 205, 254}
    # North up: the image's top row is the grid's last row.
    assert np.array_equal(pgm[0] == 254, grid.free_mask()[-1])
    assert not list(tmp_path.glob(".*tmp"))


def test_to_grid_gives_back_the_masks(tmp_path: Path) -> None:
    grid = _grid()
    again = load_map(save_map(grid, tmp_path / "m.yaml")).to_grid()
    assert np.array_equal(again.free_mask(), grid.free_mask())
    assert np.array_equal(again.occupied_mask(), grid.occupied_mask())


def test_negate_and_png_images_load(tmp_path: Path) -> None:
    pixels = np.array([[0, 254], [205, 100]], np.uint8)  # row 0 = north
    cv2.imwrite(str(tmp_path / "m.png"), 255 - pixels)
    (tmp_path / "m.yaml").write_text(
        "image: m.png\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 1\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    m = load_map(tmp_path / "m.yaml")
    assert m.occupancy.tolist() == [[-1, -1], [100, 0]]  # 100/255 → occ 0.61: unknown
    assert m.geometry == GridGeometry(0.1, 1.0, 2.0, 2, 2)


def test_scale_mode_keeps_values_in_between(tmp_path: Path) -> None:
    geometry = GridGeometry(0.05, 0.0, 0.0, 3, 1)
    m = MapFile(np.array([[0, 50, 100]], np.int8), geometry, mode="scale")
    loaded = load_map(save_map(m, tmp_path / "s.yaml"))
    assert loaded.occupancy[0, 0] == 0 and loaded.occupancy[0, 2] == 100
    assert abs(int(loaded.occupancy[0, 1]) - 50) <= 1


def _yaml(tmp_path: Path, text: str) -> Path:
    cv2.imwrite(str(tmp_path / "ok.png"), np.full((4, 4), 254, np.uint8))
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


GOOD = (
    "image: ok.png\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("image: [unclosed\n", "not valid YAML"),
        ("- just\n- a list\n", "mapping of keys"),
        (GOOD.replace("resolution: 0.05", "resolution: -1"), "resolution"),
        (GOOD.replace("origin: [0, 0, 0]", "origin: [0, 0]"), "origin"),
        (GOOD.replace("free_thresh: 0.2", "free_thresh: 0.9"), "thresholds"),
        (GOOD + "mode: raw\n", "mode 'raw'"),
        (GOOD + "negate: 2\n", "negate"),
        (GOOD.replace("image: ok.png", "image: missing.pgm"), "missing.pgm"),
        (GOOD.replace("image: ok.png\n", ""), "image"),
    ],
)
def test_broken_yaml_raises_a_map_file_error(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(MapFileError, match=message):
        load_map(_yaml(tmp_path, text))


def test_good_yaml_of_the_bad_cases_loads(tmp_path: Path) -> None:
    assert load_map(_yaml(tmp_path, GOOD)).free_mask().all()


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("m.pgm", b"P2\n2 2\n255\n0 0 0 0\n", "P5"),
        ("m.pgm", b"P5\n4 4\n65535\n" + bytes(32), "maxval 65535"),
        ("m.pgm", b"P5\n4 4\n255\n" + bytes(10), "10 pixel bytes"),
        ("m.pgm", b"P5\n4", "header ends early"),
        ("m.png", b"not a png at all", "decode"),
        ("m.png", b"", "an empty file"),
    ],
)
def test_bad_images_raise(tmp_path: Path, name: str, data: bytes, message: str) -> None:
    (tmp_path / name).write_bytes(data)
    path = tmp_path / "m.yaml"
    path.write_text(GOOD.replace("ok.png", name))
    with pytest.raises(MapFileError, match=message):
        load_map(path)


def test_images_of_unexpected_mode_raise(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "deep.png"), np.full((4, 4), 60000, np.uint16))
    cv2.imwrite(str(tmp_path / "rgba.png"), np.full((4, 4, 4), 200, np.uint8))
    for name, message in (("deep.png", "8-bit"), ("rgba.png", "grey or RGB")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(GOOD.replace("ok.png", name))
        with pytest.raises(MapFileError, match=message):
            load_map(path)


def test_saving_an_empty_grid_raises(tmp_path: Path) -> None:
    with pytest.raises(MapFileError, match="empty"):
        save_map(OccupancyGrid.growing(), tmp_path / "e.yaml")
