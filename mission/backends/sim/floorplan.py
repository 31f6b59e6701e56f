"""A world from a real floor plan: `NAME.png` (0.05 m/px occupancy image) and
`NAME_gt_segmentation.png` beside it (each white 8-connected region is one room; doorways
are closed by darker lines).

Rooms are exactly the ground-truth regions of at least `MIN_ROOM_AREA_M2`; the cells free in
the plan but not white in the ground truth that touch two rooms are the door lines, from
which the `Door`s come. Each room gets a category from its shape, size and doors plus the seed.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy import ndimage

from mapping.geometry import GridGeometry, Pose2D
from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.furnish import furnish_world
from mission.backends.sim.generator import pick_start
from mission.backends.sim.world import CELL_M, Door, Room, World, doorway_zone

WHITE_MIN = 250
"""Grey value from which a pixel counts as free (plan) or white (ground truth); the plans
use 255 or 254 for free space."""
MIN_ROOM_AREA_M2 = 1.0
"""Smaller white regions of the ground truth (scan specks outside the walls) are no rooms."""
WALL_REACH_M = 0.3
"""Outside cells within this distance of the floor become the building's outer walls [m]."""

_S8 = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class RoomShape:
    """Shape measures of one ground-truth room: area [m²], width [m] (2·area/perimeter),
    elongation (area / width², about length / width), the number of doors it has and the
    share of its floor in their doorway zones (`world.DOORWAY_RADIUS_M`, 0..1)."""

    room_id: int
    area_m2: float
    width_m: float
    elongation: float
    doors: int = 0
    door_zone_fraction: float = 0.0


def read_grey(path: Path, what: str) -> np.ndarray:
    """(H, W) uint8 grey image at `path`, row 0 at the top; WorldSpecError naming the file
    when it is missing or cannot be decoded."""
    if not path.is_file():
        raise WorldSpecError(f"{what} {str(path)!r} does not exist")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None or image.size == 0:
        raise WorldSpecError(f"{what} {str(path)!r} is not a readable image")
    return image


def gt_path_for(plan: Path) -> Path:
    """The ground-truth file beside a plan: `NAME_gt_segmentation.png`."""
    return plan.with_name(f"{plan.stem}_gt_segmentation.png")


def ground_truth_rooms(gt: np.ndarray) -> np.ndarray:
    """(H, W) int32 room ids (1..N, 0 = no room) of a ground-truth image (row 0 at the top):
    the white 8-connected regions of at least `MIN_ROOM_AREA_M2`, numbered in scan order."""
    labels, n = ndimage.label(gt >= WHITE_MIN, structure=_S8)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    keep = sizes >= MIN_ROOM_AREA_M2 / (CELL_M * CELL_M)
    keep[0] = False
    lut = np.zeros(n + 1, dtype=np.int32)
    lut[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
    return lut[labels]


def room_shapes(
    room_labels: np.ndarray, doors: Sequence[Door], door_zone: np.ndarray
) -> list[RoomShape]:
    """Shape measures of every room id in a (H, W) int32 label image, with the `doors` between
    the rooms and their (H, W) bool doorway zone (`world.doorway_zone`).

    The width is 2·area/perimeter (the strip width of a long room, half the side of a
    square one), so elongation is about length/width for strips and 4 for squares."""
    door_counts = Counter(room for door in doors for room in set(door.rooms))
    shapes = []
    for index, sl in enumerate(ndimage.find_objects(room_labels)):
        if sl is None:
            continue
        room = room_labels[sl] == index + 1
        cells = int(room.sum())
        in_zone = int(door_zone[sl][room].sum())
        mask = np.pad(room, 1)
        area = float(cells) * CELL_M * CELL_M
        # scanned walls are ragged: measure the perimeter of the smoothed outline
        mask = np.pad(mask, 4)
        mask = ndimage.binary_opening(ndimage.binary_closing(mask, _S8, 3), _S8, 2)
        edges = int((mask[1:] != mask[:-1]).sum() + (mask[:, 1:] != mask[:, :-1]).sum())
        width = 2.0 * area / max(edges * CELL_M, 1e-9)
        shapes.append(
            RoomShape(
                index + 1,
                area,
                width,
                area / max(width * width, 1e-9),
                door_counts[index + 1],
                in_zone / cells,
            )
        )
    return shapes


CORRIDOR_MAX_WIDTH_M = 3.2
"""The widest (2·area/perimeter) [m] an elongated room can be and still count as a corridor."""
HALLWAY_ELONGATION = 20.0
"""An elongation (area/width²) at which a room is a corridor whatever its width: no room of
that shape is a hall."""
PASSAGE_DOOR_ZONE_FRACTION = 0.5
"""A room with two doors or more whose doorway zones take at least this share of its floor is
a passage between rooms (a lobby, a vestibule, a wedge between two doors): a corridor. It has
no floor to hold an office's or a water room's furniture away from its doors."""


def is_passage(shape: RoomShape) -> bool:
    """Whether a room is a passage: two doors or more, and doorway zones over at least
    `PASSAGE_DOOR_ZONE_FRACTION` of its floor."""
    return shape.doors >= 2 and shape.door_zone_fraction >= PASSAGE_DOOR_ZONE_FRACTION


def assign_categories(shapes: list[RoomShape], rng: np.random.Generator) -> dict[int, str]:
    """A category per room id from its shape, size and doors, drawn with `rng`.

    Long and narrow rooms are corridors (and so is a network of wider hallways, elongation
    ≥ `HALLWAY_ELONGATION`, such as office_d's 352 m² at 3.2 m), and so are passages
    (`is_passage`); the largest other room is the great hall; one or two small ones are water
    rooms; medium ones laboratories or seminar rooms; the other small ones offices or study
    rooms.
    """
    cats: dict[int, str] = {}
    rest: list[RoomShape] = []
    for s in shapes:
        elongated = s.elongation >= 6.0 and s.area_m2 >= 8.0
        hallway = s.width_m <= CORRIDOR_MAX_WIDTH_M or s.elongation >= HALLWAY_ELONGATION
        if (elongated and hallway) or is_passage(s):
            cats[s.room_id] = "corridor"
        else:
            rest.append(s)
    if not rest:
        return cats
    rest.sort(key=lambda s: -s.area_m2)
    cats[rest[0].room_id] = "great_hall"
    others = rest[1:]
    if not others:
        return cats
    areas = np.array([s.area_m2 for s in others])
    small_cut = float(np.quantile(areas, 0.5)) if len(others) > 2 else float(areas.max()) + 1
    small = [s for s in others if s.area_m2 < small_cut and s.width_m >= 1.6]
    medium = [s for s in others if s.area_m2 >= small_cut]
    # one or two water rooms among the smallest rooms
    n_water = 1 if len(others) < 8 or rng.random() < 0.5 else 2
    pool = sorted(small or others, key=lambda s: s.area_m2)[: max(3, n_water)]
    for k in rng.permutation(len(pool))[:n_water]:
        cats[pool[int(k)].room_id] = "water_room"
    # a seminar room among the medium rooms, preferring compact ones
    free_medium = [s for s in medium if s.room_id not in cats]
    if free_medium:
        compact = sorted(free_medium, key=lambda s: s.elongation)[: max(1, len(free_medium) // 2)]
        cats[compact[int(rng.integers(len(compact)))].room_id] = "seminar_room"
    # a study room among the rest
    free = [s for s in others if s.room_id not in cats]
    if free:
        cats[free[int(rng.integers(len(free)))].room_id] = "study_room"
    for s in others:
        if s.room_id in cats:
            continue
        if s.area_m2 >= small_cut:
            cats[s.room_id] = (
                "laboratory"
                if rng.random() < 0.65
                else "seminar_room"
                if rng.random() < 0.2
                else "office"
            )
        else:
            cats[s.room_id] = "office" if rng.random() < 0.8 else "study_room"
    return cats


def _doors_from_lines(
    lines: np.ndarray, room_labels: np.ndarray, geometry: GridGeometry
) -> tuple[list[Door], np.ndarray]:
    """Doors from the door-line cells (row 0 at the smallest y), and the (H, W) bool mask of
    the lines that join at least two rooms."""
    labels, n = ndimage.label(lines, structure=_S8)
    used = np.zeros_like(lines)
    doors: list[Door] = []
    for index, sl in enumerate(ndimage.find_objects(labels)):
        if sl is None:
            continue
        r0, r1 = max(sl[0].start - 2, 0), min(sl[0].stop + 2, lines.shape[0])
        c0, c1 = max(sl[1].start - 2, 0), min(sl[1].stop + 2, lines.shape[1])
        mine = labels[r0:r1, c0:c1] == index + 1
        ring = ndimage.binary_dilation(mine, _S8) & ~mine
        touching = room_labels[r0:r1, c0:c1][ring]
        ids, counts = np.unique(touching[touching > 0], return_counts=True)
        if ids.size < 2:
            continue
        top = ids[np.argsort(-counts)[:2]]
        rows, cols = np.nonzero(mine)
        pts = geometry.cell_to_world(rows + r0, cols + c0)
        centre = pts.mean(axis=0)
        if len(pts) >= 2:
            cov = np.cov((pts - centre).T)
            evals, evecs = np.linalg.eigh(cov)
            axis = evecs[:, int(np.argmax(evals))]
        else:
            axis = np.array([1.0, 0.0])
        along = math.atan2(float(axis[1]), float(axis[0]))
        square = round(along / (math.pi / 2)) * (math.pi / 2)
        if abs(along - square) < math.radians(12.0):  # plans are drawn mostly axis-aligned
            along = square
            axis = np.array([math.cos(along), math.sin(along)])
        proj = (pts - centre) @ axis
        width = float(proj.max() - proj.min()) + CELL_M
        doors.append(
            Door(float(centre[0]), float(centre[1]), along, width, (int(top[0]), int(top[1])))
        )
        used[r0:r1, c0:c1] |= mine
    return doors, used


def build_floorplan(path: str | Path, seed: int = 0) -> World:
    """The furnished world of the floor plan at `path`; WorldSpecError naming the file when
    the plan or its ground truth is missing, unreadable or of another size."""
    plan_path = Path(path)
    if plan_path.suffix.lower() != ".png":
        raise WorldSpecError(f"floor plan {str(plan_path)!r} is not a .png file")
    plan_img = read_grey(plan_path, "floor plan")
    gt_file = gt_path_for(plan_path)
    gt_img = read_grey(gt_file, "ground truth")
    if gt_img.shape != plan_img.shape:
        raise WorldSpecError(
            f"ground truth {str(gt_file)!r} is {gt_img.shape[1]}x{gt_img.shape[0]} px but the "
            f"plan is {plan_img.shape[1]}x{plan_img.shape[0]} px"
        )
    # image row 0 is the top (largest y); the world grid's row 0 is the smallest y
    plan, gt = plan_img[::-1], gt_img[::-1]
    room_labels = ground_truth_rooms(gt)
    n_rooms = int(room_labels.max())
    if n_rooms == 0:
        raise WorldSpecError(f"ground truth {str(gt_file)!r} has no white room region")
    free = plan >= WHITE_MIN
    candidate_lines = free & (room_labels == 0) & (gt < WHITE_MIN)
    height, width = plan.shape
    geometry = GridGeometry(CELL_M, 0.0, 0.0, width, height)
    doors, openings = _doors_from_lines(candidate_lines, room_labels, geometry)
    floor = (room_labels > 0) | openings
    if floor[0].any() or floor[-1].any() or floor[:, 0].any() or floor[:, -1].any():
        raise WorldSpecError(
            f"floor plan {str(plan_path)!r} has floor on its edge: the building needs walls "
            "(or unknown grey) all round it"
        )
    # walls: every non-floor region enclosed by floor, plus a band of the outside around it
    not_floor = ~floor
    regions, _ = ndimage.label(not_floor, structure=_S8)
    border = np.unique(np.concatenate([regions[0], regions[-1], regions[:, 0], regions[:, -1]]))
    enclosed = not_floor & ~np.isin(regions, border[border > 0])
    near = ndimage.distance_transform_edt(~floor) * CELL_M <= WALL_REACH_M
    walls = enclosed | (not_floor & near)

    rng = np.random.default_rng(seed)
    door_zone = doorway_zone(geometry, room_labels, openings, doors)
    categories = assign_categories(room_shapes(room_labels, doors, door_zone), rng)
    ceiling = round(float(rng.uniform(2.6, 3.0)) / CELL_M) * CELL_M
    hall_ceiling = round(float(rng.uniform(3.6, 4.6)) / CELL_M) * CELL_M
    rooms = tuple(
        Room(i, categories[i], hall_ceiling if categories[i] == "great_hall" else ceiling)
        for i in range(1, n_rooms + 1)
    )
    furniture = furnish_world(geometry, walls, room_labels, rooms, doors, rng, None, openings)
    world = World(
        name=f"floorplan:{plan_path.stem}",
        geometry=geometry,
        walls=walls,
        room_labels=room_labels,
        rooms=rooms,
        doors=tuple(doors),
        furniture=furniture,
        start=Pose2D(0.0, 0.0, 0.0),
        seed=seed,
        wall_height_m=ceiling,
        openings=openings,
    )
    world.start = pick_start(world, rng, prefer="corridor")
    return world
