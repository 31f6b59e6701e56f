"""Turn a 2D `World` into a MuJoCo scene: MJCF XML plus the PNG textures it refers to.

Walls are merged into few boxes, door openings stay open, each room gets its ceiling,
furniture primitives become geoms with procedural textures, and the robot is a mocap body
carrying the RGB-D camera. Pure: no mujoco import here (see `camera.load_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import cv2
import numpy as np
from scipy import ndimage

from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.materials import (
    CEILING,
    FLOOR_PALETTE,
    FURNITURE_MATERIALS,
    WALL_PALETTE,
    Material,
)
from mission.backends.sim.world import World
from perception.sensors import XTION_HFOV_DEG, CameraMount

CAMERA_NAME = "rgbd"
"""Name of the robot's RGB-D camera in the MJCF model."""
ROBOT_BODY = "robot"
"""Name of the mocap body that carries the camera; its pose is the robot's base pose."""
DEFAULT_MOUNT = CameraMount(z_m=0.5)
"""The Xtion on a TurtleBot2: above the base centre, level, 0.5 m above the floor."""
MAX_IMAGE_SIZE = (640, 480)
"""Largest off-screen image (width, height) [px] a scene allows by default."""
TEXTURE_PX = 64
"""Side of each generated texture [px]."""
WALL_TEXTURE_PX = 192
"""Side of each wall texture [px]: a wall segment's face is 1–2 m wide and up to 4.6 m high,
so its detail needs more texels than a piece of furniture's."""
WALL_SEGMENT_M = 1.5
"""Length of the pieces walls are cut into [m]: a cube texture is stretched over each face of
a box, so a wall textured at a fixed scale in metres needs boxes of about the same size."""
WALL_VARIANTS = 3
"""Different wall textures per building, used in turn by neighbouring wall segments."""
TILE_M = 0.2
"""Side of a wall or floor tile [m]."""
NEAR_M = 0.05
"""Near clipping distance [m]: closer than any obstacle can be to the camera."""
FAR_M = 100.0
"""Far clipping distance [m]: beyond the longest view inside a building."""
FLOOR_GRID_M = 1.0
"""Spacing [m] of the quads MuJoCo draws the floor plane with (the plane's third size).
Software GL pays per quad: at 0.1 m office_a's floor was 220 000 quads and a 160×120 sensing
frame took 4 ms, at 1 m 1.5 ms. The lights are directional, so the views keep their pixels."""

LIGHT_PALETTE: tuple[tuple[float, float, float], ...] = (
    (1.00, 0.95, 0.86),
    (1.00, 1.00, 1.00),
    (0.90, 0.95, 1.00),
)
"""Colours of the ceiling lights, one picked per building (shared by every category)."""


@dataclass(frozen=True)
class Scene:
    """A compiled-ready scene: `xml` is MJCF, `assets` maps file names it uses to PNG bytes;
    `n_wall_boxes` merged wall rectangles are cut into `n_wall_segments` textured boxes."""

    xml: str
    assets: dict[str, bytes] = field(default_factory=dict)
    n_wall_boxes: int = 0
    n_wall_segments: int = 0


def merge_rectangles(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Cover a (H, W) bool mask exactly with axis-aligned rectangles, without overlap.

    Each row is cut into runs of True cells; a run continues the rectangle above it when
    that rectangle has the same column span. Returns (row0, col0, row1, col1), half-open.
    """
    mask = np.asarray(mask, dtype=bool)
    height, width = mask.shape
    padded = np.zeros((height, width + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    rects: list[tuple[int, int, int, int]] = []
    open_rects: dict[tuple[int, int], int] = {}
    for row in range(height):
        starts = np.flatnonzero(edges[row] == 1)
        ends = np.flatnonzero(edges[row] == -1)
        spans = set(zip(starts.tolist(), ends.tolist(), strict=True))
        for span in list(open_rects):
            if span not in spans:
                rects.append((open_rects.pop(span), span[0], row, span[1]))
        for span in spans:
            open_rects.setdefault(span, row)
    for span, row0 in open_rects.items():
        rects.append((row0, span[0], height, span[1]))
    return sorted(rects)


def wall_segments(
    rects: list[tuple[int, int, int, int]], length_cells: float
) -> list[tuple[int, int, int, int]]:
    """Cut each rectangle (row0, col0, row1, col1), half-open [cells], along its longer side
    into pieces of about `length_cells`; the pieces tile the rectangle exactly."""
    out: list[tuple[int, int, int, int]] = []
    for r0, c0, r1, c1 in rects:
        along_cols = (c1 - c0) >= (r1 - r0)
        lo, hi = (c0, c1) if along_cols else (r0, r1)
        pieces = max(1, int(round((hi - lo) / max(length_cells, 1.0))))
        cuts = np.round(np.linspace(lo, hi, pieces + 1)).astype(int).tolist()
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if b > a:
                out.append((r0, a, r1, b) if along_cols else (a, c0, b, c1))
    return out


def fovy_deg(width: int, height: int, hfov_deg: float = XTION_HFOV_DEG) -> float:
    """Vertical field of view [deg] giving `hfov_deg` horizontally with square pixels."""
    return math.degrees(2.0 * math.atan(math.tan(math.radians(hfov_deg) / 2.0) * height / width))


# --- procedural textures ---------------------------------------------------------------


def _smooth_noise(rng: np.random.Generator, size: int, sigma_px: float) -> np.ndarray:
    noise = ndimage.gaussian_filter(rng.standard_normal((size, size)), sigma_px, mode="wrap")
    return noise / (noise.std() + 1e-9)


def texture_image(
    kind: str | None,
    rgb: tuple[float, float, float],
    rng: np.random.Generator,
    strength: float = 1.0,
    tiles: tuple[int, int] = (4, 4),
    *,
    size_px: int = TEXTURE_PX,
    face_m: tuple[float, float] = (1.0, 1.0),
) -> np.ndarray:
    """(size_px, size_px, 3) uint8 RGB texture of `kind` around base colour `rgb` [0, 1].

    Kinds are those of `materials.Material.texture`; the base colour is baked in, so the
    material's own colour is white. `strength` scales the noise of "noise" textures;
    "planks" is the floor's version of "grain"; `tiles` = (across, up) counts of "tiles".
    `METRIC_KINDS` (walls, door leaves) are drawn to scale for a face of `face_m` = (width,
    height) [m] that the square image will be stretched over.
    """
    if kind in METRIC_KINDS:
        return _wall_image(kind, rgb, rng, strength, size_px, face_m)
    n = size_px
    base = np.array(rgb, dtype=np.float64)
    img = np.broadcast_to(base, (n, n, 3)).copy()
    yy, xx = np.mgrid[0:n, 0:n]
    if kind == "noise":
        img *= (1.0 + 0.06 * strength * _smooth_noise(rng, n, 1.5))[..., None]
    elif kind == "grain":
        wobble = 3.0 * _smooth_noise(rng, n, 8.0)
        streaks = np.sin((yy + wobble) * (2.0 * math.pi / rng.uniform(7.0, 11.0)))
        img *= (1.0 + 0.10 * streaks + 0.03 * _smooth_noise(rng, n, 1.0))[..., None]
    elif kind == "planks":
        # A wooden floor: planks a quarter of the texture wide, each its own tone.
        plank = n // 4
        tone = rng.uniform(0.85, 1.12, 4)[yy // plank]
        streaks = 0.05 * np.sin((xx + 2.0 * _smooth_noise(rng, n, 6.0)) * 0.9 + yy)
        img *= (tone + streaks + 0.03 * _smooth_noise(rng, n, 1.0))[..., None]
        img[(yy % plank) == 0] *= 0.6
        for row in range(4):
            cut = int(rng.integers(0, n))
            img[row * plank : (row + 1) * plank, cut] *= 0.65
    elif kind == "checker":
        check = ((yy // (n // 2)) + (xx // (n // 2))) % 2
        img *= (1.0 - 0.18 * check)[..., None]
    elif kind == "tiles":
        across, up = max(tiles[0], 1), max(tiles[1], 1)
        width = 2 if min(n // across, n // up) >= 10 else 1
        grout = ((yy * up) % n < width * up) | ((xx * across) % n < width * across)
        # each tile its own shade, so a tiled wall is not periodic to a feature matcher
        tone = rng.uniform(0.93, 1.05, (up, across))
        accent = rng.random((up, across)) < 0.06
        tone[accent] = 0.8
        img *= (tone[(yy * up) // n, (xx * across) // n] + 0.02 * _smooth_noise(rng, n, 1.0))[
            ..., None
        ]
        img[grout] *= 0.62
    elif kind == "stripes":
        # A notice board: cork with pinned sheets of paper.
        img *= (1.0 + 0.08 * _smooth_noise(rng, n, 0.8))[..., None]
        for _ in range(int(rng.integers(4, 8))):
            w, h = int(rng.integers(10, 20)), int(rng.integers(12, 22))
            x0, y0 = int(rng.integers(2, n - w - 2)), int(rng.integers(2, n - h - 2))
            paper = np.array([(0.97, 0.97, 0.95), (0.98, 0.93, 0.55), (0.75, 0.88, 0.98)])
            img[y0 : y0 + h, x0 : x0 + w] = paper[int(rng.integers(0, 3))]
            img[y0 + 3 : y0 + h - 2 : 3, x0 + 2 : x0 + w - 2] *= 0.55
    elif kind == "books":
        # Shelf rows of book spines with dark gaps for the shelf boards.
        img[:] = (0.12, 0.09, 0.07)
        row_h = n // 4
        for top in range(0, n, row_h):
            x = 1
            while x < n - 1:
                w = int(rng.integers(2, 5))
                h = int(rng.integers(row_h * 6 // 10, row_h - 2))
                colour = np.clip(base * rng.uniform(0.5, 1.5, 3), 0.0, 1.0)
                img[top + row_h - 1 - h : top + row_h - 1, x : min(x + w, n - 1)] = colour
                x += w + int(rng.integers(0, 2))
    elif kind == "screen":
        img[:] = base
        m = n // 8
        img[m : n - m, m : n - m] = (0.20, 0.32, 0.50)
        img[m : m + 5, m : n - m] = (0.85, 0.85, 0.88)
        for y in range(m + 9, n - m - 3, 4):
            length = int(rng.integers(n // 4, n - 3 * m))
            img[y : y + 2, m + 3 : m + 3 + length] = (0.85, 0.88, 0.92)
    elif kind == "poster":
        _poster(img, base, rng)
    elif kind == "mirror":
        # A mirror: a cool grey gradient with diagonal streaks of light, a dark rim.
        grad = 0.75 + 0.35 * (1.0 - yy / n)
        streak = np.abs(((xx + yy) % (n // 2)) - n // 4) < n // 16
        img[:] = base * grad[..., None]
        img[streak] = np.clip(img[streak] * 1.25, 0.0, 1.0)
        img[: n // 32 + 1] = img[-(n // 32) - 1 :] = 0.3
        img[:, : n // 32 + 1] = img[:, -(n // 32) - 1 :] = 0.3
    elif kind == "fins":
        # A radiator's vertical fins: bright faces, dark gaps.
        img *= (1.0 - 0.35 * ((xx % 6) < 2))[..., None]
    elif kind == "sign":
        # A door sign: a plate with a title line and two lines of small text.
        img[:] = base
        m = n // 8
        img[m : 3 * m, m : n - m] = (0.95, 0.95, 0.95)
        for y0 in (4 * m, 5 * m + 2):
            length = int(rng.integers(n // 3, n - 2 * m))
            img[y0 : y0 + m // 2, m : m + length] = (0.85, 0.85, 0.85)
    elif kind == "window":
        # Outside seen through a window: sky over a band of distant trees and buildings.
        sky = np.array([0.62, 0.76, 0.92])
        img[:] = sky * (0.85 + 0.25 * (1.0 - yy / n))[..., None]
        horizon = int(n * 0.55)
        skyline = horizon + (
            ndimage.gaussian_filter1d(rng.standard_normal(n), 2.0, mode="wrap") * n / 14
        ).astype(int)
        below = yy >= np.clip(skyline, 0, n - 1)[None, :]
        img[below] = (0.30, 0.40, 0.28)
        for _ in range(int(rng.integers(2, 5))):
            w, h = int(rng.integers(n // 10, n // 4)), int(rng.integers(n // 8, n // 3))
            x0 = int(rng.integers(0, n - w))
            img[horizon - h : horizon + 4, x0 : x0 + w] = rng.uniform(0.55, 0.8)
    elif kind is not None:
        raise WorldSpecError(f"unknown texture kind {kind!r}")
    return np.clip(np.round(img * 255.0), 0, 255).astype(np.uint8)


def _poster(img: np.ndarray, base: np.ndarray, rng: np.random.Generator) -> None:
    """Draw a poster in place on (n, n, 3) float image `img`: a title band, a picture (disc,
    bars or blocks) and lines of text on a background near `base`."""
    n = img.shape[0]
    m = n // 10
    img[:] = np.clip(base * rng.uniform(0.9, 1.1, 3), 0.0, 1.0)
    ink = np.array((0.08, 0.08, 0.1)) if base.mean() > 0.5 else np.array((0.95, 0.95, 0.92))
    accent = np.clip(rng.uniform(0.0, 1.0, 3), 0.05, 0.95)
    img[m : 2 * m, m : n - m] = ink
    img[m + 2 : 2 * m - 2, m + 2 : m + 2 + int(rng.integers(n // 4, n // 2))] = accent
    yy, xx = np.mgrid[0:n, 0:n]
    top, bottom = 3 * m, 6 * m
    style = int(rng.integers(3))
    if style == 0:  # a disc
        cy, cx = (top + bottom) / 2, float(rng.uniform(3 * m, n - 3 * m))
        img[(yy - cy) ** 2 + (xx - cx) ** 2 < (1.4 * m) ** 2] = accent
    elif style == 1:  # a bar chart
        x = m
        while x < n - 2 * m:
            h = int(rng.integers(m // 2, bottom - top))
            img[bottom - h : bottom, x : x + m // 2 + 1] = accent if x % 2 else ink
            x += m
    else:  # a few blocks
        for _ in range(4):
            w, h = int(rng.integers(m, 3 * m)), int(rng.integers(m, 2 * m))
            x0, y0 = int(rng.integers(m, n - m - w)), int(rng.integers(top, bottom - h + 1))
            img[y0 : y0 + h, x0 : x0 + w] = rng.uniform(0.1, 0.9, 3)
    for y0 in range(bottom + m // 2, n - m, max(m // 2 + 1, 3)):
        length = int(rng.integers(n // 3, n - 2 * m))
        img[y0 : y0 + max(m // 4, 1), m : m + length] = ink


METRIC_KINDS = ("plaster", "masonry", "veneer")
"""Texture kinds drawn to scale in metres for the face they cover (see `texture_image`)."""
METRIC_FACE_M = {"veneer": (1.0, 2.05)}
"""Face (w, h) [m] a furniture material of a metric kind is drawn for: a door leaf."""


def _wall_image(
    kind: str,
    rgb: tuple[float, float, float],
    rng: np.random.Generator,
    strength: float,
    size_px: int,
    face_m: tuple[float, float],
) -> np.ndarray:
    """A wall texture drawn at a fixed scale in metres on a face of `face_m` (w, h) [m], then
    squeezed into a (size_px, size_px, 3) uint8 image that a cube map stretches back.

    "plaster": mottled paint with fine speckles (spots of 1–3 cm), what a feature matcher
    needs on a plain wall; "masonry": painted blockwork, 0.4 × 0.2 m blocks in running bond,
    each its own shade, with speckles too; "veneer": a door's wood, fine vertical grain with
    dark pores. `strength` scales the contrast.
    """
    n = size_px
    face_w, face_h = max(face_m[0], 1e-3), max(face_m[1], 1e-3)
    texel_m = face_w / n
    rows = max(int(round(face_h / texel_m)), 1)
    base = np.array(rgb, dtype=np.float64)
    shade = np.ones((rows, n))
    coarse = ndimage.gaussian_filter(rng.standard_normal((rows, n)), 0.12 / texel_m, mode="wrap")
    shade += 0.04 * strength * coarse / (coarse.std() + 1e-9)
    fine = ndimage.gaussian_filter(rng.standard_normal((rows, n)), 0.006 / texel_m, mode="wrap")
    shade += 0.03 * strength * fine / (fine.std() + 1e-9)
    # speckles: small spots a little darker or lighter than the paint
    spots = max(int(face_w * face_h * 220), 1)
    ys = rng.integers(0, rows, spots)
    xs = rng.integers(0, n, spots)
    radius = rng.uniform(0.006, 0.016, spots) / texel_m
    tone = rng.choice([-1.0, 1.0], spots, p=[0.7, 0.3]) * rng.uniform(0.06, 0.14, spots)
    canvas = np.zeros((rows, n))
    for y, x, r, t in zip(ys.tolist(), xs.tolist(), radius.tolist(), tone.tolist(), strict=True):
        cv2.circle(canvas, (x, y), max(int(round(r)), 1), t, thickness=-1, lineType=cv2.LINE_AA)
    shade += strength * canvas
    if kind == "veneer":
        yy, xx = np.mgrid[0:rows, 0:n].astype(np.float64)
        wobble = ndimage.gaussian_filter(rng.standard_normal((rows, n)), 0.05 / texel_m)
        wobble *= 0.02 / texel_m / (wobble.std() + 1e-9)
        period = float(rng.uniform(0.008, 0.014)) / texel_m
        shade *= 1.0 + 0.12 * strength * np.sin((xx + wobble) * 2.0 * math.pi / period)
    elif kind == "masonry":
        block_w, block_h = 0.4 / texel_m, 0.2 / texel_m
        yy, xx = np.mgrid[0:rows, 0:n].astype(np.float64)
        course = np.floor(yy / block_h)
        offset = np.where(course % 2 == 1, block_w / 2, 0.0)
        index = np.floor((xx + offset) / block_w).astype(int)
        tones = rng.uniform(-1.0, 1.0, (int(course.max()) + 1, int(index.max()) + 1))
        shade *= 1.0 + 0.035 * strength * tones[course.astype(int), index]
        joint = max(0.012 / texel_m, 1.0)
        grout = ((yy % block_h) < joint) | (((xx + offset) % block_w) < joint)
        shade[grout] *= 1.0 - 0.16 * strength
    metric = np.clip(base[None, None, :] * shade[..., None], 0.0, 1.0).astype(np.float32)
    image = cv2.resize(metric, (n, n), interpolation=cv2.INTER_AREA)
    return np.clip(np.round(image * 255.0), 0, 255).astype(np.uint8)


def cube_faces(image_rgb: np.ndarray) -> np.ndarray:
    """(3n, 4n, 3) cube-texture grid (layout `CUBE_LAYOUT`) showing `image_rgb` (n, n, 3)
    upright on every vertical face of a box, as seen from outside with +z up.

    MuJoCo maps faces R, L, U, D, F, B to +x, −x, +y, −y, +z, −z and turns the x and +y
    faces' images (measured), so those are pre-rotated here.
    """
    n = image_rgb.shape[0]
    faces = {
        "R": np.rot90(image_rgb, 1),
        "L": np.rot90(image_rgb, -1),
        "U": np.rot90(image_rgb, 2),
        "D": image_rgb,
        "F": image_rgb,
        "B": image_rgb,
    }
    grid = np.zeros((3 * n, 4 * n, 3), dtype=np.uint8)
    for k, face in enumerate(CUBE_LAYOUT):
        if face != ".":
            row, col = divmod(k, 4)
            grid[row * n : (row + 1) * n, col * n : (col + 1) * n] = faces[face]
    return grid


CUBE_LAYOUT = ".U..LFRB.D.."
"""MuJoCo `gridlayout` of the cube textures (gridsize 3 4)."""


def _png(image_rgb: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise WorldSpecError("could not encode a texture as PNG")
    return buf.tobytes()


# --- the MJCF document -----------------------------------------------------------------


def _fmt(*values: float) -> str:
    return " ".join(f"{v:.4g}" for v in values)


class _Builder:
    """Collects assets and geoms of one scene."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.assets: dict[str, bytes] = {}
        self.asset_xml: list[str] = []
        self.geom_xml: list[str] = []

    def material(
        self,
        name: str,
        mat: Material,
        *,
        texrepeat: float | None = None,
        strength: float = 1.0,
        tiles: tuple[int, int] = (4, 4),
        size_px: int = TEXTURE_PX,
        face_m: tuple[float, float] = (1.0, 1.0),
    ) -> str:
        """Declare material `name` (with its texture); returns the material's name.

        `texrepeat` [1/m] makes a 2D texture repeated per metre (for the floor plane);
        otherwise the texture is a cube map stretched over each face of a box (of `face_m`
        (w, h) [m] for the wall kinds).
        """
        specular = 0.15
        if mat.texture is None:
            rgba = _fmt(*mat.rgba)
            self.asset_xml.append(
                f'<material name="{name}" rgba="{rgba}" specular="{specular}" shininess="0.2"/>'
            )
            return name
        file = f"tex_{name}.png"
        kind = "planks" if texrepeat is not None and mat.texture == "grain" else mat.texture
        if kind in METRIC_FACE_M:
            face_m, size_px = METRIC_FACE_M[kind], max(size_px, 2 * TEXTURE_PX)
        image = texture_image(
            kind, mat.rgba[:3], self.rng, strength, tiles, size_px=size_px, face_m=face_m
        )
        # Boxes need cube textures with texuniform false (a 2D texture on a box streaks);
        # the floor plane takes a 2D texture repeated per metre.
        if texrepeat is None:
            self.assets[file] = _png(cube_faces(image))
            self.asset_xml.append(
                f'<texture name="{name}" type="cube" file="{file}" gridsize="3 4" '
                f'gridlayout="{CUBE_LAYOUT}"/>'
            )
        else:
            self.assets[file] = _png(image)
            self.asset_xml.append(f'<texture name="{name}" type="2d" file="{file}"/>')
        rgba = _fmt(1.0, 1.0, 1.0, mat.rgba[3])
        if texrepeat is None:
            repeat = 'texuniform="false" texrepeat="1 1"'
        else:
            repeat = f'texuniform="true" texrepeat="{_fmt(texrepeat, texrepeat)}"'
        self.asset_xml.append(
            f'<material name="{name}" texture="{name}" rgba="{rgba}" {repeat} '
            f'specular="{specular}" shininess="0.2"/>'
        )
        return name

    def box(
        self,
        center: tuple[float, float, float],
        half: tuple[float, float, float],
        material: str,
        yaw_rad: float = 0.0,
        name: str | None = None,
    ) -> None:
        named = f" name={quoteattr(name)}" if name else ""
        euler = f' euler="0 0 {yaw_rad:.6g}"' if yaw_rad else ""
        self.geom_xml.append(
            f'<geom{named} type="box" pos="{_fmt(*center)}" size="{_fmt(*half)}"{euler} '
            f'material="{material}"/>'
        )

    def cylinder(
        self, center: tuple[float, float, float], radius: float, half_height: float, material: str
    ) -> None:
        self.geom_xml.append(
            f'<geom type="cylinder" pos="{_fmt(*center)}" size="{_fmt(radius, half_height)}" '
            f'material="{material}"/>'
        )


def _ceiling_heights(world: World) -> np.ndarray:
    """(H, W) float64 ceiling height [m] per cell: the room's, or the nearest room's."""
    lut = np.full(max((r.id for r in world.rooms), default=0) + 1, world.wall_height_m)
    for room in world.rooms:
        lut[room.id] = room.ceiling_m
    heights = lut[world.room_labels]
    in_room = world.room_labels > 0
    if in_room.any() and not in_room.all():
        _, (rows, cols) = ndimage.distance_transform_edt(~in_room, return_indices=True)
        heights = lut[world.room_labels[rows, cols]]
    return np.asarray(heights, dtype=np.float64)


ROOM_FLOOR_M = 0.002
"""Thickness of each room's floor finish [m], laid on the floor plane: far below the virtual
laser's band, so the depth camera still sees it as floor."""


def _room_floors(b: _Builder, world: World, rng: np.random.Generator) -> None:
    """A floor finish per room, drawn from `FLOOR_PALETTE` whatever the room's category: thin
    boxes covering the room's cells (2D texture repeated per metre on their top faces)."""
    geo = world.geometry
    res = geo.resolution_m
    declared: dict[int, str] = {}
    for room in world.rooms:
        k = int(rng.integers(len(FLOOR_PALETTE)))
        if k not in declared:
            declared[k] = b.material(f"floor_{k}", FLOOR_PALETTE[k], texrepeat=1.0)
        for r0, c0, r1, c1 in merge_rectangles(world.room_labels == room.id):
            cx = geo.origin_x_m + (c0 + c1) / 2.0 * res
            cy = geo.origin_y_m + (r0 + r1) / 2.0 * res
            half = ((c1 - c0) * res / 2.0, (r1 - r0) * res / 2.0, ROOM_FLOOR_M / 2.0)
            b.box((cx, cy, ROOM_FLOOR_M / 2.0), half, declared[k])


def build_scene(
    world: World,
    *,
    max_size: tuple[int, int] = MAX_IMAGE_SIZE,
) -> Scene:
    """The MJCF scene of `world` with a robot camera for images up to `max_size` (w, h) [px].

    Wall, floor and light palettes are picked by `world.seed` (a floor finish per room);
    furniture materials come from `materials.FURNITURE_MATERIALS` (WorldSpecError naming an
    unknown one). The camera's fovy gives 58° horizontally at 4:3 and the camera sits at
    `DEFAULT_MOUNT`; `camera.RgbdCamera` sets both per image size and mount.
    """
    rng = np.random.default_rng([world.seed, 0x5CE7E])
    geo = world.geometry
    res = geo.resolution_m
    b = _Builder(rng)

    wall_style = WALL_PALETTE[int(rng.integers(len(WALL_PALETTE)))]
    floor_mat = b.material(
        "floor", FLOOR_PALETTE[int(rng.integers(len(FLOOR_PALETTE)))], texrepeat=1.0
    )
    ceil_mat = b.material("ceiling", CEILING)
    _room_floors(b, world, rng)
    used = sorted({p.material for p in world.furniture})
    for name in used:
        if name not in FURNITURE_MATERIALS:
            raise WorldSpecError(
                f"furniture material {name!r} is not in the palette "
                f"({', '.join(sorted(FURNITURE_MATERIALS))})"
            )
        b.material(f"m_{name}", FURNITURE_MATERIALS[name])

    size_x, size_y = geo.width * res, geo.height * res
    mid_x, mid_y = geo.origin_x_m + size_x / 2.0, geo.origin_y_m + size_y / 2.0
    b.geom_xml.append(
        f'<geom name="floor" type="plane" pos="{_fmt(mid_x, mid_y, 0.0)}" '
        f'size="{_fmt(size_x / 2.0 + 1.0, size_y / 2.0 + 1.0, FLOOR_GRID_M)}" '
        f'material="{floor_mat}"/>'
    )

    heights = _ceiling_heights(world)
    wall_top = max(world.wall_height_m, float(heights.max(initial=0.0)))
    wall_mats = [
        b.material(
            f"wall_{k}",
            wall_style,
            size_px=WALL_TEXTURE_PX,
            face_m=(WALL_SEGMENT_M, wall_top),
        )
        for k in range(WALL_VARIANTS)
    ]
    wall_rects = merge_rectangles(world.walls)
    segments = wall_segments(wall_rects, WALL_SEGMENT_M / res)
    for k, (r0, c0, r1, c1) in enumerate(segments):
        cx = geo.origin_x_m + (c0 + c1) / 2.0 * res
        cy = geo.origin_y_m + (r0 + r1) / 2.0 * res
        half = ((c1 - c0) * res / 2.0, (r1 - r0) * res / 2.0, wall_top / 2.0)
        b.box((cx, cy, wall_top / 2.0), half, wall_mats[k % WALL_VARIANTS])

    for height in np.unique(heights):
        for r0, c0, r1, c1 in merge_rectangles(heights == height):
            cx = geo.origin_x_m + (c0 + c1) / 2.0 * res
            cy = geo.origin_y_m + (r0 + r1) / 2.0 * res
            half = ((c1 - c0) * res / 2.0, (r1 - r0) * res / 2.0, 0.025)
            b.box((cx, cy, float(height) + 0.025), half, ceil_mat)

    tiled: set[str] = set()
    for prim in world.furniture:
        mat = f"m_{prim.material}"
        if FURNITURE_MATERIALS[prim.material].texture == "tiles":
            # A cube texture is stretched over each face, so tiles get a texture per face
            # size: about TILE_M squares on the box's largest vertical face.
            across = round(2.0 * max(prim.half_size_m[0], prim.half_size_m[1]) / TILE_M)
            up = round(2.0 * prim.half_size_m[2] / TILE_M)
            mat = f"m_{prim.material}_{across}x{up}"
            if mat not in tiled:
                b.material(mat, FURNITURE_MATERIALS[prim.material], tiles=(across, up))
                tiled.add(mat)
        if prim.shape == "cylinder":
            b.cylinder(prim.center_m, prim.half_size_m[0], prim.half_size_m[2], mat)
        elif prim.shape == "box":
            b.box(prim.center_m, prim.half_size_m, mat, prim.yaw_rad)
        else:
            raise WorldSpecError(
                f"primitive of group {prim.group!r} has unknown shape {prim.shape!r}"
            )

    light = np.array(LIGHT_PALETTE[int(rng.integers(len(LIGHT_PALETTE)))])
    strength = rng.uniform(0.40, 0.55)
    lights = []
    for k, (dx, dy) in enumerate(((0.3, 0.2), (-0.25, 0.3), (0.05, -0.35))):
        diffuse = _fmt(*(light * strength * (1.0 - 0.15 * k)))
        lights.append(
            f'<light name="ceiling_{k}" directional="true" castshadow="false" '
            f'pos="{_fmt(mid_x, mid_y, wall_top)}" dir="{_fmt(dx, dy, -1.0)}" '
            f'diffuse="{diffuse}" specular="0.05 0.05 0.05"/>'
        )
    ambient = _fmt(*(light * 0.32))

    extent = max(math.hypot(size_x, size_y), 1.0)
    width, height_px = max_size
    cam_fovy = fovy_deg(4, 3)
    mount = DEFAULT_MOUNT
    # The camera looks along the body's +x with image x to the body's right (−y), up +z.
    c, s = math.cos(mount.yaw_rad), math.sin(mount.yaw_rad)
    cp, sp = math.cos(mount.pitch_rad), math.sin(mount.pitch_rad)
    right_axis = (s, -c, 0.0)
    up_axis = (sp * c, sp * s, cp)
    xml = "\n".join(
        [
            f"<mujoco model={quoteattr(world.name)}>",
            '<compiler angle="radian"/>',
            f'<statistic extent="{extent:.4g}" center="{_fmt(mid_x, mid_y, 1.0)}"/>',
            "<visual>",
            f'<global offwidth="{width}" offheight="{height_px}" fovy="{cam_fovy:.6g}"/>',
            # No shadows, no multisampling, coarse tessellation: software GL pays per
            # triangle, and these cut a furnished view from ~50 ms to ~15 ms.
            '<quality shadowsize="0" offsamples="0" numslices="12" numstacks="2" numquads="1"/>',
            f'<headlight ambient="{ambient}" diffuse="0 0 0" specular="0 0 0"/>',
            f'<map znear="{NEAR_M / extent:.6g}" zfar="{FAR_M / extent:.6g}"/>',
            "</visual>",
            '<default><geom contype="0" conaffinity="0"/></default>',
            "<asset>",
            *b.asset_xml,
            "</asset>",
            "<worldbody>",
            *lights,
            *b.geom_xml,
            f'<body name="{ROBOT_BODY}" mocap="true" '
            f'pos="{_fmt(world.start.x_m, world.start.y_m, 0.0)}" '
            f'euler="0 0 {world.start.yaw_rad:.6g}">',
            f'<camera name="{CAMERA_NAME}" pos="{_fmt(mount.x_m, mount.y_m, mount.z_m)}" '
            f'xyaxes="{_fmt(*right_axis, *up_axis)}" fovy="{cam_fovy:.6g}"/>',
            "</body>",
            "</worldbody>",
            "</mujoco>",
        ]
    )
    return Scene(
        xml=xml, assets=b.assets, n_wall_boxes=len(wall_rects), n_wall_segments=len(segments)
    )
