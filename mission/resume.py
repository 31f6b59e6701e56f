"""Saving a mission's state after every place, and restoring it to continue (`run --resume`).

`DIR/state.npz` holds the occupancy log-odds exactly, the places' poses and distributions,
the path, the blacklist, the robot's pose and counters and the simulated time — everything
the tree and the report need to go on as if never stopped.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from behaviours import keys
from mapping.frontiers import Blacklist, BlacklistEntry
from mapping.geometry import GridGeometry, Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from mapping.semantic import PlaceObservation
from mapping.semantic_map import SemanticMapParams, build_semantic_map
from mission.errors import UsageError
from mission.outputs import PLACES_DIR

STATE_FILE = "state.npz"


@dataclass(frozen=True, eq=False)
class MissionState:
    """What `save_state` wrote."""

    grid: OccupancyGrid
    observations: tuple[PlaceObservation, ...]
    path: list[tuple[float, float]]
    start: Pose2D
    blacklist: Blacklist
    places: int
    pose: Pose2D
    time_s: float
    path_length_m: float
    collisions: int
    trace_times_s: list[float]
    trace_coverage: list[float]
    trace_path_m: list[float]


def save_state(
    out_dir: Path,
    blackboard: dict[str, Any],
    *,
    pose: Pose2D,
    time_s: float,
    path_length_m: float,
    collisions: int,
    trace: tuple[list[float], list[float], list[float]],
) -> None:
    """Write `out_dir/state.npz` atomically from a blackboard snapshot and the robot's state."""
    grid: OccupancyGrid = blackboard[keys.MAP_OCCUPANCY]
    semantic = blackboard.get(keys.MAP_SEMANTIC)
    obs = semantic.observations if semantic is not None else ()
    blacklist: Blacklist = blackboard.get(keys.EXPLORE_BLACKLIST) or Blacklist()
    start: Pose2D = blackboard[keys.MISSION_START]
    g = grid.geometry
    vouched = grid.vouched_log_odds  # None for a laser's grid: saved as an empty array
    tmp = out_dir / (STATE_FILE + ".tmp.npz")
    np.savez(
        tmp,
        log_odds=grid.log_odds,
        vouched_log_odds=vouched if vouched is not None else np.zeros((0, 0)),
        contacts=grid.contacts,
        geometry=np.array([g.resolution_m, g.origin_x_m, g.origin_y_m, g.width, g.height]),
        obs_pose=np.array([[o.pose.x_m, o.pose.y_m, o.pose.yaw_rad] for o in obs]).reshape(-1, 3),
        obs_p=np.array([o.probabilities for o in obs]).reshape(-1, 8),
        path=np.asarray(blackboard.get(keys.ROBOT_PATH) or [], dtype=np.float64).reshape(-1, 2),
        start=np.array([start.x_m, start.y_m, start.yaw_rad]),
        blacklist=np.array(
            [[e.x_m, e.y_m, e.expires_s, e.attempts] for e in blacklist.entries]
        ).reshape(-1, 4),
        blacklist_params=np.array([blacklist.radius_m, blacklist.expiry_s, blacklist.max_attempts]),
        places=np.array(blackboard.get(keys.PLACE_COUNT, 0)),
        robot=np.array([pose.x_m, pose.y_m, pose.yaw_rad, time_s, path_length_m, collisions]),
        trace=np.array(trace, dtype=np.float64).reshape(3, -1),
    )
    os.replace(tmp, out_dir / STATE_FILE)


def load_state(out_dir: Path, occupancy: OccupancyParams) -> MissionState:
    """Read `out_dir/state.npz`; UsageError naming the folder when it is missing or broken."""
    path = out_dir / STATE_FILE
    if not path.is_file():
        raise UsageError(f"--resume {str(out_dir)!r}: no {STATE_FILE} there (no place finished)")
    try:
        with np.load(path) as d:
            res, ox, oy, w, h = d["geometry"].tolist()
            geometry = GridGeometry(res, ox, oy, int(w), int(h))
            # checkpoints written before contacts were marked have none
            contacts = d["contacts"] if "contacts" in d.files else None
            # nor a vouched layer (empty when the grid had none: a laser's)
            vouched = d["vouched_log_odds"] if "vouched_log_odds" in d.files else None
            grid = OccupancyGrid(
                geometry,
                d["log_odds"],
                params=occupancy,
                grows=True,
                contacts=contacts,
                vouched_log_odds=vouched if vouched is not None and vouched.size else None,
            )
            observations = tuple(
                PlaceObservation(Pose2D(*p), prob)
                for p, prob in zip(d["obs_pose"].tolist(), d["obs_p"], strict=True)
            )
            radius, expiry, max_attempts = d["blacklist_params"].tolist()
            entries = tuple(
                BlacklistEntry(x, y, expires, int(attempts))
                for x, y, expires, attempts in d["blacklist"].tolist()
            )
            x, y, yaw, time_s, length, collisions = d["robot"].tolist()
            times, coverage, path_m = d["trace"].tolist()
            places = int(d["places"])
            _check_counts(out_dir, places, time_s, length, collisions)
            return MissionState(
                grid=grid,
                observations=observations,
                path=[(float(a), float(b)) for a, b in d["path"].tolist()],
                start=Pose2D(*d["start"].tolist()),
                blacklist=Blacklist(radius, expiry, entries, int(max_attempts)),
                places=places,
                pose=Pose2D(x, y, yaw),
                time_s=time_s,
                path_length_m=length,
                collisions=int(collisions),
                trace_times_s=times,
                trace_coverage=coverage,
                trace_path_m=path_m,
            )
    except (KeyError, ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
        # EOFError: an empty file; BadZipFile: a truncated one
        raise UsageError(f"--resume {str(out_dir)!r}: {STATE_FILE} is unreadable: {err}") from err


def _check_counts(
    out_dir: Path, places: int, time_s: float, length_m: float, collisions: float
) -> None:
    """ValueError unless the saved counts can be a mission's: none negative or NaN, and the
    last place they count is on disk (places/NNN)."""
    values = {"places": places, "time_s": time_s, "path_length_m": length_m}
    for name, value in {**values, "collisions": collisions}.items():
        if not value >= 0:  # NaN fails too
            raise ValueError(f"{name} {value} must be >= 0")
    if places > 0 and not (out_dir / PLACES_DIR / f"{places - 1:03d}").is_dir():
        raise ValueError(f"it counts {places} places, but {PLACES_DIR}/{places - 1:03d} is missing")


def blackboard_values(
    state: MissionState, semantic_params: SemanticMapParams | None = None
) -> dict[str, Any]:
    """The blackboard entries that put a fresh tree where the saved mission was (its semantic
    map rebuilt with `semantic_params`)."""
    return {
        keys.MAP_OCCUPANCY: state.grid,
        keys.MAP_SEMANTIC: build_semantic_map(state.grid, state.observations, semantic_params),
        keys.ROBOT_PATH: list(state.path),
        keys.MISSION_START: state.start,
        keys.EXPLORE_BLACKLIST: state.blacklist,
        keys.EXPLORE_GOAL: None,
        keys.PLACE_COUNT: state.places,
    }
