"""`semantic-explorer run`: explore a simulated building and write its semantic map."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `run` command."""
    run = subparsers.add_parser("run", help="run a mission in the embedded simulator")
    run.add_argument("--world", default="default", help="default | office:SEED | floorplan:PATH")
    run.add_argument("--seed", type=int, default=0, help="seed of the world and the mission")
    run.add_argument("--out", default="out/run", help="output folder")
    run.add_argument("--model", help="classifier checkpoint (default: the shipped model)")
    run.add_argument(
        "--strategy", default="utility", choices=("utility", "nearest", "explore_lite")
    )
    run.add_argument(
        "--max-sim-time", type=float, default=1800.0, help="limit [s] of simulated time"
    )
    run.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from mission.app import SimMission, run_sim_mission
    from mission.errors import UsageError
    from trees.exploration import TreeParams

    if not args.max_sim_time > 0:
        raise UsageError(f"--max-sim-time {args.max_sim_time} must be > 0")
    model = Path(args.model) if args.model else None
    if model is not None and not model.is_file():
        raise UsageError(f"--model {args.model!r} does not exist")
    params = TreeParams()
    params = replace(params, exploration=replace(params.exploration, strategy=args.strategy))
    mission = SimMission(
        world=args.world,
        seed=args.seed,
        model=model,
        params=params,
        max_sim_time_s=args.max_sim_time,
    )
    report = run_sim_mission(mission, Path(args.out))
    summary = {
        k: report[k]
        for k in (
            "coverage",
            "semantic_accuracy",
            "places",
            "collisions",
            "sim_time_s",
            "wall_time_s",
            "termination_reason",
        )
    }
    print(json.dumps(summary))
    return 0 if report["termination_reason"] != "error" else 1
