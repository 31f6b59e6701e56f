"""The `semantic-explorer` command line: a thin shell that parses, dispatches and turns errors
into one line on stderr and a non-zero exit code."""

from __future__ import annotations

import argparse
import errno
import signal
import sys
import threading
from collections.abc import Sequence

from mapping.errors import MappingError
from mission.commands import (
    classify_cmd,
    dataset_cmd,
    ensemble_cmd,
    evaluate_cmd,
    map_log_cmd,
    recover_bag_cmd,
    replay_cmd,
    ros2_cmd,
    run_cmd,
    segment_cmd,
    sim_cmd,
    train_cmd,
    tree_cmd,
)
from mission.errors import MissionError
from perception.errors import PerceptionError

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_INTERRUPTED = 130
"""Exit codes: done; a one-line error; stopped by Ctrl-C or SIGTERM (128 + SIGINT, as a shell
reports it). Bad arguments exit 2, from argparse."""

_COMMANDS = (
    sim_cmd,
    map_log_cmd,
    segment_cmd,
    dataset_cmd,
    train_cmd,
    ensemble_cmd,
    classify_cmd,
    evaluate_cmd,
    tree_cmd,
    run_cmd,
    replay_cmd,
    recover_bag_cmd,
    ros2_cmd,
)
_KNOWN_ERRORS = (MissionError, MappingError, PerceptionError, OSError)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="semantic-explorer",
        description="Explore a building with a mobile robot and name its places.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in _COMMANDS:
        module.register(sub)
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


def _one_line(err: Exception) -> str:
    """The first line of an error's message; for an OSError of the file system, its path and
    what is wrong in words ("[Errno 20] Not a directory: 'a/b'" is "'a/b': a part of this path
    is a file, not a folder")."""
    if isinstance(err, OSError) and err.filename is not None and err.strerror:
        what = (
            "a part of this path is a file, not a folder"
            if err.errno == errno.ENOTDIR
            else err.strerror[0].lower() + err.strerror[1:]
        )
        return f"{str(err.filename)!r}: {what}"
    return str(err).splitlines()[0] if str(err) else type(err).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit code. SIGTERM (what
    `kill`, systemd and ros2 launch send) stops a command as Ctrl-C does: what was recorded
    is written out (maps, places, the bag's metadata) before it exits with 130."""
    parser = build_parser()
    args = parser.parse_args(argv)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main_thread else None
    try:
        return int(args.func(args) or EXIT_OK)
    except KeyboardInterrupt:
        print("semantic-explorer: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except _KNOWN_ERRORS as err:
        print(f"semantic-explorer: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_ERROR
    finally:
        if previous is not None:  # a caller's own handler back in place (None: one set in C)
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
