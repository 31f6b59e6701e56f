"""Reader of CARMEN laser logs (plain or gzip): the `FLASER` records with their corrected poses.

A record is `FLASER n r1 .. rn x y theta odom_x odom_y odom_theta ipc_timestamp hostname
logger_timestamp`: n beams evenly over `fov_rad` (180° for these SICK logs) from −fov/2,
`x y theta` the corrected laser pose in the map frame [m, rad].

Bad input policy: a malformed `FLASER` line raises `LogFormatError` naming the file and the
line number (`strict=True`, the default) or is skipped and counted (`strict=False`); a record
with a NaN/inf pose or with no beams is always skipped and counted. Other record types
(`ODOM`, `NEFF`, `PARAM`, comments) are counted and ignored. A log cut short (copied while
the robot was still writing it: a last line without its newline, or a gzip stream that ends
or breaks early) keeps the records before the cut, and `CarmenLog.cut` says where it ends.
"""

from __future__ import annotations

import gzip
import math
import os
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from mapping.errors import GridError, LogFormatError
from mapping.geometry import Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from perception.sensors import LaserScan

NO_RETURN_M = 40.0
"""Readings ≥ this [m] are the SICK's no-return codes in these logs (50, 81.83, 81.91)."""
_TRAILER = 9  # x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp


@dataclass(frozen=True, eq=False)
class CarmenScan:
    """One FLASER record: `scan` (laser frame) taken at `pose` (corrected, map frame)."""

    line: int
    pose: Pose2D
    odom_pose: Pose2D | None
    scan: LaserScan


@dataclass(frozen=True, eq=False)
class CarmenLog:
    """All usable FLASER records of a log, in file order, and what was left out."""

    path: Path
    scans: tuple[CarmenScan, ...]
    skipped_nan_pose: int
    skipped_empty: int
    skipped_malformed: int
    other_lines: int
    cut: str = ""
    """Where and why the log ends early ("" when it is whole)."""


def read_carmen_log(
    path: str | os.PathLike[str],
    *,
    fov_rad: float = math.pi,
    no_return_m: float = NO_RETURN_M,
    strict: bool = True,
) -> CarmenLog:
    """Read a log; gzip is recognised by its magic bytes, not by the file name.

    Each scan gets angle_min = −fov/2, angle_increment = fov/(n − 1), range_min 0 and
    range_max `no_return_m` [m] (so the no-return codes read as rays with no return).
    """
    if not 0.0 < fov_rad <= 2.0 * math.pi:
        raise LogFormatError(f"fov_rad {fov_rad} not in (0, 2π]")
    if not (math.isfinite(no_return_m) and no_return_m > 0.0):
        raise LogFormatError(f"no_return_m {no_return_m} must be a positive number")
    p = Path(path)
    scans: list[CarmenScan] = []
    nan_pose = empty = malformed = other = 0
    cut: list[str] = []
    for number, text, whole in _lines(p, cut):
        if not whole and text is not None and _is_cut_record(text):  # the file's last line
            cut.append(f"line {number} is cut short")
            break
        if text is None:
            if strict:
                raise LogFormatError(f"{p}: line {number}: not ASCII text")
            malformed += 1
            continue
        tokens = text.split()
        if not tokens or tokens[0] != "FLASER":
            other += 1
            continue
        try:
            record = _parse_flaser(tokens, number, fov_rad, no_return_m)
        except LogFormatError as err:
            if strict:
                raise LogFormatError(f"{p}: {err}") from None
            malformed += 1
            continue
        if record is None:
            empty += 1
        elif isinstance(record, str):
            nan_pose += 1
        else:
            scans.append(record)
    return CarmenLog(p, tuple(scans), nan_pose, empty, malformed, other, "; ".join(cut))


def _is_cut_record(text: str) -> bool:
    """Whether a last line without its newline is a FLASER record cut short: its keyword cut
    (a proper prefix of FLASER), or fewer fields than its beam count needs. A cut only
    shortens a record, so a line with a wrong field is malformed, not cut."""
    tokens = text.split()
    if len(tokens) == 1 and "FLASER".startswith(tokens[0]):
        return True
    if not tokens or tokens[0] != "FLASER":
        return False
    try:
        n = int(tokens[1])
    except (IndexError, ValueError):
        return len(tokens) == 1  # "FLASER" alone
    return n >= 0 and len(tokens) < 2 + n + _TRAILER


def _parse_flaser(
    tokens: list[str], number: int, fov_rad: float, no_return_m: float
) -> CarmenScan | str | None:
    """A scan, None for a record with no beams, or "nan" for a non-finite pose."""
    try:
        n = int(tokens[1])
    except (IndexError, ValueError):
        raise LogFormatError(
            f"line {number}: FLASER beam count missing or not an integer"
        ) from None
    if n < 0:
        raise LogFormatError(f"line {number}: FLASER beam count {n} is negative")
    if len(tokens) != 2 + n + _TRAILER:
        raise LogFormatError(
            f"line {number}: FLASER with {n} beams needs {2 + n + _TRAILER} fields, "
            f"got {len(tokens)}"
        )
    try:
        ranges = np.array([float(t) for t in tokens[2 : 2 + n]], dtype=np.float32)
        x, y, theta, ox, oy, otheta, stamp = (float(t) for t in tokens[2 + n : 2 + n + 7])
    except ValueError as err:
        raise LogFormatError(f"line {number}: non-numeric FLASER field ({err})") from None
    if n == 0:
        return None
    if not all(math.isfinite(v) for v in (x, y, theta)):
        return "nan"
    if np.any(ranges < 0.0):
        bad = float(ranges[ranges < 0.0][0])
        raise LogFormatError(f"line {number}: negative range {bad} m")
    odom = Pose2D(ox, oy, otheta) if all(math.isfinite(v) for v in (ox, oy, otheta)) else None
    increment = fov_rad / (n - 1) if n > 1 else fov_rad
    scan = LaserScan(
        angle_min=-fov_rad / 2.0,
        angle_max=fov_rad / 2.0,
        angle_increment=increment,
        range_min=0.0,
        range_max=no_return_m,
        ranges=ranges,
        stamp_s=stamp if math.isfinite(stamp) else 0.0,
    )
    return CarmenScan(number, Pose2D(x, y, theta), odom, scan)


def _lines(path: Path, cut: list[str]) -> Iterator[tuple[int, str | None, bool]]:
    """(1-based line number, text or None where it is not ASCII, whether it ends in a newline)
    of a plain or gzip file. A gzip stream that ends or breaks early ends the lines, with
    the reason appended to `cut`."""
    try:
        with path.open("rb") as probe:
            gz = probe.read(2) == b"\x1f\x8b"
    except OSError as err:
        raise LogFormatError(f"{path}: cannot open log ({err})") from err
    number = 0
    opened: IO[bytes] = gzip.open(path, "rb") if gz else path.open("rb")  # type: ignore[assignment]  # noqa: SIM115
    with opened as stream:
        try:
            for number, raw in enumerate(stream, start=1):  # noqa: B007
                try:
                    text: str | None = raw.decode("ascii")
                except UnicodeDecodeError:
                    text = None
                yield number, text, raw.endswith(b"\n")
        except (OSError, EOFError, zlib.error) as err:  # zlib: damaged compressed data
            if not gz or number == 0:
                raise LogFormatError(f"{path}: unreadable after line {number} ({err})") from err
            cut.append(f"the gzip stream breaks after line {number} ({err})")


def map_log(
    log: CarmenLog,
    *,
    resolution_m: float = 0.05,
    max_range_m: float | None = 20.0,
    no_return_clear_m: float = 0.0,
    params: OccupancyParams | None = None,
) -> OccupancyGrid:
    """A growing occupancy grid built from every scan of `log` at its corrected pose.

    `max_range_m` [m] is the mapper's usable range: longer rays are cut there and a hit
    beyond it counts as no return (None: use each scan's full range). Rays with no return
    clear `no_return_clear_m` [m]; the default 0 ignores them, because in these logs the
    no-return code also marks failed readings and glass, and clearing along them wipes walls.
    """
    grid = OccupancyGrid.growing(resolution_m, params)
    for record in log.scans:
        try:
            grid.update(
                record.scan,
                record.pose,
                max_range_m=max_range_m,
                no_return_clear_m=no_return_clear_m,
            )
        except GridError as err:  # a pose far off the rest: say which record
            raise GridError(f"{log.path}: line {record.line}: {err}") from err
    return grid
