"""`semantic-explorer replay BAG --out DIR`: map, stitch, classify and annotate a recorded
mission offline and write the outputs of `run` (see mission.replay)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `replay` command."""
    replay = subparsers.add_parser(
        "replay", help="rebuild maps and places from a rosbag2 folder (ours or a robot's)"
    )
    replay.add_argument("bag", help="rosbag2 folder (metadata.yaml + .mcap)")
    replay.add_argument("--out", default="out/replay", help="output folder")
    replay.add_argument("--model", help="classifier checkpoint (default: the shipped model)")
    replay.add_argument(
        "--topics", help="YAML of topic names (BagTopics fields; frame ids under 'frames:')"
    )
    replay.set_defaults(func=_replay)


def _replay(args: argparse.Namespace) -> int:
    from mission.errors import UsageError
    from mission.replay import load_topics, replay_bag

    if args.model is not None and not Path(args.model).is_file():
        raise UsageError(f"model {args.model!r} does not exist")
    topics, frames = load_topics(args.topics)
    report = replay_bag(
        args.bag,
        Path(args.out),
        model=args.model,
        topics=topics,
        frames=frames,
        progress=sys.stderr,
    ).report
    for line in report["problem_lines"]:
        print(f"semantic-explorer: replay: {line}", file=sys.stderr)
    summary = {k: report[k] for k in ("places", "scans_integrated", "skipped_messages", "labels")}
    print(json.dumps(summary))
    return 0
