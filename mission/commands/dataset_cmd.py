"""`semantic-explorer dataset build`: a place data set rendered in the simulator."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

DEFAULT_FLOORPLANS = Path(__file__).resolve().parents[3] / "shared" / "data" / "floorplans"
"""The shared real floor plans beside the project checkout (the default of --floorplans)."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `dataset` command group."""
    ds = subparsers.add_parser("dataset", help="build place data sets in the simulator")
    ds_sub = ds.add_subparsers(dest="dataset_command", required=True, metavar="DATASET_COMMAND")
    b = ds_sub.add_parser(
        "build",
        help="render N places per category: 8 views, depths, panorama, 360° scan, manifest",
        description="Writes DIR/manifest.jsonl and DIR/places/<id>/ (see perception.classifier."
        "dataset for the format). Generated buildings are office:1000*SEED+k (then the narrow "
        "ones), so two seeds never share one; floor plans are furnished with seeds derived "
        "from SEED too.",
    )
    b.add_argument("--out", required=True, help="output folder (must be empty or absent)")
    b.add_argument("--per-category", type=int, required=True, help="places per category")
    b.add_argument("--seed", type=int, default=0, help="seed of buildings and places (0)")
    b.add_argument("--workers", type=int, default=1, help="render processes (1)")
    b.add_argument("--buildings", type=int, default=12, help="generated office buildings (12)")
    b.add_argument(
        "--narrow-buildings",
        type=int,
        default=0,
        help="generated buildings with narrow rooms, offices 2.0-2.8 m wide (0)",
    )
    b.add_argument(
        "--floorplans",
        default=None,
        help="a folder of plans, plan .png files separated by commas, or 'none' "
        f"(default: {DEFAULT_FLOORPLANS} when it exists, else none)",
    )
    b.add_argument(
        "--plan-seeds",
        type=int,
        default=1,
        help="draws of each floor plan, each furnished and categorised anew (1)",
    )
    b.add_argument("--width", type=int, default=320, help="image width [px] (320)")
    b.add_argument("--height", type=int, default=240, help="image height [px] (240)")
    b.add_argument("--overwrite", action="store_true", help="replace a non-empty --out")
    b.add_argument("--resume", action="store_true", help="continue an interrupted build")
    b.set_defaults(func=_build)


def _build(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from mission.dataset_builder import BuildOptions, build_dataset, floorplans_in, summarise

    if args.floorplans is None:
        plans = floorplans_in(DEFAULT_FLOORPLANS) if DEFAULT_FLOORPLANS.is_dir() else ()
    else:
        plans = floorplans_in(args.floorplans)
    options = BuildOptions(
        out_dir=Path(args.out),
        per_category=args.per_category,
        seed=args.seed,
        workers=args.workers,
        buildings=args.buildings,
        floorplans=plans,
        plan_seeds=args.plan_seeds,
        narrow_buildings=args.narrow_buildings,
        width=args.width,
        height=args.height,
        overwrite=args.overwrite,
        resume=args.resume,
    )
    bars: list[Any] = []  # made at the first progress: an input refused before shows none

    def progress(done: int, total: int) -> None:
        if not bars:
            bars.append(tqdm(total=total, unit="place", desc="dataset", file=sys.stderr))
        bars[0].total = total
        bars[0].n = done
        bars[0].refresh()

    try:
        manifest, jobs = build_dataset(options, progress)
    finally:
        for bar in bars:
            bar.close()
    print(f"{summarise(jobs)} ({len(plans)} floor plans): {manifest}")
    return 0
