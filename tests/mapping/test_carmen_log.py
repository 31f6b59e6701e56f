"""CARMEN log reader and the maps built from the shared logs (Intel: thin walls, closed loop)."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from mapping.carmen_log import map_log, read_carmen_log
from mapping.errors import GridError, LogFormatError
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid


def _flaser(ranges: list[float], pose: tuple[float, float, float] = (1.0, 2.0, 0.5)) -> str:
    x, y, t = pose
    body = " ".join(str(r) for r in ranges)
    return f"FLASER {len(ranges)} {body} {x} {y} {t} {x} {y} {t} 12.5 host 12.5\n"


def _write(tmp_path: Path, lines: list[str], gz: bool = False) -> Path:
    path = tmp_path / ("log.gz" if gz else "log.txt")  # gzip is told by content, not name
    data = "".join(lines).encode()
    path.write_bytes(gzip.compress(data) if gz else data)
    return path


def test_reads_records_poses_and_angles(tmp_path: Path) -> None:
    lines = ["# comment\n", "PARAM a 1\n", "ODOM 0 0 0 0 0 0 1 h 1\n", _flaser([1.0, 2.0, 81.9])]
    for gz in (False, True):
        log = read_carmen_log(_write(tmp_path, lines, gz))
        assert len(log.scans) == 1 and log.other_lines == 3
        rec = log.scans[0]
        assert rec.line == 4
        assert rec.pose == Pose2D(1.0, 2.0, 0.5)
        assert rec.scan.ranges.tolist() == [1.0, 2.0, pytest.approx(81.9)]
        assert rec.scan.angles_rad().tolist() == pytest.approx([-math.pi / 2, 0.0, math.pi / 2])
        assert rec.scan.stamp_s == 12.5


def test_a_malformed_line_names_its_number_or_is_counted(tmp_path: Path) -> None:
    good = _flaser([1.0, 1.0])
    bad = "FLASER 3 1.0 2.0 0 0 0 0 0 0 1 h 1\n"  # says 3 beams, has 2
    path = _write(tmp_path, [good, good, bad, good])
    with pytest.raises(LogFormatError, match=r"line 3: FLASER with 3 beams needs 14 fields"):
        read_carmen_log(path)
    log = read_carmen_log(path, strict=False)
    assert (len(log.scans), log.skipped_malformed) == (3, 1)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("FLASER x 1 2\n", "beam count"),
        ("FLASER 2 1.0 abc 0 0 0 0 0 0 1 h 1\n", "non-numeric"),
        ("FLASER 2 1.0 -2.0 0 0 0 0 0 0 1 h 1\n", "negative range"),
        ("FLASER -1 0 0 0 0 0 0 1 h 1\n", "negative"),
    ],
)
def test_bad_fields_raise_with_the_line(tmp_path: Path, line: str, message: str) -> None:
    with pytest.raises(LogFormatError, match=f"line 2: .*{message}"):
        read_carmen_log(_write(tmp_path, ["# x\n", line]))


def test_nan_poses_and_empty_scans_are_skipped_with_counts(tmp_path: Path) -> None:
    lines = [
        _flaser([1.0, 2.0]),
        _flaser([1.0, 2.0], (math.nan, 0.0, 0.0)),
        "FLASER 0 1 2 3 1 2 3 9 h 9\n",
        _flaser([3.0, 3.0]),
    ]
    log = read_carmen_log(_write(tmp_path, lines))
    assert (len(log.scans), log.skipped_nan_pose, log.skipped_empty) == (2, 1, 1)
    assert [s.line for s in log.scans] == [1, 4]


def test_non_text_raises_and_a_missing_file_cannot_open(tmp_path: Path) -> None:
    path = tmp_path / "bin.log"
    path.write_bytes(_flaser([1.0, 1.0]).encode() + b"\xff\xfe garbage\n")
    with pytest.raises(LogFormatError, match="line 2: not ASCII"):
        read_carmen_log(path)
    assert read_carmen_log(path, strict=False).skipped_malformed == 1
    with pytest.raises(LogFormatError, match="cannot open"):
        read_carmen_log(tmp_path / "nope.gz")


def test_a_gzip_log_cut_short_keeps_the_lines_before(tmp_path: Path) -> None:
    lines = [_flaser([1.0, 1.0 + k / 1000.0]) for k in range(3000)]
    data = gzip.compress("".join(lines).encode())
    cut = tmp_path / "cut.gz"
    cut.write_bytes(data[: len(data) // 2])
    log = read_carmen_log(cut)
    n = len(log.scans)
    assert 0 < n < 3000 and [s.line for s in log.scans] == list(range(1, n + 1))
    assert log.cut.startswith(f"the gzip stream breaks after line {n} (")
    assert log.scans[-1].scan.ranges[1] == pytest.approx(1.0 + (n - 1) / 1000.0)
    garbage = tmp_path / "garbage.gz"
    garbage.write_bytes(data[:10] + b"\x00" * 64)  # nothing readable at all
    with pytest.raises(LogFormatError, match="unreadable after line 0"):
        read_carmen_log(garbage)


def test_a_plain_log_cut_in_a_line_keeps_the_whole_lines(tmp_path: Path) -> None:
    text = _flaser([1.0, 1.0]) * 3 + _flaser([2.0, 2.0, 2.0])[:25]
    log = read_carmen_log(_write(tmp_path, [text]))  # strict, yet the cut line is no error
    assert len(log.scans) == 3 and log.cut == "line 4 is cut short"
    whole = read_carmen_log(_write(tmp_path, [_flaser([1.0, 1.0]) * 2 + _flaser([2.0])[:-1]]))
    assert len(whole.scans) == 3 and whole.cut == ""  # the last line lacks only its newline
    keyword = read_carmen_log(_write(tmp_path, [_flaser([1.0, 1.0]) * 2 + "FLA"]))
    assert len(keyword.scans) == 2 and keyword.cut == "line 3 is cut short"


@pytest.mark.parametrize("last", ["FLASER 2 1.0 abc 1 2 0.5 1 2 0.5 12.5 host 12.5",
                                  "FLASER 1 1.0 1 2 0.5 1 2 0.5 12.5 host 12.5 extra"])  # fmt: skip
def test_a_malformed_last_line_without_newline_is_no_cut(tmp_path: Path, last: str) -> None:
    """A wrong field or one too many cannot come from cutting: strict reading refuses it."""
    path = _write(tmp_path, [_flaser([1.0, 1.0]), last])
    with pytest.raises(LogFormatError, match="line 2"):
        read_carmen_log(path)


def test_all_five_shared_logs_read_cleanly(shared_data: Path) -> None:
    expected = {"aces": 440, "csail": 406, "freiburg-079": 4791, "freiburg-101": 292, "intel": 910}
    for name, count in expected.items():
        log = read_carmen_log(shared_data / "laser_logs" / f"{name}-corrected.log.gz")
        assert len(log.scans) == count
        assert log.skipped_malformed == log.skipped_nan_pose == log.skipped_empty == 0
        assert log.cut == ""


@pytest.fixture(scope="module")
def intel(shared_data: Path):  # noqa: ANN201
    return read_carmen_log(shared_data / "laser_logs" / "intel-corrected.log.gz")


def test_intel_map_has_thin_walls(intel) -> None:  # noqa: ANN001
    """Measure: the share of occupied cells that touch a non-occupied 4-neighbour, i.e. whose
    distance transform inside the occupied set is ≤ 1 cell (walls at most 2 cells thick)."""
    grid = map_log(intel)
    occ = grid.occupied_mask()
    assert occ.sum() > 5000
    inside = ndimage.distance_transform_edt(occ)
    assert float(np.mean(inside[occ] <= 1.0)) >= 0.9
    # Free space dominates the building, and walls are a thin fraction of the known cells.
    assert grid.free_mask().sum() > 10 * occ.sum()


def _endpoint_agreement(grid: OccupancyGrid, records, shift_m: float = 0.0) -> float:  # noqa: ANN001
    """Share of beam endpoints within 0.1 m (2 cells) of an occupied cell of `grid`."""
    near = ndimage.distance_transform_edt(~grid.occupied_mask()) * grid.geometry.resolution_m
    d = []
    for rec in records:
        r = rec.scan.ranges.astype(np.float64)
        a = rec.scan.angles_rad() + rec.pose.yaw_rad
        ok = r < 20.0
        x = rec.pose.x_m + shift_m + r[ok] * np.cos(a[ok])
        y = rec.pose.y_m + shift_m + r[ok] * np.sin(a[ok])
        cells = grid.geometry.world_to_cell(x, y)
        inside = grid.geometry.contains(cells[:, 0], cells[:, 1])
        dist = np.full(x.size, np.inf)
        dist[inside] = near[cells[inside, 0], cells[inside, 1]]
        d.append(dist)
    return float(np.mean(np.concatenate(d) <= 0.1))


def test_intel_loop_closes(intel) -> None:  # noqa: ANN001
    """Measure: the map of the first half of the log explains the scans taken after it near the
    start pose (the robot has gone round the loop): ≥ 85 % of their endpoints lie within 0.1 m
    of its walls. The same scans shifted by 0.3 m in x and y (a loop that failed to close) score
    far less."""
    half = len(intel.scans) // 2
    first = OccupancyGrid.growing(0.05)
    for rec in intel.scans[:half]:
        first.update(rec.scan, rec.pose, max_range_m=20.0, no_return_clear_m=0.0)
    start = intel.scans[0].pose
    late = [r for r in intel.scans[half:] if r.pose.distance_to(start) < 2.0]
    assert len(late) >= 5
    agree = _endpoint_agreement(first, late)
    assert agree >= 0.85
    assert _endpoint_agreement(first, late, shift_m=0.3) < agree - 0.3


def test_a_pose_far_off_the_rest_is_named_by_its_line(tmp_path: Path) -> None:
    path = tmp_path / "far.log"
    path.write_text(_flaser([2.0] * 180) + _flaser([2.0] * 180, pose=(1e6, 2.0, 0.0)))
    with pytest.raises(GridError, match=r"far\.log: line 2: growing to"):
        map_log(read_carmen_log(path))
