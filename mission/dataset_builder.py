"""Build a place data set in the simulator: N places per category over many buildings.

The plan (which building, where, which heading) is drawn up front in this process from one
seed, so the set is the same whatever the number of workers; worker processes (started with
`spawn`, each with its own renderer) only render and write places. Each place is written to a
hidden folder renamed into place when complete, and its manifest line is appended only then,
so an interrupted build keeps every finished place (`resume=True` continues it). Format: see
`perception.classifier.dataset`.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import shutil
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from mission.errors import MissionError
from perception.categories import CATEGORIES
from perception.classifier.dataset import MANIFEST

if TYPE_CHECKING:
    from mission.backends.sim.world import World

MIN_SEPARATION_M = 1.0
"""Least distance between two places of one building [m]."""
MIN_CATEGORY_CELLS = 40
"""A building offers a category only with at least this many reachable cells (0.1 m²)."""
DOORWAY_PLACE_RADIUS_M = 0.5
"""A `doorway` place stands within this distance of a door opening's centre [m]: in the door
or just in front of it, where the paper's doorway images are taken. (The world's doorway zone,
1 m either side, is what the mission's semantic map is scored against; a place near its rim
mostly sees the room it stands in, and a classifier cannot tell it from that room.)"""
PLACES_PER_TASK = 8
"""Places of one building rendered by one worker task (the world is built once per task run)."""
_BUILD_FILE = "build.json"
_PLAN_SUFFIXES = ("_furnitures", "_gt_segmentation")


class DatasetBuildError(MissionError):
    """A data set cannot be built as asked; the message names the offending value."""


@dataclass(frozen=True)
class Building:
    """A world to sample places in: a world spec and the seed that draws its furnishing."""

    spec: str
    seed: int

    @property
    def name(self) -> str:
        """Short name for the manifest: `office:SEED`, `office-narrow:SEED` or the plan's file
        stem with its seed."""
        kind, _, value = self.spec.partition(":")
        if kind == "floorplan":
            return f"{Path(value).stem}:{self.seed}"
        return self.spec


@dataclass(frozen=True)
class PlaceJob:
    """One place to render: its id, building, true category and room, pose [m, m, rad]."""

    place_id: str
    building: Building
    category: str
    room: int
    x_m: float
    y_m: float
    yaw_rad: float


@dataclass(frozen=True)
class BuildOptions:
    """What `build_dataset` makes; `floorplans` are plan PNGs (their `_gt_segmentation` beside)."""

    out_dir: Path
    per_category: int
    seed: int
    workers: int = 1
    buildings: int = 12
    floorplans: tuple[Path, ...] = ()
    plan_seeds: int = 1
    narrow_buildings: int = 0
    width: int = 320
    height: int = 240
    overwrite: bool = False
    resume: bool = False

    def identity(self) -> dict[str, object]:
        """The options that decide the content (written to build.json, checked on resume)."""
        return {
            "per_category": self.per_category,
            "seed": self.seed,
            "buildings": self.buildings,
            "floorplans": [str(p) for p in self.floorplans],
            "plan_seeds": self.plan_seeds,
            "narrow_buildings": self.narrow_buildings,
            "width": self.width,
            "height": self.height,
        }


def floorplans_in(source: str | Path) -> tuple[Path, ...]:
    """The floor plans named by `source`: a folder (its *.png without the _furnitures and
    _gt_segmentation files), one .png, or several separated by commas; `none` → ()."""
    text = str(source).strip()
    if text.lower() == "none":
        return ()
    plans: list[Path] = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        path = Path(part)
        if path.is_dir():
            found = sorted(p for p in path.glob("*.png") if not p.stem.endswith(_PLAN_SUFFIXES))
            if not found:
                raise DatasetBuildError(f"floor-plan folder {str(path)!r} holds no plan .png")
            plans += found
        elif path.is_file() and path.suffix.lower() == ".png":
            plans.append(path)
        else:
            raise DatasetBuildError(
                f"floor plans {part!r}: no such folder or .png file (or give 'none')"
            )
    return tuple(p.resolve() for p in plans)


def plan_buildings(
    seed: int,
    n_offices: int,
    floorplans: Sequence[Path],
    plan_seeds: int = 1,
    n_narrow: int = 0,
) -> list[Building]:
    """Generated offices `office:1000·seed + k` (k < n_offices), narrow ones
    `office-narrow:1000·seed + n_offices + k` (k < n_narrow), and each floor plan j drawn
    `plan_seeds` times, with seeds 1000·seed + 500 + plan_seeds·j + s (s < plan_seeds): every
    draw furnishes the plan and picks its rooms' categories anew, and two seeds never share a
    generated building or a plan draw."""
    if n_offices < 0 or n_offices >= 500:
        raise DatasetBuildError(f"--buildings {n_offices} must be in 0..499")
    if n_narrow < 0 or n_offices + n_narrow >= 500:
        raise DatasetBuildError(
            f"--narrow-buildings {n_narrow} must be >= 0 and --buildings + --narrow-buildings "
            f"at most 499 (--buildings {n_offices})"
        )
    if seed < 0:
        raise DatasetBuildError(f"--seed {seed} must be >= 0")
    if plan_seeds < 1 or plan_seeds * len(floorplans) > 500:
        raise DatasetBuildError(
            f"--plan-seeds {plan_seeds} must be >= 1 and at most 500 draws in all "
            f"({len(floorplans)} floor plans)"
        )
    offices = [Building(f"office:{1000 * seed + k}", 0) for k in range(n_offices)]
    offices += [
        Building(f"office-narrow:{1000 * seed + n_offices + k}", 0) for k in range(n_narrow)
    ]
    plans = [
        Building(f"floorplan:{p}", 1000 * seed + 500 + plan_seeds * j + s)
        for j, p in enumerate(floorplans)
        for s in range(plan_seeds)
    ]
    buildings = offices + plans
    if not buildings:
        raise DatasetBuildError(
            "no buildings: give --buildings or --narrow-buildings > 0 or some --floorplans"
        )
    return buildings


def load_building(building: Building) -> World:
    """The simulator World of a building."""
    from mission.backends.sim.worldspec import load_world

    return load_world(building.spec, seed=building.seed)


def _candidates(world: World) -> dict[int, dict[int, np.ndarray]]:
    """{category index: {room id: (K,) flat indices of reachable cells}}."""
    cats = world.category_map
    free = world.reachable_free
    in_door = _near_door_centres(world, DOORWAY_PLACE_RADIUS_M)
    doorway = CATEGORIES.index("doorway")
    out: dict[int, dict[int, np.ndarray]] = {}
    for c in range(len(CATEGORIES)):
        wanted = (cats == c) & free
        if c == doorway:
            wanted &= in_door
        cells = np.flatnonzero(wanted)
        if cells.size < MIN_CATEGORY_CELLS:
            continue
        rooms = world.room_labels.reshape(-1)[cells]
        out[c] = {int(r): cells[rooms == r] for r in np.unique(rooms)}
    return out


def _near_door_centres(world: World, radius_m: float) -> np.ndarray:
    """(H, W) bool: cells whose centre lies within `radius_m` [m] of a door opening's centre."""
    geo = world.geometry
    mask = np.zeros(geo.shape, dtype=bool)
    reach = int(math.ceil(radius_m / geo.resolution_m)) + 1
    for door in world.doors:
        row, col = (int(v) for v in geo.world_to_cell(door.x_m, door.y_m))
        r0, r1 = max(row - reach, 0), min(row + reach + 1, geo.height)
        c0, c1 = max(col - reach, 0), min(col + reach + 1, geo.width)
        if r0 >= r1 or c0 >= c1:
            continue
        rr, cc = np.mgrid[r0:r1, c0:c1]
        centres = geo.cell_to_world(rr, cc)
        dist = np.hypot(centres[..., 0] - door.x_m, centres[..., 1] - door.y_m)
        mask[r0:r1, c0:c1] |= dist <= radius_m
    return mask


def plan_places(
    buildings: Sequence[Building],
    worlds: Sequence[World],
    per_category: int,
    rng: np.random.Generator,
    min_separation_m: float = MIN_SEPARATION_M,
) -> list[PlaceJob]:
    """`per_category` places of each category, spread round-robin over the buildings that
    have it (a random room of the category, then a random reachable cell in it, a random
    heading), each at least `min_separation_m` from every other place of its building.

    Raises DatasetBuildError naming the category when the buildings cannot hold that many.
    """
    if per_category <= 0:
        raise DatasetBuildError(f"--per-category {per_category} must be > 0")
    candidates = [_candidates(w) for w in worlds]
    taken: list[list[tuple[float, float]]] = [[] for _ in worlds]
    jobs: list[PlaceJob] = []
    for c, category in enumerate(CATEGORIES):
        offering = [b for b in range(len(worlds)) if c in candidates[b]]
        count = 0
        while count < per_category:
            if not offering:
                raise DatasetBuildError(
                    f"the {len(buildings)} buildings hold only {count} places of category "
                    f"{category} at least {min_separation_m} m apart; ask for fewer per "
                    "category or more buildings"
                )
            for b in [int(i) for i in rng.permutation(offering)]:
                if count >= per_category:
                    break
                job = _draw_place(
                    worlds[b],
                    buildings[b],
                    candidates[b][c],
                    taken[b],
                    category,
                    f"{category}_{count:04d}",
                    rng,
                    min_separation_m,
                )
                if job is None:
                    offering.remove(b)
                    continue
                taken[b].append((job.x_m, job.y_m))
                jobs.append(job)
                count += 1
    return jobs


def _draw_place(
    world: World,
    building: Building,
    rooms: dict[int, np.ndarray],
    taken: list[tuple[float, float]],
    category: str,
    place_id: str,
    rng: np.random.Generator,
    min_separation_m: float,
    tries: int = 60,
) -> PlaceJob | None:
    from mission.backends.sim.errors import PositionError

    geo = world.geometry
    room_ids = sorted(rooms)
    for _ in range(tries):
        room = room_ids[int(rng.integers(len(room_ids)))]
        cells = rooms[room]
        cell = int(cells[int(rng.integers(cells.size))])
        row, col = divmod(cell, geo.shape[1])
        x, y = (float(v) for v in geo.cell_to_world(row, col))
        x += float(rng.uniform(-0.5, 0.5)) * geo.resolution_m
        y += float(rng.uniform(-0.5, 0.5)) * geo.resolution_m
        yaw = float(rng.uniform(-math.pi, math.pi))
        if any(math.hypot(x - px, y - py) < min_separation_m for px, py in taken):
            continue
        try:
            world.check_position(x, y)
            if world.category_at(x, y) != category:
                continue
        except PositionError:
            continue
        return PlaceJob(place_id, building, category, room, x, y, yaw)
    return None


# Rendering (runs in the worker processes, one worker or more: see _render_all)
_WORKER_STATE: dict[str, Any] = {}
"""Per-process renderer: the building it shows and its backend (EGL is per thread/process);
it is freed when its building changes or the worker process ends."""


def _backend_for(building: Building, width: int, height: int) -> Any:
    from mission.backends.sim.backend import SimBackend

    key = (building, width, height)
    if _WORKER_STATE.get("key") != key:
        old = _WORKER_STATE.pop("backend", None)
        if old is not None:
            old.close()
        _WORKER_STATE["backend"] = SimBackend(load_building(building), width=width, height=height)
        _WORKER_STATE["key"] = key
    return _WORKER_STATE["backend"]


def render_place(job: PlaceJob, out_dir: Path, width: int, height: int) -> dict[str, object]:
    """Render and write one place under `out_dir/places/<place_id>/`; returns its manifest
    record. The files go to a hidden folder that is renamed into place when complete."""
    from mission.backends.sim.capture import sweep, write_capture
    from perception.scan_merge import merge_scans
    from perception.stitching import stitch_views
    from perception.virtual_laser import VirtualLaser

    backend = _backend_for(job.building, width, height)
    capture = sweep(backend, job.x_m, job.y_m, job.yaw_rad)
    final = out_dir / "places" / job.place_id
    tmp = out_dir / "places" / f".{job.place_id}.tmp"
    if tmp.exists():
        shutil.rmtree(tmp)
    write_capture(capture, tmp)
    frame0 = capture.frames[0]
    panorama = stitch_views(
        [f.rgb for f in capture.frames], frame0.intrinsics, yaws_rad=capture.yaws_rad, mode="orb"
    )
    if not cv2.imwrite(str(tmp / "panorama.png"), cv2.cvtColor(panorama.image, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {tmp / 'panorama.png'}")
    laser = VirtualLaser(frame0.intrinsics, frame0.mount)
    scan = merge_scans([laser.scan(f.depth_m) for f in capture.frames], capture.yaws_rad)
    np.savez(
        tmp / "scan.npz",
        ranges=scan.ranges,
        angle_min=scan.angle_min,
        angle_increment=scan.angle_increment,
        range_min=scan.range_min,
        range_max=scan.range_max,
    )
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    rel = f"places/{job.place_id}"
    methods = [s.method for s in panorama.seams]
    return {
        "place_id": job.place_id,
        "category": job.category,
        "building": job.building.name,
        "world_spec": job.building.spec,
        "world_seed": job.building.seed,
        "room": job.room,
        "pose": {"x": job.x_m, "y": job.y_m, "yaw": job.yaw_rad},
        "views": [f"{rel}/view_{i}.png" for i in range(len(capture.frames))],
        "depths": [f"{rel}/depth_{i}.png" for i in range(len(capture.frames))],
        "yaws": list(capture.yaws_rad),
        "panorama": f"{rel}/panorama.png",
        "scan": f"{rel}/scan.npz",
        "stitch": {
            "methods": methods,
            "fallback_seams": panorama.n_fallback,
            "loop_residual_px": round(float(panorama.loop_residual_px), 3),
            "width_px": int(panorama.image.shape[1]),
            "height_px": int(panorama.image.shape[0]),
        },
    }


def _render_task(task: tuple[list[PlaceJob], Path, int, int]) -> list[dict[str, object]]:
    jobs, out_dir, width, height = task
    return [render_place(job, out_dir, width, height) for job in jobs]


def _worker_init(mujoco_gl: str) -> None:
    os.environ["MUJOCO_GL"] = mujoco_gl


def _tasks(jobs: Sequence[PlaceJob]) -> list[list[PlaceJob]]:
    by_building: dict[Building, list[PlaceJob]] = {}
    for job in jobs:
        by_building.setdefault(job.building, []).append(job)
    tasks = []
    for group in by_building.values():
        tasks += [
            list(group[i : i + PLACES_PER_TASK]) for i in range(0, len(group), PLACES_PER_TASK)
        ]
    # largest first so that the last tasks to finish are short
    return sorted(tasks, key=len, reverse=True)


def _prepare_out_dir(options: BuildOptions) -> set[str]:
    """Create or clear the output folder; returns the place ids already done (resume)."""
    out = options.out_dir
    if out.exists() and not out.is_dir():
        raise DatasetBuildError(f"--out {str(out)!r} exists and is not a folder")
    identity_file = out / _BUILD_FILE
    if out.is_dir() and any(out.iterdir()):
        if options.resume:
            if not identity_file.is_file():
                raise DatasetBuildError(f"--resume: {str(out)!r} has no {_BUILD_FILE}")
            try:
                old = json.loads(identity_file.read_text())
            except (OSError, ValueError) as err:
                raise DatasetBuildError(
                    f"--resume: {str(identity_file)!r} is unreadable: {err}"
                ) from err
            if not isinstance(old, dict):
                raise DatasetBuildError(f"--resume: {str(identity_file)!r} is not a JSON object")
            old.setdefault("narrow_buildings", 0)  # sets built before the option existed
            if old != options.identity():
                raise DatasetBuildError(
                    f"--resume: {str(out)!r} was built with other options {old}"
                )
            return _done_places(out)
        if not options.overwrite:
            raise DatasetBuildError(
                f"--out {str(out)!r} exists and is not empty; give --overwrite to replace it "
                "or --resume to continue it"
            )
        if not (identity_file.is_file() or (out / MANIFEST).is_file()):
            raise DatasetBuildError(
                f"--overwrite: {str(out)!r} holds no data set ({_BUILD_FILE} or {MANIFEST}); "
                "it is not replaced"
            )
        shutil.rmtree(out)
    (out / "places").mkdir(parents=True, exist_ok=True)
    identity_file.write_text(json.dumps(options.identity(), indent=2) + "\n")
    return set()


def _done_places(out: Path) -> set[str]:
    """Place ids of an interrupted build whose manifest line and every file it names are
    there; the manifest is rewritten with only those lines (a line cut by the interruption
    goes, and so does a place with a file missing: it is rendered again)."""
    manifest = out / MANIFEST
    if not manifest.is_file():
        return set()
    done: dict[str, str] = {}
    # a damaged line (bad bytes included) fails to parse, and its place is rendered again
    for line in manifest.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            record = json.loads(line)
            place_id = str(record["place_id"])
            files = [*record["views"], *record["depths"], record["panorama"], record["scan"]]
        except (json.JSONDecodeError, KeyError, TypeError):
            continue  # its place is rendered again
        if all((out / str(f)).is_file() for f in files):
            done[place_id] = line
    tmp = manifest.with_name(manifest.name + ".tmp")
    tmp.write_text("".join(line + "\n" for line in done.values()))
    os.replace(tmp, manifest)
    return set(done)


def build_dataset(
    options: BuildOptions, progress: Callable[[int, int], None] | None = None
) -> tuple[Path, list[PlaceJob]]:
    """Plan, render and write the data set; returns (manifest path, the places).

    `progress(done, total)` is called as places finish. The manifest is rewritten sorted by
    place id at the end, so it is byte-identical for any number of workers.
    """
    if options.per_category <= 0:
        raise DatasetBuildError(f"--per-category {options.per_category} must be > 0")
    if options.workers <= 0:
        raise DatasetBuildError(f"--workers {options.workers} must be > 0")
    if options.width < 32 or options.height < 24:
        raise DatasetBuildError(f"image size {options.width}x{options.height} is below 32x24")
    buildings = plan_buildings(
        options.seed,
        options.buildings,
        options.floorplans,
        options.plan_seeds,
        options.narrow_buildings,
    )
    done = _prepare_out_dir(options)
    worlds = [load_building(b) for b in buildings]
    rng = np.random.default_rng(np.random.SeedSequence([options.seed, 0x5E7]))
    jobs = plan_places(buildings, worlds, options.per_category, rng)
    del worlds
    todo = [job for job in jobs if job.place_id not in done]
    manifest = options.out_dir / MANIFEST
    total, finished = len(jobs), len(jobs) - len(todo)
    if progress:
        progress(finished, total)
    with manifest.open("a") as handle:
        for records in _render_all(todo, options):
            for record in records:
                handle.write(json.dumps(record) + "\n")
            handle.flush()
            finished += len(records)
            if progress:
                progress(finished, total)
    _sort_manifest(manifest)
    return manifest, jobs


def _render_all(
    todo: Sequence[PlaceJob], options: BuildOptions
) -> Iterator[list[dict[str, object]]]:
    """Render in `spawn` worker processes, even for one worker: the scene's rendering differs
    by a few grey levels between interpreters with different string-hash seeds, so every
    worker starts with PYTHONHASHSEED=0 and the images are the same on every run."""
    from mission.backends.sim.render_gl import choose_gl_backend

    backend = choose_gl_backend()
    tasks = [(t, options.out_dir, options.width, options.height) for t in _tasks(todo)]
    if not tasks:
        return
    ctx = multiprocessing.get_context("spawn")
    saved = os.environ.get("PYTHONHASHSEED")
    os.environ["PYTHONHASHSEED"] = "0"
    try:
        # An executor, not a Pool: a worker that dies (a crashed GL driver) fails the build
        # with BrokenProcessPool instead of hanging it.
        pool = ProcessPoolExecutor(
            min(options.workers, len(tasks)),
            mp_context=ctx,
            initializer=_worker_init,
            initargs=(backend,),
        )
    finally:
        if saved is None:
            del os.environ["PYTHONHASHSEED"]
        else:
            os.environ["PYTHONHASHSEED"] = saved
    with pool:
        futures = [pool.submit(_render_task, task) for task in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        except BrokenProcessPool as err:
            raise DatasetBuildError(f"a render worker died: {err}") from err
        finally:
            for future in futures:
                future.cancel()


def _sort_manifest(manifest: Path) -> None:
    lines = [line for line in manifest.read_text().splitlines() if line.strip()]
    records = {}
    for line in lines:
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        records[str(record["place_id"])] = line
    tmp = manifest.with_name(manifest.name + ".tmp")
    tmp.write_text("".join(records[k] + "\n" for k in sorted(records)))
    os.replace(tmp, manifest)


def summarise(jobs: Sequence[PlaceJob]) -> str:
    """One line: places, per category, buildings."""
    buildings = sorted({j.building.name for j in jobs})
    per = {c: sum(j.category == c for j in jobs) for c in CATEGORIES}
    return (
        f"{len(jobs)} places ({', '.join(f'{c} {n}' for c, n in per.items())}) "
        f"in {len(buildings)} buildings"
    )
