"""Benchmarks of frontiers, A* and room segmentation against their peers, side by side.

    python -m bench.mapping_plan [--quick]

Prints Markdown tables: frontier detection vs a plain Python BFS in the style of explore_lite,
A* vs skimage.graph.MCP_Geometric on the same cost map, the route term's path costs between
frontiers (threaded, one core, MCP_Geometric), room segmentation per shared plan.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from mapping.astar import costs_between, grid_astar
from mapping.costmap import CostmapParams, build_costmap
from mapping.frontiers import frontier_clusters
from mapping.geometry import GridGeometry
from mapping.rooms import ground_truth_rooms, score_segmentation, segment_rooms

RES = 0.05
PLANS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "floorplans"


def _best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _explored_world(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A partly explored building: random walls, a known disc of free space with ragged edges."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), bool)
    for _ in range(n // 5):
        r, c = rng.integers(0, n, 2)
        length = int(rng.integers(n // 20, n // 4))
        if rng.random() < 0.5:
            occ[r, c : c + length] = True
        else:
            occ[r : r + length, c] = True
    occ[:, n // 2 - 5 : n // 2 + 5] = False  # a corridor cross keeps the free space connected
    occ[n // 2 - 5 : n // 2 + 5, :] = False
    yy, xx = np.indices((n, n))
    radius = 0.35 * n * (1 + 0.15 * np.sin(np.arctan2(yy - n / 2, xx - n / 2) * 9))
    known = np.hypot(yy - n / 2, xx - n / 2) < radius
    free = known & ~occ
    unknown = ~known
    return free, unknown


def bfs_frontiers(free: np.ndarray, unknown: np.ndarray, start: tuple[int, int]) -> int:
    """explore_lite's search in plain Python: BFS over free cells (4-connected) from the robot;
    an unknown cell with a free 4-neighbour starts a new frontier grown by an 8-connected BFS.
    Returns the number of frontiers."""
    h, w = free.shape
    fr = free.tolist()
    un = unknown.tolist()
    visited = [[False] * w for _ in range(h)]
    flag = [[False] * w for _ in range(h)]

    def is_new(r: int, c: int) -> bool:
        if not un[r][c] or flag[r][c]:
            return False
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + dr, c + dc
            if 0 <= rr < h and 0 <= cc < w and fr[rr][cc]:
                return True
        return False

    count = 0
    q = deque([start])
    visited[start[0]][start[1]] = True
    while q:
        r, c = q.popleft()
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + dr, c + dc
            if not (0 <= rr < h and 0 <= cc < w):
                continue
            if fr[rr][cc] and not visited[rr][cc]:
                visited[rr][cc] = True
                q.append((rr, cc))
            elif is_new(rr, cc):
                flag[rr][cc] = True
                count += 1
                q2 = deque([(rr, cc)])
                while q2:
                    a, b = q2.popleft()
                    for da in (-1, 0, 1):
                        for db in (-1, 0, 1):
                            x, y = a + da, b + db
                            if 0 <= x < h and 0 <= y < w and is_new(x, y):
                                flag[x][y] = True
                                q2.append((x, y))
    return count


def bench_frontiers(sizes: list[int]) -> list[str]:
    rows = [
        "| grid | ours [ms] | explore_lite-style BFS [ms] | speed-up | clusters (ours) |",
        "|---|---|---|---|---|",
    ]
    for n in sizes:
        free, unknown = _explored_world(n, seed=n)
        t_ours, clusters = _best_time(
            lambda f=free, u=unknown: frontier_clusters(f, u, RES, 0.0), 5
        )
        start = (n // 2, n // 2)
        t_bfs, _ = _best_time(lambda f=free, u=unknown, s=start: bfs_frontiers(f, u, s), 1)
        rows.append(
            f"| {n}x{n} | {t_ours * 1e3:.1f} | {t_bfs * 1e3:.0f} | {t_bfs / t_ours:.0f}x | "
            f"{len(clusters)} |"
        )
    return rows


def bench_astar(n: int) -> list[str]:
    rng = np.random.default_rng(3)
    occ = np.zeros((n, n), bool)
    for _ in range(n // 6):
        r, c = rng.integers(0, n, 2)
        length = int(rng.integers(n // 20, n // 3))
        if rng.random() < 0.5:
            occ[r, c : c + length] = True
        else:
            occ[r : r + length, c] = True
    geo = GridGeometry(RES, 0.0, 0.0, n, n)
    rows = [
        "| cost map | A* [ms] | MCP_Geometric [ms] | ratio | A* cost [m] | MCP cost [m] | diff |",
        "|---|---|---|---|---|---|---|",
    ]
    for scale in (0.0, 2.0):
        cm = build_costmap(occ, np.zeros_like(occ), geo, CostmapParams(wall_cost_scale=scale))
        comp, _ = ndimage.label(cm.traversable, structure=np.ones((3, 3), bool))
        big = np.argmax(np.bincount(comp.ravel())[1:]) + 1
        ok = np.argwhere(comp == big)  # opposite corners of the largest free component
        s = (int(ok[0][0]), int(ok[0][1]))
        g = (int(ok[-1][0]), int(ok[-1][1]))
        grid_astar(cm.cost, s, g, RES)  # compile
        t_a, (_, cost_a) = _best_time(lambda c=cm, s=s, g=g: grid_astar(c.cost, s, g, RES), 3)

        def mcp(c: np.ndarray = cm.cost, s: tuple[int, int] = s, g: tuple[int, int] = g) -> float:
            m = MCP_Geometric(c, fully_connected=True)
            cum, _ = m.find_costs([s], [g], find_all_ends=True)
            m.traceback(g)
            return float(cum[g]) * RES

        t_m, cost_m = _best_time(mcp, 3)
        rows.append(
            f"| {n}x{n}, wall cost {scale} | {t_a * 1e3:.0f} | {t_m * 1e3:.0f} | "
            f"{t_a / t_m:.2f} | {cost_a:.2f} | {cost_m:.2f} | {abs(cost_a - cost_m) / cost_m:.2%} |"
        )
    return rows


def _grey(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise SystemExit(f"cannot read {path}")
    return np.asarray(img)


def bench_costs_between(k_values: list[int]) -> list[str]:
    """The route term's searches (astar.costs_between, 25 m cap) between K free cells of
    office_a's plan, fully known, on all cores and on one, against K − 1 MCP_Geometric
    searches from the same cells capped alike."""
    free = _grey(PLANS / "office_a.png") > 250
    geo = GridGeometry(RES, 0.0, 0.0, free.shape[1], free.shape[0])
    cm = build_costmap(~free, np.zeros_like(free), geo, CostmapParams())
    cells_all = np.argwhere(cm.traversable)
    rng = np.random.default_rng(5)
    cap, cores = 25.0, len(os.sched_getaffinity(0))
    rows = [
        f"| K | all {cores} cores [ms] | one core [ms] | MCP_Geometric [ms] | "
        "ratio to MCP | pairs within cap | largest diff to MCP |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in k_values:
        cells = cells_all[rng.choice(len(cells_all), k, replace=False)]
        costs_between(cm, cells, cap)  # compile
        t_all, shared = _best_time(lambda c=cells: costs_between(cm, c, cap), 3)
        t_one, alone = _best_time(lambda c=cells: costs_between(cm, c, cap, threads=1), 3)
        if not np.array_equal(shared, alone):
            raise SystemExit("costs_between gave other costs on one core")

        def mcp(c: np.ndarray = cells) -> np.ndarray:
            out = np.full((len(c), len(c)), np.inf)
            for i in range(len(c) - 1):
                m = MCP_Geometric(cm.cost, fully_connected=True)
                with warnings.catch_warnings():  # deprecated in skimage 0.26, still its cap
                    warnings.simplefilter("ignore", FutureWarning)
                    cum, _ = m.find_costs([tuple(c[i])], max_cumulative_cost=cap / RES)
                out[i, i + 1 :] = cum[c[i + 1 :, 0], c[i + 1 :, 1]] * RES
            return out

        t_m, peer = _best_time(mcp, 1)
        upper = np.triu(np.ones((k, k), bool), 1)
        within = upper & np.isfinite(shared) & (shared <= cap)
        diff = np.abs(shared[within] - peer[within]) / peer[within]
        rows.append(
            f"| {k} | {t_all * 1e3:.0f} | {t_one * 1e3:.0f} | {t_m * 1e3:.0f} | "
            f"{t_all / t_m:.2f} | {int(within.sum())} | {diff.max(initial=0.0):.2%} |"
        )
    return rows


def bench_rooms() -> list[str]:
    rows = [
        "| plan | seconds | precision macro | recall macro | precision micro | recall micro |",
        "|---|---|---|---|---|---|",
    ]
    for suffix in ("", "_furnitures"):
        agg = []
        for gt_path in sorted(PLANS.glob("*_gt_segmentation.png")):
            name = gt_path.name.replace("_gt_segmentation.png", "")
            grey = _grey(PLANS / f"{name}{suffix}.png")
            gt = _grey(gt_path)
            t, labels = _best_time(lambda g=grey: segment_rooms(g > 250, RES), 1)
            s = score_segmentation(labels, ground_truth_rooms(gt > 250))
            agg.append((s.precision_macro, s.recall_macro, s.precision_micro, s.recall_micro))
            rows.append(
                f"| {name}{suffix} | {t:.2f} | {s.precision_macro:.3f} | {s.recall_macro:.3f} | "
                f"{s.precision_micro:.3f} | {s.recall_micro:.3f} |"
            )
        m = np.mean(agg, axis=0)
        rows.append(
            f"| **mean{suffix or ' (no furniture)'}** | | **{m[0]:.3f}** | **{m[1]:.3f}** | "
            f"{m[2]:.3f} | {m[3]:.3f} |"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="1000x1000 frontiers only")
    args = ap.parse_args(argv)
    sizes = [1000] if args.quick else [1000, 2000]
    for title, rows in (
        ("Frontier detection", bench_frontiers(sizes)),
        ("A* (1000x1000)", bench_astar(1000)),
        ("Path costs between frontiers (office_a, 25 m cap)", bench_costs_between([8, 16, 24])),
        ("Room segmentation (ipa measure)", bench_rooms()),
    ):
        print(f"\n### {title}\n")
        print("\n".join(rows))


if __name__ == "__main__":
    main()
