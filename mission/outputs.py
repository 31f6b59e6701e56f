"""The mission's files: every place as it is finished, the maps after every place, the final
report. Each file is written atomically (a temporary name, then a rename), so a crash or
Ctrl-C leaves every finished place and the latest maps intact; places are written on a
background thread (MissionOutputs), in the order they were finished.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Callable
from concurrent import futures
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from behaviours import keys
from behaviours.ports import ObservedPlace
from mapping.map_files import PNG_FAST, save_map
from mapping.occupancy import OccupancyGrid
from mapping.semantic_map import SemanticMap
from mapping.semantic_map_files import (
    render_semantic_map,
    save_semantic_map_json,
    save_semantic_map_png,
    semantic_map_document,
)
from perception.categories import CATEGORIES

PLACES_DIR = "places"


def write_json_atomic(path: Path, document: Any) -> None:
    """Write `document` as indented JSON to `path` via a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(document, indent=2))
    os.replace(tmp, path)


def _write_png(path: Path, image: np.ndarray) -> None:
    ok, data = cv2.imencode(".png", image, PNG_FAST)
    if not ok:
        raise OSError(f"could not encode {path}")
    path.write_bytes(data.tobytes())


def write_place(out_dir: Path, place: ObservedPlace) -> Path:
    """Write `places/NNN/` (views, depths in mm, panorama, place.json) and return it."""
    final = out_dir / PLACES_DIR / f"{place.index:03d}"
    tmp = final.with_name(final.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for i, frame in enumerate(place.views):
        _write_png(tmp / f"view_{i}.png", cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
        depth_mm = np.clip(np.round(frame.depth_m * 1000.0), 0, 65535).astype(np.uint16)
        _write_png(tmp / f"depth_{i}.png", depth_mm)
    _write_png(tmp / "panorama.png", cv2.cvtColor(place.panorama, cv2.COLOR_RGB2BGR))
    seams = getattr(place.stitch, "seams", ())
    document = {
        "index": place.index,
        "pose": {"x": place.pose.x_m, "y": place.pose.y_m, "yaw": place.pose.yaw_rad},
        "stamp_s": place.stamp_s,
        "label": place.label,
        "distribution": {c: float(p) for c, p in zip(CATEGORIES, place.probabilities, strict=True)},
        "seams": [
            {"method": s.method, "inliers": s.inliers, "dx_px": s.dx_px, "fallback": s.fallback}
            for s in seams
        ],
    }
    (tmp / "place.json").write_text(json.dumps(document, indent=2))
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return final


def write_maps(out_dir: Path, blackboard: dict[str, Any]) -> None:
    """map.yaml/.pgm/.png and semantic_map.png/.json from a blackboard snapshot; nothing
    while there is no grid, or it has no cell yet (a replay whose scans were all unusable)."""
    grid: OccupancyGrid | None = blackboard.get(keys.MAP_OCCUPANCY)
    if grid is None or grid.geometry.width == 0 or grid.geometry.height == 0:
        return
    save_map(grid, out_dir / "map.yaml")
    semantic: SemanticMap | None = blackboard.get(keys.MAP_SEMANTIC)
    if semantic is None or semantic.geometry != grid.geometry:
        return
    path = np.asarray(blackboard.get(keys.ROBOT_PATH) or np.zeros((0, 2)), dtype=np.float64)
    image = render_semantic_map(
        grid.free_mask(),
        grid.occupied_mask(),
        grid.geometry,
        semantic.rooms,
        semantic.beliefs,
        path_xy_m=path,
        categories=semantic.categories,
    )
    save_semantic_map_png(out_dir / "semantic_map.png", image)
    save_semantic_map_json(
        out_dir / "semantic_map.json",
        semantic_map_document(grid.geometry, semantic.rooms, semantic.beliefs),
    )


def mission_log(out_dir: Path, kind: str) -> logging.Logger:
    """The logger that appends to `out_dir/mission.log` (timestamped lines), one per folder
    and `kind` ("mission", "replay"); a second run into the same folder in this process
    replaces its handler instead of writing every line twice."""
    log = logging.getLogger(f"semantic_explorer.{kind}.{out_dir}")
    log.setLevel(logging.INFO)
    log.propagate = False
    for old in list(log.handlers):
        log.removeHandler(old)
        old.close()
    handler = logging.FileHandler(out_dir / "mission.log", mode="a")
    handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
    log.addHandler(handler)
    return log


def _frozen(blackboard: dict[str, object]) -> dict[str, Any]:
    """A copy of a blackboard snapshot that the running mission cannot change any more: the
    grid (updated in place every tick) and the path (appended to) are copied; the other
    values the writers read are replaced, not changed, by the behaviours."""
    frozen: dict[str, Any] = dict(blackboard)
    grid = frozen.get(keys.MAP_OCCUPANCY)
    if isinstance(grid, OccupancyGrid):
        frozen[keys.MAP_OCCUPANCY] = grid.copy()
    path = frozen.get(keys.ROBOT_PATH)
    if isinstance(path, list):
        frozen[keys.ROBOT_PATH] = list(path)
    return frozen


class MissionOutputs:
    """The Recorder of a run writing into `out_dir`; logs one line per place.

    The files are written on one background thread, place after place, so that the robot's
    loop does not wait for image encoding and the disk (0.1–0.2 s a place): `place_observed`
    copies what the mission still changes (the grid, the path), queues the place and
    returns. A place is counted at once; its files, the maps and the checkpoint follow in
    that order. A failed write is raised by the next `place_observed`, `flush` or
    `mission_finished`. Queued places are still written when the program stops on an
    exception or Ctrl-C (the thread is joined at exit), not when it is killed.

    `checkpoint(blackboard)`, when given, is called in the caller's thread with that copy and
    returns the function that saves the state, run after the place's files and maps (the
    mission saves its state there for `--resume`), or None. `places_before` counts the
    places of an interrupted run being resumed.
    """

    def __init__(
        self,
        out_dir: str | Path,
        log: logging.Logger,
        checkpoint: Callable[[dict[str, Any]], Callable[[], None] | None] | None = None,
        places_before: int = 0,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.log = log
        self.checkpoint = checkpoint
        self.places_before = places_before
        self.places: list[ObservedPlace] = []
        self.final_blackboard: dict[str, Any] | None = None
        self._writer = futures.ThreadPoolExecutor(1, thread_name_prefix="mission-outputs")
        self._queued: list[futures.Future[None]] = []

    @property
    def place_count(self) -> int:
        """Places finished in this run and the runs it resumes."""
        return self.places_before + len(self.places)

    def place_observed(self, place: ObservedPlace, blackboard: dict[str, object]) -> None:
        self._raise_failed()
        frozen = _frozen(blackboard)
        save_state = self.checkpoint(frozen) if self.checkpoint is not None else None
        self.places.append(place)
        self._queued.append(self._writer.submit(self._write, place, frozen, save_state))

    def _write(
        self,
        place: ObservedPlace,
        blackboard: dict[str, Any],
        save_state: Callable[[], None] | None,
    ) -> None:
        write_place(self.out_dir, place)
        write_maps(self.out_dir, blackboard)
        if save_state is not None:
            save_state()
        p = float(np.max(place.probabilities))
        self.log.info(
            "place %03d at (%.2f, %.2f): %s (p = %.2f)",
            place.index,
            place.pose.x_m,
            place.pose.y_m,
            place.label,
            p,
        )

    def wait(self) -> None:
        """Wait until every queued place is written (a failed write is raised later)."""
        futures.wait(self._queued)

    def flush(self) -> None:
        """Wait until every queued place is written; raise the first failed write."""
        self.wait()
        self._raise_failed()

    def _raise_failed(self) -> None:
        """Raise the error of the first finished write that failed, as an OSError naming the
        folder (forgetting the finished ones)."""
        pending: list[futures.Future[None]] = []
        failed: BaseException | None = None
        for future in self._queued:  # each looked at once: it may finish meanwhile
            if not future.done():
                pending.append(future)
            elif failed is None:
                failed = future.exception()
        self._queued = pending
        if failed is not None:
            raise OSError(f"writing a place into {self.out_dir} failed: {failed}") from failed

    def mission_finished(self, blackboard: dict[str, object]) -> None:
        self.flush()
        self.final_blackboard = dict(blackboard)
        write_maps(self.out_dir, self.final_blackboard)
