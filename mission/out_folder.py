"""A mission's output folder: whether it may take a new mission, and making it ready for one.

A folder holds a mission when its config.yaml is one that `run` wrote (its first line is
`mission.config.CONFIG_HEADER`'s). Another mission's places are never mixed into a new one,
and a folder that holds something else is never replaced.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from mission.errors import UsageError

if TYPE_CHECKING:
    from mission.app import SimMission


def holds_mission(out: Path) -> bool:
    """True when `out` is a mission's folder: its config.yaml is one that `run` wrote."""
    from mission.config import CONFIG_HEADER

    try:
        with (out / "config.yaml").open(encoding="utf-8") as f:
            return f.readline() == CONFIG_HEADER.splitlines(keepends=True)[0]
    except (OSError, UnicodeDecodeError):
        return False


def check_new_out(out: Path, overwrite: bool) -> None:
    """UsageError unless `out` can take a new mission: missing, empty, or (with `overwrite`) a
    mission's folder (`holds_mission`)."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {str(out)!r} is a file, not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return
    if not holds_mission(out):
        raise UsageError(f"--out {str(out)!r} is not empty and holds no mission: give a new folder")
    if not overwrite:
        raise UsageError(
            f"--out {str(out)!r} holds a mission: --resume {str(out)!r} continues it, "
            "--overwrite replaces it"
        )


def start_new_out(out: Path, mission: SimMission) -> None:
    """Make `out`, checked by `check_new_out`, ready for `mission`: an earlier mission there is
    removed, and the mission's config is written to `out/config.yaml` (so that `run --resume`
    can continue it)."""
    from mission.config import write_config_atomic

    if holds_mission(out):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    write_config_atomic(out / "config.yaml", mission)
