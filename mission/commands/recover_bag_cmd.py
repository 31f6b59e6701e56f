"""`semantic-explorer recover-bag BAG --out NEW`: rebuild a bag whose recording was cut (SIGKILL,
a crash, power lost) into a closed rosbag2 folder that `replay` reads (see mission.bags.recover)."""

from __future__ import annotations

import argparse
import json
import sys


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `recover-bag` command."""
    recover = subparsers.add_parser(
        "recover-bag",
        help="rebuild a rosbag2 folder that was never closed (no metadata.yaml) from its .mcap",
    )
    recover.add_argument("bag", help="the cut bag's folder (its .mcap files)")
    recover.add_argument("--out", required=True, help="folder of the new bag (must not exist)")
    recover.set_defaults(func=_recover)


def _recover(args: argparse.Namespace) -> int:
    from mission.bags.recover import recover_bag

    result = recover_bag(args.bag, args.out)
    for line in result.lines():
        print(f"semantic-explorer: recover-bag: {line}", file=sys.stderr)
    print(json.dumps({"messages": sum(result.messages.values()), "topics": dict(result.messages)}))
    return 0
