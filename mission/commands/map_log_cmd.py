"""`semantic-explorer map-log LOG --out DIR`: an occupancy grid map from a CARMEN laser log."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `map-log` command."""
    cmd = subparsers.add_parser(
        "map-log",
        help="build an occupancy grid from a CARMEN log (FLASER + corrected poses)",
        description="Writes DIR/map.yaml, DIR/map.pgm (ROS map_server format) and DIR/map.png.",
    )
    cmd.add_argument("log", help="CARMEN log, plain or .gz")
    cmd.add_argument("--out", required=True, help="output folder")
    cmd.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (0.05)")
    cmd.add_argument("--max-range", type=float, default=20.0, help="usable laser range [m] (20)")
    cmd.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from mapping.carmen_log import map_log, read_carmen_log
    from mapping.errors import GridError
    from mapping.map_files import save_map

    if not 0.005 <= args.resolution <= 5.0:  # NaN fails too; finer than 5 mm: billions of cells
        raise GridError(f"--resolution {args.resolution} must be in 0.005..5 m")
    if not 0.0 < args.max_range < 1000.0:  # NaN fails too
        raise GridError(f"--max-range {args.max_range} must be a laser range in (0, 1000) m")
    log = read_carmen_log(args.log)
    if not log.scans:
        cut = f" (cut short: {log.cut})" if log.cut else ""
        raise GridError(f"{args.log}: no usable FLASER records{cut}")
    if log.cut:
        print(
            f"semantic-explorer: map-log: {args.log}: cut short, {log.cut}: mapped the "
            f"{len(log.scans)} scans before",
            file=sys.stderr,
        )
    grid = map_log(log, resolution_m=args.resolution, max_range_m=args.max_range)
    out = Path(args.out)
    yaml_path = save_map(grid, out / "map.yaml")
    g = grid.geometry
    skipped = (
        f"; skipped {log.skipped_nan_pose} with NaN poses, {log.skipped_empty} empty"
        if log.skipped_nan_pose or log.skipped_empty
        else ""
    )
    print(
        f"{len(log.scans)} scans{skipped} -> {g.width}x{g.height} cells at "
        f"{g.resolution_m} m: {yaml_path}",
        file=sys.stdout,
    )
    return 0
