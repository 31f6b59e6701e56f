"""`semantic-explorer map-log`: files written from the shared logs, errors as one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mapping.map_files import load_map
from mission.cli import main


def test_map_log_writes_a_loadable_map(shared_data: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    log = shared_data / "laser_logs" / "freiburg-101-corrected.log.gz"
    assert main(["map-log", str(log), "--out", str(tmp_path / "out"), "--resolution", "0.1"]) == 0
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"map.yaml", "map.pgm", "map.png"}
    m = load_map(tmp_path / "out" / "map.yaml")
    assert m.geometry.resolution_m == 0.1
    assert 0 < 5 * m.occupied_mask().sum() < m.free_mask().sum()
    assert "292 scans" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["aces", "csail", "freiburg-079", "freiburg-101", "intel"])
def test_every_shared_log_maps(shared_data: Path, tmp_path: Path, name: str) -> None:
    log = shared_data / "laser_logs" / f"{name}-corrected.log.gz"
    assert main(["map-log", str(log), "--out", str(tmp_path)]) == 0
    m = load_map(tmp_path / "map.yaml")
    occ = m.occupied_mask()
    assert occ.any() and m.free_mask().sum() > 5 * occ.sum()
    assert np.isin(m.occupancy, (-1, 0, 100)).all()


def test_a_malformed_log_fails_with_its_line_number(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    log = tmp_path / "bad.log"
    log.write_text("# header\nFLASER 2 1.0 1.0 0 0 0 0 0 0 1 h 1\nFLASER 2 1.0\n")
    assert main(["map-log", str(log), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("semantic-explorer: error:") and "line 3" in err
    assert not (tmp_path / "out").exists()


def test_a_log_without_scans_fails(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    log = tmp_path / "odom.log"
    log.write_text("ODOM 0 0 0 0 0 0 1 h 1\n")
    assert main(["map-log", str(log), "--out", str(tmp_path / "out")]) == 1
    assert "no usable FLASER" in capsys.readouterr().err


def test_a_resolution_that_would_need_billions_of_cells_is_one_line(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = shared_data / "laser_logs" / "freiburg-101-corrected.log.gz"
    assert main(["map-log", str(log), "--out", str(tmp_path), "--resolution", "1e-5"]) == 1
    assert "--resolution 1e-05 must be in 0.005..5 m" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["0", "-3", "nan"])
def test_a_laser_range_that_is_no_range_is_named_by_its_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    log = tmp_path / "a.log"
    log.write_text("ODOM 0 0 0 0 0 0 1 h 1\n")
    assert main(["map-log", str(log), "--out", str(tmp_path / "out"), "--max-range", value]) == 1
    assert f"--max-range {float(value)} must be" in capsys.readouterr().err


def test_a_log_cut_short_is_mapped_up_to_the_cut_and_says_so(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The first 200 kB of the Intel log, as a copy taken while it was being written."""
    whole = (shared_data / "laser_logs" / "intel-corrected.log.gz").read_bytes()
    log = tmp_path / "intel-part.log.gz"
    log.write_bytes(whole[:200_000])
    assert main(["map-log", str(log), "--out", str(tmp_path / "out")]) == 0
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "cut short, the gzip stream breaks after line" in lines[0]
    scans = int(out.split()[0])
    assert 0 < scans < 910 and f"mapped the {scans} scans before" in lines[0]
    assert load_map(tmp_path / "out" / "map.yaml").free_mask().any()
