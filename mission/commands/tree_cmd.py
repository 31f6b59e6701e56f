"""`semantic-explorer tree`: render the mission tree with no robot."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `tree` command."""
    parser = subparsers.add_parser("tree", help="render the mission tree (no robot needed)")
    parser.add_argument(
        "--format", default="unicode", choices=("unicode", "ascii", "dot", "svg", "png")
    )
    parser.add_argument("--out", help="write to this file instead of standard output")
    parser.set_defaults(func=_tree)


def _tree(args: argparse.Namespace) -> int:
    from mission.errors import UsageError
    from trees.exploration import create_exploration_tree
    from trees.render import RenderError, render_image, render_text

    root = create_exploration_tree()
    try:
        if args.format in ("svg", "png"):
            if not args.out:
                raise UsageError(f"--format {args.format} needs --out PATH")
            data = render_image(root, args.format)
            Path(args.out).write_bytes(data)
            return 0
        text = render_text(root, args.format)
    except RenderError as err:
        raise UsageError(str(err)) from err
    if args.out:
        Path(args.out).write_text(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0
