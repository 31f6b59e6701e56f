"""Occupancy-grid figures: vectorised updates against a per-ray Python Bresenham, side by side,
and the seconds to map whole CARMEN logs. Prints a Markdown table.

    python -m bench.mapping_grid [--scans 400] [--peer-scans 20]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from mapping.carmen_log import map_log, read_carmen_log
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from perception.sensors import LaserScan

BEAMS = 640
RANGE_MAX_M = 3.5
RES_M = 0.05
VOUCH_FROM_M = 1.14
LOGS = Path(__file__).resolve().parents[2] / "shared" / "data" / "laser_logs"


def _scans(n: int, rng: np.random.Generator) -> list[tuple[LaserScan, Pose2D]]:
    """360° scans of 640 beams inside a 6 m × 5 m room with a pillar, from random poses."""
    angles = -math.pi + 2 * math.pi / BEAMS * np.arange(BEAMS)
    out = []
    for _ in range(n):
        x, y, yaw = rng.uniform(-2.0, 2.0), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)
        dx, dy = np.cos(angles + yaw), np.sin(angles + yaw)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (3.0 - x) / dx, (-3.0 - x) / dx)
            ty = np.where(dy > 0, (2.5 - y) / dy, (-2.5 - y) / dy)
        r = np.minimum(np.abs(tx), np.abs(ty)) + rng.normal(0.0, 0.01, BEAMS)
        r[r >= RANGE_MAX_M] = np.inf
        scan = LaserScan(
            -math.pi, math.pi, 2 * math.pi / BEAMS, 0.05, RANGE_MAX_M, r.astype(np.float32)
        )
        out.append((scan, Pose2D(x, y, yaw)))
    return out


def _bresenham(r0: int, c0: int, r1: int, c1: int) -> list[tuple[int, int]]:
    cells = []
    dr, dc = abs(r1 - r0), abs(c1 - c0)
    sr, sc = (1 if r1 > r0 else -1), (1 if c1 > c0 else -1)
    err = dc - dr
    r, c = r0, c0
    while True:
        cells.append((r, c))
        if r == r1 and c == c1:
            return cells
        e2 = 2 * err
        if e2 > -dr:
            err -= dr
            c += sc
        if e2 < dc:
            err += dc
            r += sr


def peer_update(
    log_odds: np.ndarray, g: GridGeometry, scan: LaserScan, pose: Pose2D, p: OccupancyParams
) -> None:
    """The peer: one Python Bresenham line per beam, each cell updated once per scan."""
    r0 = math.floor((pose.y_m - g.origin_y_m) / g.resolution_m)
    c0 = math.floor((pose.x_m - g.origin_x_m) / g.resolution_m)
    free: set[tuple[int, int]] = set()
    hits: set[tuple[int, int]] = set()
    for angle, rng in zip(scan.angles_rad(), scan.ranges.tolist(), strict=True):
        hit = rng < scan.range_max
        length = rng if hit else scan.range_max
        x = pose.x_m + length * math.cos(angle + pose.yaw_rad)
        y = pose.y_m + length * math.sin(angle + pose.yaw_rad)
        r1 = math.floor((y - g.origin_y_m) / g.resolution_m)
        c1 = math.floor((x - g.origin_x_m) / g.resolution_m)
        line = _bresenham(r0, c0, r1, c1)
        free.update(line[:-1] if hit else line)
        if hit:
            hits.add((r1, c1))
    for r, c in free - hits:
        log_odds[r, c] = max(log_odds[r, c] + p.log_odds_free, p.log_odds_min)
    for r, c in hits:
        log_odds[r, c] = min(log_odds[r, c] + p.log_odds_hit, p.log_odds_max)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scans", type=int, default=400)
    parser.add_argument("--peer-scans", type=int, default=20)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    scans = _scans(args.scans, rng)
    geometry = GridGeometry(RES_M, -8.0, -8.0, 320, 320)

    ours = OccupancyGrid.fixed(geometry)
    ours.update(*scans[0])
    t0 = time.perf_counter()
    for scan, pose in scans:
        ours.update(scan, pose)
    ours_s = (time.perf_counter() - t0) / len(scans)

    # The mission's camera scans also update the vouched layer, cleared only from where the
    # beam sees the floor (VirtualLaser.band_seen_from_m: 1.14 m for the level Xtion).
    vouched = OccupancyGrid.fixed(geometry)
    vouched.update(*scans[0], vouch_from_m=VOUCH_FROM_M)
    t0 = time.perf_counter()
    for scan, pose in scans:
        vouched.update(scan, pose, vouch_from_m=VOUCH_FROM_M)
    vouched_s = (time.perf_counter() - t0) / len(scans)

    params = OccupancyParams()
    peer = np.zeros(geometry.shape, np.float32)
    t0 = time.perf_counter()
    for scan, pose in scans[: args.peer_scans]:
        peer_update(peer, geometry, scan, pose, params)
    peer_s = (time.perf_counter() - t0) / args.peer_scans

    # Same scans, both methods: how often they agree on the cell classes.
    check = OccupancyGrid.fixed(geometry)
    for scan, pose in scans[: args.peer_scans]:
        check.update(scan, pose)
    peer_grid = OccupancyGrid(geometry, peer, params=params)
    known = (
        check.free_mask()
        | check.occupied_mask()
        | peer_grid.free_mask()
        | peer_grid.occupied_mask()
    )
    agree = np.mean(
        (check.free_mask() == peer_grid.free_mask())[known]
        & (check.occupied_mask() == peer_grid.occupied_mask())[known]
    )

    print("| figure | ours (vectorised numpy) | peer (per-ray Python Bresenham) | ratio |")
    print("|---|---|---|---|")
    print(
        f"| occupancy update, {BEAMS} beams, {RANGE_MAX_M} m, {RES_M} m cells | "
        f"{1.0 / ours_s:,.0f} scans/s ({ours_s * 1e3:.2f} ms) | "
        f"{1.0 / peer_s:,.0f} scans/s ({peer_s * 1e3:.1f} ms) | {peer_s / ours_s:.0f}× faster |"
    )
    print(
        f"| the same with the vouched layer (vouch_from_m {VOUCH_FROM_M} m) | "
        f"{1.0 / vouched_s:,.0f} scans/s ({vouched_s * 1e3:.2f} ms) | | "
        f"{vouched_s / ours_s:.2f}× the plain update's time |"
    )
    print(f"| cells classified alike by both (after {args.peer_scans} scans) | {agree:.2%} | | |")
    for name in ("intel", "freiburg-079"):
        path = LOGS / f"{name}-corrected.log.gz"
        t0 = time.perf_counter()
        log = read_carmen_log(path)
        t1 = time.perf_counter()
        grid = map_log(log)
        t2 = time.perf_counter()
        g = grid.geometry
        print(
            f"| whole {name} log: {len(log.scans)} scans → {g.width}×{g.height} cells | "
            f"{t2 - t0:.2f} s (read {t1 - t0:.2f} s, map {t2 - t1:.2f} s) | | |"
        )
    print(f"\ntarget ≥ 1000 scans/s: {'met' if 1.0 / ours_s >= 1000 else 'NOT met'}")


if __name__ == "__main__":
    main()
