"""The furniture of one room by its category (office, laboratory, seminar room, study room,
water room, great hall, corridor) and the wall detail every category shares."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mission.backends.sim import furniture as pieces
from mission.backends.sim.room_placer import RoomPlacer, Side, sides_of
from mission.backends.sim.world import ROBOT_HEIGHT_M, Door, Primitive

SIGNATURE_GROUPS: dict[str, set[str]] = {
    "office": {"desk"},
    "laboratory": {"lab_bench", "fume_hood"},
    "seminar_room": {"seat"},
    "study_room": {"bookshelf", "carrel"},
    "water_room": {"toilet_stall", "washbasin", "kitchen_counter"},
    "great_hall": {"pillar", "reception_desk", "bench"},
}
"""The pieces that tell a room's category: a room whose category furnishing placed none of
them gets free-standing ones (`RoomFurnisher.free_standing`)."""


class RoomFurnisher:
    """Furnishes one room of a category into a `RoomPlacer`."""

    def __init__(
        self,
        placer: RoomPlacer,
        rect: tuple[float, float, float, float],
        wall_sides: list[Side],
        doors: list[Door],
        ceiling_m: float,
        rng: np.random.Generator,
        walls: np.ndarray | None = None,
        exterior: Callable[[Side], bool] | None = None,
    ) -> None:
        self.p = placer
        self.rect = rect
        self.sides = wall_sides
        self.doors = doors
        self.ceiling_m = ceiling_m
        self.rng = rng
        self.walls = walls  # (h, w) bool walls on the placer's crop
        self.exterior: Callable[[Side], bool] = exterior or (lambda side: False)
        self.wall_offset_m = 0.0  # what wall-mounted pieces stand off the wall (tiles) [m]

    def _put(
        self,
        piece: tuple[list[pieces.Local], float, float],
        x: float,
        y: float,
        yaw: float,
        group: str,
        check_flow: bool = True,
    ) -> bool:
        """Place one piece at (x, y) [m] facing `yaw` [rad]; whether it was kept."""
        return self.p.try_place(pieces.to_world(piece[0], x, y, yaw, group), check_flow)

    def along_wall(
        self,
        make: pieces.Maker,
        group: str,
        count: int,
        gap_m: float = 0.02,
        spacing_m: tuple[float, float] = (0.1, 0.6),
        sides: list[Side] | None = None,
    ) -> int:
        """Put up to `count` pieces from `make(rng)` with their backs against wall sides."""
        placed = 0
        sides = list(sides if sides is not None else self.sides)
        sides = [sides[int(i)] for i in self.rng.permutation(len(sides))]
        for side in sides:
            pos = float(self.rng.uniform(0.1, 0.8))
            while placed < count:
                piece = make(self.rng)
                _, d, w = piece
                if pos + w > side.length_m - 0.05:
                    break
                x, y = side.point(pos + w / 2, d / 2 + gap_m)
                if self._put(piece, x, y, side.facing_rad, group):
                    placed += 1
                    pos += w + float(self.rng.uniform(*spacing_m))
                else:
                    pos += 0.3
            if placed >= count:
                break
        return placed

    def scatter(
        self, make: pieces.Maker, group: str, count: int, margin_m: float, tries: int = 40
    ) -> int:
        """Put up to `count` pieces at random free spots at least `margin_m` from walls."""
        placed = 0
        x0, y0, x1, y1 = self.rect
        for _ in range(tries):
            if placed >= count or x1 - x0 < 2 * margin_m or y1 - y0 < 2 * margin_m:
                break
            x = float(self.rng.uniform(x0 + margin_m, x1 - margin_m))
            y = float(self.rng.uniform(y0 + margin_m, y1 - margin_m))
            yaw = float(self.rng.integers(4)) * math.pi / 2
            if self._put(make(self.rng), x, y, yaw, group):
                placed += 1
        return placed

    # -- shared wall detail --------------------------------------------------------------------
    # Every category gets the same kinds of wall detail at the same rates, so none is told by
    # it; it gives a feature matcher corners on every stretch of wall.

    def _wall_runs(self, side: Side, min_m: float = 0.3) -> list[tuple[float, float]]:
        """Stretches (from, to) [m] along `side` with solid wall behind and no door near."""
        step = 0.05
        n = int(side.length_m / step)
        if n < 2 or self.walls is None:
            return []
        along = (np.arange(n) + 0.5) * step
        pts = np.array([side.point(a, -0.08) for a in along])
        rc = self.p.geometry.world_to_cell(pts[:, 0], pts[:, 1])
        inside = self.p.geometry.contains(rc[:, 0], rc[:, 1])
        solid = np.zeros(n, dtype=bool)
        solid[inside] = self.walls[rc[inside, 0], rc[inside, 1]]
        for d in self.doors:
            dist = np.hypot(pts[:, 0] - d.x_m, pts[:, 1] - d.y_m)
            solid &= dist > d.width_m / 2 + 0.15
        runs = []
        k = 0
        while k < n:
            if not solid[k]:
                k += 1
                continue
            j = k
            while j < n and solid[j]:
                j += 1
            if (j - k) * step - 0.04 >= min_m:  # the run as returned, 2 cm in at each end
                runs.append((k * step + 0.02, j * step - 0.02))
            k = j
        return runs

    def _mount(
        self,
        side: Side,
        along_m: float,
        parts: list[pieces.Local],
        group: str,
        margin_m: float = 0.15,
    ) -> bool:
        """Hang `parts` (backs at local x = 0) on `side` at `along_m` [m] if nothing is near."""
        x, y = side.point(along_m, self.wall_offset_m)
        prims = pieces.to_world(parts, x, y, side.facing_rad, group)
        if not self.p.is_free(prims, margin_m):
            return False
        if any(p.bottom_m < ROBOT_HEIGHT_M for p in prims):
            return self.p.try_place_flat(prims)
        self.p.placed += prims
        return True

    def wall_detail(self) -> None:
        """Skirting, sockets, windows with radiators on outside walls, pictures, a switch and a
        sign by each door, a fire extinguisher, and the ceiling lights."""
        rng = self.rng
        for side in self.sides:
            exterior = self.exterior(side)
            for a, b in self._wall_runs(side):
                # skirting board along the whole stretch (hidden where furniture stands)
                x, y = side.point((a + b) / 2, self.wall_offset_m)
                skirting = [pieces.decor_box(0.0, 0.0, b - a, 0.08, 0.015, "skirting")]
                self.p.try_place_flat(pieces.to_world(skirting, x, y, side.facing_rad, "skirting"))
                pos = a + float(rng.uniform(0.2, 1.2))
                while pos < b - 0.2:  # sockets low on the wall
                    socket = [pieces.decor_box(0.0, 0.25, 0.16, 0.08, 0.015, "socket")]
                    self._mount(side, pos, socket, "socket", margin_m=0.02)
                    pos += float(rng.uniform(1.8, 3.6))
                pos = a + float(rng.uniform(0.4, 1.5))
                while pos < b - 0.5:
                    if exterior and rng.random() < 0.75:  # a window with a radiator below
                        w = min(pieces.rounded_size(rng, 1.0, 1.8), b - pos - 0.1)
                        if w >= 0.8 and self._window(side, pos + w / 2, w):
                            pos += w + float(rng.uniform(0.6, 1.6))
                            continue
                    w = pieces.rounded_size(rng, 0.4, 0.9)
                    if pos + w < b and rng.random() < 0.6:
                        self._picture(side, pos + w / 2, w)
                    pos += w + float(rng.uniform(1.0, 3.0))
        for door in self.doors:
            self._door_plates(door)
        if self.sides and rng.random() < 0.5:
            side = self.sides[int(rng.integers(len(self.sides)))]
            runs = self._wall_runs(side, 0.6)
            if runs:
                a, b = runs[int(rng.integers(len(runs)))]
                self._extinguisher(side, float(rng.uniform(a + 0.3, b - 0.3)))
        self._ceiling_lights()

    def _window(self, side: Side, along_m: float, w: float) -> bool:
        """A window `w` [m] wide at `along_m` [m] on `side`, a radiator below; whether it fits."""
        z0, h = 0.9, min(1.35, self.ceiling_m - 1.25)
        parts = [
            pieces.decor_box(0.0, z0, w, h, 0.01, "window"),
            pieces.decor_box(0.0, z0 - 0.06, w + 0.1, 0.06, 0.08, "window_frame"),  # sill
            pieces.decor_box(0.0, z0 + h, w + 0.1, 0.06, 0.04, "window_frame"),
            pieces.decor_box(0.0, z0, 0.05, h, 0.04, "window_frame", -w / 2 - 0.025),
            pieces.decor_box(0.0, z0, 0.05, h, 0.04, "window_frame", w / 2 + 0.025),
            pieces.decor_box(0.0, z0, 0.04, h, 0.03, "window_frame"),  # mullion
        ]
        if not self._mount(side, along_m, parts, "window", margin_m=0.2):
            return False
        radiator = [
            pieces.decor_box(0.0, 0.12, w * 0.8, 0.6, 0.1, "radiator"),
            pieces.decor_box(0.0, 0.02, 0.04, 0.1, 0.05, "metal", -w * 0.35),
            pieces.decor_box(0.0, 0.02, 0.04, 0.1, 0.05, "metal", w * 0.35),
        ]
        x, y = side.point(along_m, self.wall_offset_m + 0.03)
        prims = pieces.to_world(radiator, x, y, side.facing_rad, "radiator")
        if self.p.is_free(prims, 0.05):
            self.p.try_place(prims)
        return True

    def _picture(self, side: Side, along_m: float, w: float) -> bool:
        """A framed poster `w` [m] wide at `along_m` [m] on `side`; whether it fits."""
        rng = self.rng
        h = round(w * float(rng.uniform(0.7, 1.4)), 2)
        z0 = float(rng.uniform(1.15, 1.45))
        if z0 + h > self.ceiling_m - 0.3:
            return False
        poster = pieces.pick(rng, ("poster_a", "poster_b", "poster_c", "poster_d"))
        parts = [
            pieces.decor_box(0.0, z0 - 0.03, w + 0.06, h + 0.06, 0.02, "picture_frame"),
            pieces.decor_box(0.02, z0, w, h, 0.003, poster),
        ]
        return self._mount(side, along_m, parts, "picture")

    def _door_plates(self, door: Door) -> None:
        """A light switch beside a door on this room's side, and a name sign on the other."""
        ux, uy = math.cos(door.along_rad), math.sin(door.along_rad)
        nx, ny = -uy, ux
        geo, floor = self.p.geometry, self.p.floor
        for sign in (1.0, -1.0):
            for k in range(1, 12):  # the first floor cell of this room in front of the door
                x, y = door.x_m + sign * nx * k * 0.05, door.y_m + sign * ny * k * 0.05
                row, col = (int(v) for v in geo.world_to_cell(x, y))
                if bool(geo.contains(row, col)) and floor[row, col]:
                    break
            else:
                continue
            face = (k - 0.5) * 0.05
            facing = math.atan2(sign * ny, sign * nx)
            for end, _z0, parts, group in (
                (
                    1.0,
                    1.05,
                    [pieces.decor_box(0.0, 1.05, 0.08, 0.08, 0.012, "plastic_white")],
                    "switch",
                ),
                (
                    -1.0,
                    1.45,
                    [pieces.decor_box(0.0, 1.45, 0.3, 0.2, 0.01, "sign")],
                    "door_sign",
                ),
            ):
                off = door.width_m / 2 + 0.25
                wx = door.x_m + sign * nx * face + end * ux * off
                wy = door.y_m + sign * ny * face + end * uy * off
                behind_r, behind_c = (
                    int(v) for v in geo.world_to_cell(wx - sign * nx * 0.08, wy - sign * ny * 0.08)
                )
                if not (
                    bool(geo.contains(behind_r, behind_c))
                    and self.walls is not None
                    and self.walls[behind_r, behind_c]
                ):
                    continue
                prims = pieces.to_world(parts, wx, wy, facing, group)
                if self.p.is_free(prims, 0.05):
                    self.p.placed += prims
            return

    def _extinguisher(self, side: Side, along_m: float) -> bool:
        """A fire extinguisher with its sign at `along_m` [m] on `side`; whether it fits."""
        parts = [
            pieces.cylinder(0.11, 0.0, 0.12, 0.08, 0.5, "red"),
            pieces.cylinder(0.11, 0.0, 0.62, 0.03, 0.08, "metal_dark"),
            pieces.box(0.15, 0.04, 0.5, 0.1, 0.02, 0.03, "plastic_black"),
            pieces.decor_box(0.0, 0.9, 0.15, 0.15, 0.005, "sign"),
        ]
        x, y = side.point(along_m, self.wall_offset_m)
        prims = pieces.to_world(parts, x, y, side.facing_rad, "fire_extinguisher")
        return self.p.is_free(prims, 0.1) and self.p.try_place(prims)

    def _ceiling_lights(self) -> None:
        """Light panels on a regular grid under the ceiling."""
        x0, y0, x1, y1 = self.rect
        pitch = 2.4 if self.ceiling_m < 3.2 else 3.6
        nx, ny = max(int((x1 - x0) / pitch), 1), max(int((y1 - y0) / pitch), 1)
        for i in range(nx):
            for j in range(ny):
                x = x0 + (i + 0.5) * (x1 - x0) / nx
                y = y0 + (j + 0.5) * (y1 - y0) / ny
                panel = pieces.to_world(
                    [
                        pieces.box(0.0, 0.0, self.ceiling_m - 0.03, 0.6, 0.6, 0.03, "light_panel"),
                    ],
                    x,
                    y,
                    0.0,
                    "ceiling_light",
                )
                if self.p.is_free(panel, 0.0):
                    self.p.placed += panel

    # -- categories ----------------------------------------------------------------------------

    def office(self) -> None:
        """A board on the longest wall, then desks with chairs, filing cabinets and shelves."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        area = (x1 - x0) * (y1 - y0)
        desks = max(1, min(6, int(area / float(rng.uniform(5.0, 9.0)))))
        fabric = pieces.pick(rng, ("fabric_blue", "fabric_grey", "fabric_red"))
        # a whiteboard or pin board first, on the longest wall, above where desks will stand
        if self.sides:
            side = max(self.sides, key=lambda s: s.length_m)
            kind = "whiteboard" if rng.random() < 0.5 else "notice_board"
            bw = min(side.length_m * 0.5, pieces.rounded_size(rng, 1.2, 2.0))
            bx, by = side.point(side.length_m * float(rng.uniform(0.3, 0.7)), 0.02)
            board = pieces.wall_board(rng, kind, bw)
            lifted = [
                (sh, (cx, cy, cz + 0.35), hs, yw, m) for sh, (cx, cy, cz), hs, yw, m in board[0]
            ]
            self._put((lifted, board[1], board[2]), bx, by, side.facing_rad, kind)
        sides = sorted(self.sides, key=lambda s: -s.length_m)
        n = 0
        for side in sides:
            pos = float(rng.uniform(0.15, 0.6))
            while n < desks:
                desk = pieces.desk(rng, with_monitor=True)
                _, d, w = desk
                if pos + w > side.length_m - 0.1:
                    break
                parts = list(desk[0])
                parts += pieces.lamp(-d / 2 + 0.12, w / 2 - 0.15, 0.74, "desk")
                parts.append(pieces.box(-0.05, -w / 2 + 0.2, 0.0, 0.45, 0.2, 0.45, "plastic_black"))
                x, y = side.point(pos + w / 2, d / 2 + 0.02)
                chair = pieces.office_chair(rng, fabric)
                cx, cy = side.point(pos + w / 2 + float(rng.uniform(-0.2, 0.2)), d + 0.3)
                prims = pieces.to_world(parts, x, y, side.facing_rad, "desk") + pieces.to_world(
                    chair[0],
                    cx,
                    cy,
                    side.facing_rad + math.pi + float(rng.uniform(-0.4, 0.4)),
                    "chair",
                )
                if self.p.try_place(prims):
                    n += 1
                    pos += w + float(rng.uniform(0.1, 0.5))
                else:
                    pos += 0.3
            if n >= desks:
                break
        self.along_wall(pieces.filing_cabinet, "filing_cabinet", int(rng.integers(1, 4)))
        if rng.random() < 0.5:
            self.along_wall(pieces.cabinet, "cabinet", 1)
        if rng.random() < 0.6:  # a low shelf, not a library
            self.along_wall(
                lambda r: pieces.shelf_unit(r, pieces.rounded_size(r, 0.8, 1.2)), "bookshelf", 1
            )
        if rng.random() < 0.5:
            self.along_wall(pieces.plant, "plant", 1)
        self.along_wall(pieces.waste_bin, "bin", 1)

    def laboratory(self) -> None:
        """Fume hoods and benches along the walls, an island bench in a wide room, stools, racks."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        self.along_wall(pieces.fume_hood, "fume_hood", 1 if rng.random() < 0.7 else 2)
        benches = int(rng.integers(2, 5))
        self.along_wall(
            lambda r: pieces.lab_bench(r, pieces.rounded_size(r, 1.6, 3.0)), "lab_bench", benches
        )
        short = min(x1 - x0, y1 - y0)
        if short >= 5.2:  # an island bench down the middle, with aisles on both sides
            along_x = (x1 - x0) >= (y1 - y0)
            length = (max(x1 - x0, y1 - y0)) * float(rng.uniform(0.35, 0.55))
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            self._put(
                pieces.lab_bench(rng, round(length, 1)),
                cx,
                cy,
                math.pi / 2 if along_x else 0.0,
                "lab_bench",
            )
        self.along_wall(pieces.instrument_shelf, "instrument_shelf", int(rng.integers(1, 3)))
        # stools at the benches
        benches_placed = [
            q for q in self.p.placed if q.group == "lab_bench" and q.half_size_m[2] > 0.4
        ]
        for bench in benches_placed[:6]:
            yaw = bench.yaw_rad
            c, s = math.cos(yaw), math.sin(yaw)
            hx, hy = bench.half_size_m[0], bench.half_size_m[1]
            for k in range(max(1, int(hy * 2 / 1.0))):
                t = -hy + (k + 0.5) * (2 * hy) / max(1, int(hy * 2 / 1.0))
                for front in (1.0, -1.0):
                    lx = front * (hx + 0.3)
                    x = bench.center_m[0] + c * lx - s * t
                    y = bench.center_m[1] + s * lx + c * t
                    if self._put(pieces.stool(rng), x, y, 0.0, "stool"):
                        break
        self.along_wall(pieces.waste_bin, "bin", 1)

    def seminar_room(self) -> None:
        """A screen or whiteboard on the wall farthest from the doors, rows of seats facing it."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect

        # the front is the wall side farthest from the doors (or a long side otherwise)
        def door_dist(side: Side) -> float:
            mx, my = side.point(side.length_m / 2, 0.0)
            return min((math.hypot(d.x_m - mx, d.y_m - my) for d in self.doors), default=0.0)

        front = (
            max(self.sides, key=lambda s: (door_dist(s), s.length_m))
            if self.sides
            else sides_of(self.rect)[0]
        )
        kind = "screen" if rng.random() < 0.6 else "whiteboard"
        board_w = min(front.length_m * 0.6, pieces.rounded_size(rng, 1.8, 3.0))
        bx, by = front.point(front.length_m / 2, 0.02)
        self._put(pieces.wall_board(rng, kind, board_w), bx, by, front.facing_rad, kind)
        if kind == "screen" and rng.random() < 0.6:
            wx, wy = front.point(front.length_m * 0.15 + 0.6, 0.02)
            self._put(
                pieces.wall_board(rng, "whiteboard", 1.2), wx, wy, front.facing_rad, "whiteboard"
            )
        lx, ly = front.point(front.length_m * float(rng.choice([0.15, 0.85])), 0.9)
        self._put(
            (
                [
                    pieces.box(
                        0.0, 0.0, 0.0, 0.45, 0.6, 1.1, pieces.pick(rng, ("wood_dark", "wood_light"))
                    )
                ],
                0.45,
                0.6,
            ),
            lx,
            ly,
            front.facing_rad + math.pi,
            "lectern",
        )
        with_tables = rng.random() < 0.7
        fabric = pieces.pick(rng, ("fabric_blue", "fabric_red", "fabric_grey"))
        pitch = (
            pieces.rounded_size(rng, 1.0, 1.25)
            if with_tables
            else pieces.rounded_size(rng, 0.85, 1.0)
        )
        depth = 2.2
        aisle = pieces.rounded_size(rng, 1.1, 1.4)
        span = front.length_m - 0.9  # leave a side aisle of ~0.9 m at one end
        depth_limit = (y1 - y0) if front.name in ("S", "N") else (x1 - x0)
        rows = 0
        while depth + 0.6 < depth_limit - 0.9 and rows < 12:
            pos = 0.45
            while pos + 1.2 <= span:
                block = min(span - pos, pieces.rounded_size(rng, 2.4, 4.2))
                seats = max(1, int(block / 0.6))
                block = seats * 0.6
                cx, cy = front.point(pos + block / 2, depth)
                prims: list[Primitive] = []
                if with_tables:
                    tx, ty = front.point(pos + block / 2, depth - 0.4)
                    prims += pieces.to_world(
                        pieces.table(rng, block, 0.5)[0], tx, ty, front.facing_rad, "table"
                    )
                for k in range(seats):
                    sx, sy = front.point(pos + 0.3 + 0.6 * k, depth)
                    prims += pieces.to_world(
                        pieces.chair(rng, fabric)[0], sx, sy, front.facing_rad + math.pi, "seat"
                    )
                self.p.try_place(prims)
                pos += block + aisle
            depth += pitch
            rows += 1
        self.along_wall(pieces.waste_bin, "bin", 1)

    def study_room(self) -> None:
        """Carrels along the longest wall, full bookshelves along the others, tables with chairs."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        wood = pieces.pick(rng, ("wood_light", "wood_dark"))
        # carrels along the longest wall, then tall full bookshelves lining the other walls
        sides = sorted(self.sides, key=lambda s: -s.length_m)
        if sides:
            self.along_wall(
                lambda r: pieces.carrel(r, wood),
                "carrel",
                int(rng.integers(2, 6)),
                gap_m=0.02,
                spacing_m=(0.0, 0.05),
                sides=[sides[0]],
            )
        self.along_wall(
            lambda r: pieces.bookshelf(
                r, height_m=pieces.rounded_size(r, 1.9, 2.3), fill=(0.85, 1.0)
            ),
            "bookshelf",
            40,
            gap_m=0.02,
            spacing_m=(0.0, 0.05),
            sides=sides[1:] or sides,
        )
        area = (x1 - x0) * (y1 - y0)
        tables = max(1, min(4, int(area / 10.0)))
        for _ in range(tables * 8):
            if tables <= 0:
                break
            w, d = pieces.rounded_size(rng, 1.8, 3.0), pieces.rounded_size(rng, 1.0, 1.2)
            margin = d / 2 + 0.75
            if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
                w, d, margin = 1.4, 0.9, 0.45 + 0.75
                if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
                    break
            x = float(rng.uniform(x0 + margin, x1 - margin))
            y = float(rng.uniform(y0 + margin, y1 - margin))
            yaw = 0.0 if rng.random() < 0.5 else math.pi / 2
            parts = pieces.table(rng, w, d)[0]
            for k in range(max(1, int(w / 1.2))):  # reading lamps down the middle
                ly = -w / 2 + (k + 0.5) * w / max(1, int(w / 1.2))
                parts += pieces.lamp(0.0, ly, 0.74, "reading")
                parts.append(pieces.box(0.15, ly + 0.3, 0.74, 0.22, 0.3, 0.03, "books"))
            prims = pieces.to_world(parts, x, y, yaw, "table")
            per_side = max(2, int(w / 0.6))
            c, s = math.cos(yaw), math.sin(yaw)
            for side in (-1.0, 1.0):
                for k in range(per_side):
                    ly = -w / 2 + (k + 0.5) * w / per_side
                    lx = side * (d / 2 + 0.12)
                    prims += pieces.to_world(
                        pieces.wood_chair(rng, wood)[0],
                        x + c * lx - s * ly,
                        y + s * lx + c * ly,
                        yaw + (math.pi if side > 0 else 0.0),
                        "chair",
                    )
            if self.p.try_place(prims):
                tables -= 1

    def water_room(self) -> None:
        """A washroom or a kitchenette, one of the two at random."""
        if self.rng.random() < 0.5:
            self.washroom()
        else:
            self.kitchenette()

    def _tile_walls(self, height_m: float) -> None:
        """Tiles on every stretch of wall up to `height_m` [m], in panels of about a metre."""
        for side in self.sides:
            for a, b in self._wall_runs(side):
                panels = max(1, int(round((b - a) / 1.0)))
                pw = (b - a) / panels
                for k in range(panels):
                    x, y = side.point(a + (k + 0.5) * pw, 0.0)
                    tile = [pieces.decor_box(0.0, 0.0, pw, height_m, 0.012, "tiles")]
                    self.p.try_place_flat(pieces.to_world(tile, x, y, side.facing_rad, "tiles"))
        self.wall_offset_m = 0.012

    def _far_side(self) -> list[Side]:
        """Wall sides ordered from the farthest from the doors to the nearest."""

        def door_dist(side: Side) -> float:
            mx, my = side.point(side.length_m / 2, 0.0)
            return min((math.hypot(d.x_m - mx, d.y_m - my) for d in self.doors), default=0.0)

        return sorted(self.sides, key=lambda s: -door_dist(s))

    def washroom(self) -> None:
        """Tiled walls, toilet stalls against the far wall, washbasins, a hand dryer, towels."""
        rng = self.rng
        self._tile_walls(pieces.rounded_size(rng, 1.3, 2.0))
        laminate = pieces.pick(rng, ("laminate_grey", "laminate_beige", "laminate_blue"))
        order = self._far_side()
        stalls_on = None
        for side in order:  # the stalls against the wall farthest from the door
            if side.length_m < 1.0:
                continue
            length = min(side.length_m - 0.1, 3.6)
            block = pieces.stall_block(rng, length, laminate)
            for along in (0.05 + block[2] / 2, side.length_m - 0.05 - block[2] / 2):
                x, y = side.point(along, block[1] / 2 + self.wall_offset_m)
                if self._put(block, x, y, side.facing_rad, "toilet_stall"):
                    stalls_on = side
                    break
            if stalls_on is not None:
                break
        rest = [s for s in order if s is not stalls_on]
        longs = sorted(rest, key=lambda s: -s.length_m)
        sinks = self.along_wall(
            pieces.washbasin,
            "washbasin",
            int(rng.integers(2, 5)),
            gap_m=self.wall_offset_m,
            spacing_m=(0.1, 0.25),
            sides=longs[:1],
        )
        if sinks == 0:
            self.along_wall(pieces.washbasin, "washbasin", 2, gap_m=self.wall_offset_m, sides=longs)
        if rng.random() < 0.6 and len(longs) > 1:
            n = int(rng.integers(2, 4))
            self.along_wall(
                lambda r: pieces.urinal(r, True),
                "urinal",
                n,
                gap_m=self.wall_offset_m,
                spacing_m=(0.05, 0.15),
                sides=longs[1:2],
            )
        self.along_wall(pieces.hand_dryer, "hand_dryer", 1, gap_m=self.wall_offset_m, sides=longs)
        self.along_wall(pieces.towel_dispenser, "towel_dispenser", 1, gap_m=self.wall_offset_m)
        self.along_wall(
            pieces.waste_bin, "bin", int(rng.integers(1, 3)), gap_m=self.wall_offset_m + 0.02
        )
        # a floor drain close to a wall: 4 mm high, the robot drives over it
        # (world.ROBOT_GROUND_CLEARANCE_M), the band of the virtual laser starts above it
        drain = [pieces.box(0.0, 0.0, 0.0, 0.16, 0.16, 0.004, "metal_dark")]
        self.along_wall(
            lambda r: (drain, 0.16, 0.16), "floor_drain", 1, gap_m=self.wall_offset_m + 0.04
        )

    def kitchenette(self) -> None:
        """A kitchen counter on a long wall, a fridge, a water dispenser, a table with chairs."""
        rng = self.rng
        longs = sorted(self.sides, key=lambda s: -s.length_m)
        placed = self.along_wall(
            lambda r: pieces.kitchen(r, pieces.rounded_size(r, 1.8, 3.0)),
            "kitchen_counter",
            1,
            sides=longs[:2],
        )
        if placed == 0:
            self.along_wall(
                lambda r: pieces.kitchen(r, pieces.rounded_size(r, 1.2, 1.6)), "kitchen_counter", 1
            )
        self.along_wall(pieces.fridge, "fridge", 1)
        self.along_wall(pieces.dispenser, "water_dispenser", 1)
        # a small table with chairs, against a wall or in the middle
        wood = pieces.pick(rng, ("wood_light", "wood_dark", "plastic_white"))
        for side in longs[1:] + longs[:1]:
            w = pieces.rounded_size(rng, 0.8, 1.2)
            parts = pieces.table(rng, w, 0.7)[0]
            for k, ly in enumerate((-w / 4, w / 4)):
                parts += [
                    (sh, (cx + 0.65, cy + ly, cz), hs, yw + math.pi, m)
                    for sh, (cx, cy, cz), hs, yw, m in pieces.wood_chair(rng, wood)[0]
                ]
                if k == 0:
                    parts.append(pieces.cylinder(0.1, ly, 0.74, 0.045, 0.1, "plastic_white"))
            x, y = side.point(side.length_m / 2 + float(rng.uniform(-0.5, 0.5)), 0.37)
            if self._put((parts, 1.4, w), x, y, side.facing_rad, "table"):
                break
        self.along_wall(pieces.waste_bin, "bin", int(rng.integers(1, 3)), spacing_m=(0.05, 0.3))
        if rng.random() < 0.6:
            self.along_wall(
                lambda r: pieces.wall_board(r, "notice_board", pieces.rounded_size(r, 0.8, 1.2)),
                "notice_board",
                1,
            )

    def great_hall(self) -> None:
        """A reception desk facing the door nearest the hall's centre, pillars, benches, plants."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        # reception desk near the door nearest to the rectangle's centre
        if self.doors:
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            door = min(self.doors, key=lambda d: math.hypot(d.x_m - cx, d.y_m - cy))
            for _ in range(30):
                ang = float(rng.uniform(0, 2 * math.pi))
                r = float(rng.uniform(2.2, 4.5))
                x, y = door.x_m + r * math.cos(ang), door.y_m + r * math.sin(ang)
                yaw = math.atan2(door.y_m - y, door.x_m - x)
                yaw = round(yaw / (math.pi / 2)) * (math.pi / 2)
                if self._put(pieces.reception(rng), x, y, yaw, "reception_desk"):
                    break
        # pillars on a regular grid, far from the walls so the floor stays wide open
        pitch = pieces.rounded_size(rng, 4.0, 6.0)
        inset = pieces.rounded_size(rng, 2.2, 3.2)
        nx = int(max(x1 - x0 - 2 * inset, 0.0) // pitch) + 1
        ny = int(max(y1 - y0 - 2 * inset, 0.0) // pitch) + 1
        height = self.ceiling_m
        for i in range(nx):
            for j in range(ny):
                x = x0 + (x1 - x0 - (nx - 1) * pitch) / 2 + i * pitch
                y = y0 + (y1 - y0 - (ny - 1) * pitch) / 2 + j * pitch
                self._put(pieces.pillar(rng, height), x, y, 0.0, "pillar")
        self.along_wall(
            lambda r: pieces.bench(r, r.random() < 0.5),
            "bench",
            int(rng.integers(2, 6)),
            spacing_m=(1.0, 3.0),
        )
        # a few free-standing benches and planters between the pillars
        self.scatter(lambda r: pieces.bench(r, False), "bench", int(rng.integers(1, 4)), 2.0)
        self.scatter(pieces.plant, "plant", int(rng.integers(1, 4)), 1.5)
        self.along_wall(pieces.plant, "plant", int(rng.integers(2, 6)), spacing_m=(0.5, 4.0))
        self.along_wall(pieces.waste_bin, "bin", int(rng.integers(1, 3)), spacing_m=(2.0, 6.0))
        if rng.random() < 0.6:
            self.along_wall(
                lambda r: pieces.wall_board(r, "notice_board", pieces.rounded_size(r, 1.0, 1.6)),
                "notice_board",
                1,
            )

    def free_standing(self, category: str) -> None:
        """The category's pieces scattered away from the walls, for a room its own furnishing
        left without any of its `SIGNATURE_GROUPS`: a round or irregular room whose main
        rectangle meets no wall."""
        wood = pieces.pick(self.rng, ("wood_light", "wood_dark"))
        makers: dict[str, list[tuple[pieces.Maker, str]]] = {
            "office": [
                (lambda r: pieces.desk(r, with_monitor=True), "desk"),
                (pieces.filing_cabinet, "filing_cabinet"),
            ],
            "laboratory": [
                (lambda r: pieces.lab_bench(r, pieces.rounded_size(r, 1.4, 2.0)), "lab_bench"),
                (pieces.instrument_shelf, "instrument_shelf"),
            ],
            "seminar_room": [
                (lambda r: pieces.table(r, pieces.rounded_size(r, 1.6, 2.4), 0.5), "table"),
                (lambda r: pieces.chair(r, "fabric_blue"), "seat"),
            ],
            "study_room": [
                (lambda r: pieces.carrel(r, wood), "carrel"),
                (
                    lambda r: pieces.bookshelf(
                        r, height_m=pieces.rounded_size(r, 1.6, 2.0), fill=(0.85, 1.0)
                    ),
                    "bookshelf",
                ),
            ],
            "water_room": [(pieces.washbasin, "washbasin"), (pieces.fridge, "fridge")],
            "great_hall": [(lambda r: pieces.bench(r, False), "bench"), (pieces.plant, "plant")],
        }
        x0, y0, x1, y1 = self.rect
        count = max(2, int((x1 - x0) * (y1 - y0) / 3.0))
        for make, group in makers[category]:
            self.scatter(make, group, count, margin_m=0.5, tries=20 * count)

    def corridor(self) -> None:
        """Notice boards and closed doors on the long walls; bins, benches and plants where it is
        wide enough."""
        rng = self.rng
        x0, y0, x1, y1 = self.rect
        width = min(x1 - x0, y1 - y0)
        long_sides = [s for s in self.sides if s.length_m >= 2.5]
        length = sum(s.length_m for s in long_sides)
        boards = max(1, int(length / float(rng.uniform(8.0, 16.0))))
        self.along_wall(
            lambda r: pieces.wall_board(r, "notice_board", pieces.rounded_size(r, 0.8, 1.4)),
            "notice_board",
            boards,
            spacing_m=(2.0, 8.0),
            sides=long_sides,
        )
        self.along_wall(
            lambda r: pieces.closed_door(pieces.rounded_size(r, 0.85, 1.0)),
            "door",
            max(1, int(length / 12.0)),
            gap_m=0.005,
            spacing_m=(3.0, 9.0),
            sides=long_sides,
        )
        if width >= 1.5:
            self.along_wall(
                pieces.waste_bin,
                "bin",
                max(1, int(length / 15.0)),
                spacing_m=(4.0, 10.0),
                sides=long_sides,
            )
        if width >= 2.2 and rng.random() < 0.6:
            self.along_wall(lambda r: pieces.bench(r, True), "bench", 1, sides=long_sides)
        if width >= 1.8 and rng.random() < 0.5:
            self.along_wall(pieces.plant, "plant", 1, sides=long_sides)
