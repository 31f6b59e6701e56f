"""`semantic-explorer run`: explore a simulated building and write its semantic map.

The mission is the defaults, then `--config FILE` over them, then the flags given on the
command line over both; the effective config is written to `DIR/config.yaml`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

# flag dest → (the flag as typed, the config key it sets)
_FLAG_KEYS = {
    "world": ("--world", "mission.world"),
    "seed": ("--seed", "mission.seed"),
    "model": ("--model", "mission.model"),
    "strategy": ("--strategy", "exploration.strategy"),
    "max_sim_time": ("--max-sim-time", "mission.max_sim_time_s"),
    "dt": ("--dt", "mission.dt_s"),
}


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `run` command. Flags default to None so that only those given override the
    config file; the defaults shown are `SimMission`'s."""
    run = subparsers.add_parser("run", help="run a mission in the embedded simulator")
    run.add_argument("--config", help="YAML config (start from --print-config)")
    run.add_argument(
        "--print-config",
        action="store_true",
        help="print the effective config (defaults, --config, flags) and exit",
    )
    run.add_argument(
        "--world",
        help="default | office:SEED | office-narrow:SEED | floorplan:PATH (default: default)",
    )
    run.add_argument(
        "--seed",
        type=int,
        help="seed of the world: a floor plan's furniture, room categories and start; a "
        "generated building's start (0: its own; default 0)",
    )
    run.add_argument("--out", default="out/run", help="output folder")
    run.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the interrupted mission in DIR (its config.yaml, maps and places)",
    )
    run.add_argument("--model", help="classifier checkpoint (default: the shipped model)")
    run.add_argument(
        "--strategy",
        choices=("utility", "nearest", "explore_lite"),
        help="frontier strategy (default: utility)",
    )
    run.add_argument(
        "--max-sim-time", type=float, help="limit [s] of simulated time (default: 7200)"
    )
    run.add_argument(
        "--dt", type=float, help="tree tick period [s] of simulated time (default: 0.2)"
    )
    run.add_argument(
        "--record", action="store_true", help="also write the mission as a rosbag2 folder DIR/bag"
    )
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the mission already in --out (refused without it)",
    )
    run.set_defaults(func=_run)


def effective_mission(args: argparse.Namespace) -> Any:
    """The `SimMission` of `args`: defaults, the config file over them, the flags over both."""
    from mission.app import SimMission
    from mission.config import apply_overrides, load_config

    mission = load_config(args.config) if args.config else SimMission()
    for dest, (flag, key) in _FLAG_KEYS.items():
        value = getattr(args, dest)
        if value is not None:
            mission = apply_overrides(mission, {key: value}, f"{flag} {value}")
    return mission


def _run(args: argparse.Namespace) -> int:
    from mission.app import run_sim_mission
    from mission.config import config_to_yaml, write_config_atomic
    from mission.errors import UsageError
    from mission.out_folder import check_new_out, start_new_out

    if args.resume:
        out = Path(args.resume)
        saved = out / "config.yaml"
        if not saved.is_file():
            raise UsageError(f"--resume {args.resume!r}: no config.yaml there")
        if args.config:
            raise UsageError("--resume takes the interrupted run's config; drop --config")
        if args.overwrite:
            raise UsageError("--resume continues the mission in its folder; drop --overwrite")
        for dest in ("world", "seed"):  # the saved maps belong to the saved world
            if getattr(args, dest) is not None:
                flag = _FLAG_KEYS[dest][0]
                raise UsageError(
                    f"{flag} {getattr(args, dest)}: --resume continues the mission in the world "
                    f"of {str(saved)!r}; drop {flag}"
                )
        args.config = str(saved)
        if args.record:
            raise UsageError("--record cannot continue a bag; record a new run instead of --resume")
    mission = effective_mission(args)
    if args.print_config:
        sys.stdout.write(config_to_yaml(mission))
        return 0
    if mission.model is not None and not mission.model.is_file():
        raise UsageError(f"model {str(mission.model)!r} does not exist")
    out = Path(args.resume or args.out)
    if not args.resume:
        check_new_out(out, args.overwrite)

    def start() -> None:  # the world and the model are good: now the folder may change
        if args.resume:
            write_config_atomic(out / "config.yaml", mission)
        else:
            start_new_out(out, mission)

    report = run_sim_mission(
        mission, out, resume=bool(args.resume), record=args.record, on_start=start
    )
    summary = {
        k: report[k]
        for k in (
            "coverage",
            "semantic_accuracy",
            "places",
            "collisions",
            "sim_time_s",
            "wall_time_s",
            "cpu_time_s",
            "termination_reason",
        )
    }
    print(json.dumps(summary))
    if report["termination_reason"] != "error":
        return 0
    reason = str(report.get("error") or "see mission.log").splitlines()[0]
    print(f"semantic-explorer: error: the mission stopped: {reason}", file=sys.stderr)
    return 1
