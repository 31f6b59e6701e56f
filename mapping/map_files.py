"""Occupancy maps on disk in the ROS map_server format: a YAML file and a PGM (P5) image.

What `save_map` writes, nav2's map_server loads back to the same free/occupied/unknown cells;
`load_map` reads map_server YAMLs (modes trinary and scale) with PGM or PNG images. Files are
written atomically (a temporary file in the same folder, then `os.replace`).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from mapping.errors import MapFileError
from mapping.geometry import GridGeometry
from mapping.occupancy import OccupancyGrid, OccupancyParams
from perception.yaml_io import safe_load

FREE_PIXEL = 254
OCCUPIED_PIXEL = 0
UNKNOWN_PIXEL = 205
"""Pixel values written (negate 0), those of ROS map_saver."""
OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196
"""Thresholds written to the YAML: pixel 205 reads as occ = 50/255 = 0.19608 > 0.196 → unknown."""
PNG_FAST = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP]
"""cv2.imencode parameters for the PNGs a mission writes after every place (the place's images,
the map preview, the semantic-map picture): zlib level 1 and one row filter ("up") for every
row instead of the best of five. A place's 17 images encode in 43 instead of 75 ms (office_a's
views and depths) for 6 % more bytes; the semantic-map picture in 12 instead of 15 ms, and
42 % smaller."""

_MODES = ("trinary", "scale")


@dataclass(frozen=True, eq=False)
class MapFile:
    """A map as map_server holds it.

    occupancy: (H, W) int8 ROS values — −1 unknown, 0 free, 100 occupied, 1..99 in between
    (mode scale only) — row 0 at the smallest y. `geometry` places the cells in the map frame;
    `origin_yaw_rad` is the YAML origin's yaw (map_server ignores it; so do we).
    """

    occupancy: np.ndarray
    geometry: GridGeometry
    origin_yaw_rad: float = 0.0
    occupied_thresh: float = OCCUPIED_THRESH
    free_thresh: float = FREE_THRESH
    negate: bool = False
    mode: str = "trinary"

    def __post_init__(self) -> None:
        if self.occupancy.dtype != np.int8 or self.occupancy.shape != self.geometry.shape:
            raise MapFileError(
                f"occupancy must be int8 of shape {self.geometry.shape}, got "
                f"{self.occupancy.dtype} {self.occupancy.shape}"
            )
        if self.mode not in _MODES:
            raise MapFileError(f"map mode {self.mode!r} is not one of {_MODES}")

    @staticmethod
    def from_grid(grid: OccupancyGrid) -> MapFile:
        """The trinary map of a grid's `occupied_mask()` / `free_mask()`."""
        occupancy = np.full(grid.geometry.shape, -1, dtype=np.int8)
        occupancy[grid.free_mask()] = 0
        occupancy[grid.occupied_mask()] = 100
        return MapFile(occupancy, grid.geometry)

    def free_mask(self) -> np.ndarray:
        """(H, W) bool, value 0."""
        return self.occupancy == 0

    def occupied_mask(self) -> np.ndarray:
        """(H, W) bool, value 100."""
        return self.occupancy == 100

    def unknown_mask(self) -> np.ndarray:
        """(H, W) bool: neither free nor occupied."""
        return ~(self.free_mask() | self.occupied_mask())

    def to_grid(self, params: OccupancyParams | None = None) -> OccupancyGrid:
        """A fixed-bounds grid: occupied cells at the clamp maximum, free at the minimum."""
        p = params or OccupancyParams()
        log_odds = np.zeros(self.geometry.shape, dtype=np.float32)
        log_odds[self.free_mask()] = p.log_odds_min
        log_odds[self.occupied_mask()] = p.log_odds_max
        return OccupancyGrid(self.geometry, log_odds, params=p, grows=False)


def map_image(map_: MapFile) -> np.ndarray:
    """(H, W) uint8 image as map_saver writes it, north (largest y) in row 0."""
    pixels = np.full(map_.geometry.shape, UNKNOWN_PIXEL, dtype=np.uint8)
    pixels[map_.free_mask()] = FREE_PIXEL
    pixels[map_.occupied_mask()] = OCCUPIED_PIXEL
    if map_.mode == "scale":
        between = (map_.occupancy > 0) & (map_.occupancy < 100)
        occ = map_.free_thresh + map_.occupancy[between] / 100.0 * (
            map_.occupied_thresh - map_.free_thresh
        )
        pixels[between] = np.rint(255.0 * (1.0 - occ)).astype(np.uint8)
    if map_.negate:
        pixels = 255 - pixels
    return pixels[::-1].copy()


def save_map(
    map_: MapFile | OccupancyGrid, yaml_path: str | os.PathLike[str], *, preview_png: bool = True
) -> Path:
    """Write YAML + PGM (and a PNG preview beside them); returns the YAML path.

    For `DIR/map.yaml` the image is `DIR/map.pgm` and the preview `DIR/map.png`. The image is
    written before the YAML, so a YAML never names a missing image.
    """
    m = MapFile.from_grid(map_) if isinstance(map_, OccupancyGrid) else map_
    if m.geometry.width == 0 or m.geometry.height == 0:
        raise MapFileError(f"cannot save an empty map ({m.geometry.width}x{m.geometry.height})")
    path = Path(yaml_path)
    pixels = map_image(m)
    h, w = pixels.shape
    pgm = path.with_suffix(".pgm")
    write_atomic(pgm, f"P5\n{w} {h}\n255\n".encode("ascii") + pixels.tobytes())
    if preview_png:
        ok, png = cv2.imencode(".png", pixels, PNG_FAST)
        if not ok:
            raise MapFileError(f"PNG encoding of the {w}x{h} preview failed")
        write_atomic(path.with_suffix(".png"), png.tobytes())
    g = m.geometry
    doc = {
        "image": pgm.name,
        "mode": m.mode,
        "resolution": float(g.resolution_m),
        "origin": [float(g.origin_x_m), float(g.origin_y_m), float(m.origin_yaw_rad)],
        "negate": int(m.negate),
        "occupied_thresh": float(m.occupied_thresh),
        "free_thresh": float(m.free_thresh),
    }
    write_atomic(path, yaml.safe_dump(doc, sort_keys=False).encode("utf-8"))
    return path


def load_map(yaml_path: str | os.PathLike[str]) -> MapFile:
    """Read a map_server YAML and its image (PGM or PNG, 8-bit grey or colour averaged)."""
    path = Path(yaml_path)
    try:
        doc = safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        raise MapFileError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from err
    except (OSError, UnicodeDecodeError) as err:
        raise MapFileError(f"{path}: cannot read ({err})") from err
    if not isinstance(doc, dict):
        raise MapFileError(f"{path}: expected a mapping of keys, got {type(doc).__name__}")
    image = _field(doc, "image", str, path)
    resolution = _number(doc, "resolution", path)
    if not resolution > 0.0:
        raise MapFileError(f"{path}: resolution {resolution} must be > 0")
    origin = doc.get("origin")
    if (
        not isinstance(origin, list)
        or len(origin) != 3
        or not all(_is_number(v) and math.isfinite(v) for v in origin)
    ):
        raise MapFileError(f"{path}: origin must be [x, y, yaw] numbers, got {origin!r}")
    occ_th = _number(doc, "occupied_thresh", path)
    free_th = _number(doc, "free_thresh", path)
    if not 0.0 <= free_th < occ_th <= 1.0:
        raise MapFileError(
            f"{path}: thresholds free {free_th} / occupied {occ_th} must satisfy 0 ≤ free < occ ≤ 1"
        )
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapFileError(f"{path}: negate must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in _MODES:
        raise MapFileError(f"{path}: mode {mode!r} not supported (one of {_MODES})")
    image_path = Path(image) if Path(image).is_absolute() else path.parent / image
    pixels = read_map_image(image_path)
    shade = pixels.astype(np.float64) / 255.0
    occ = shade if negate else 1.0 - shade
    values = np.full(pixels.shape, -1, dtype=np.int8)
    if mode == "scale":
        between = (occ >= free_th) & (occ <= occ_th)
        values[between] = np.rint((occ[between] - free_th) / (occ_th - free_th) * 100.0).clip(1, 99)
    values[occ > occ_th] = 100
    values[occ < free_th] = 0
    height, width = pixels.shape
    geometry = GridGeometry(float(resolution), float(origin[0]), float(origin[1]), width, height)
    return MapFile(
        values[::-1].copy(),
        geometry,
        origin_yaw_rad=float(origin[2]),
        occupied_thresh=occ_th,
        free_thresh=free_th,
        negate=bool(negate),
        mode=mode,
    )


def read_map_image(path: Path) -> np.ndarray:
    """(H, W) uint8 grey pixels of a map image, row 0 at the top (north).

    PGM must be P5 with maxval ≤ 255; other formats go through OpenCV and must be 8-bit grey
    or colour (colour channels are averaged, as map_server does).
    """
    if path.suffix.lower() == ".pgm":
        return _read_pgm(path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise MapFileError(f"{path}: cannot read map image ({err})") from err
    if not raw:
        raise MapFileError(f"{path}: the map image is an empty file")
    pixels = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if pixels is None:
        raise MapFileError(f"{path}: not an image OpenCV can decode")
    if pixels.dtype != np.uint8:
        raise MapFileError(f"{path}: map image must be 8-bit, got {pixels.dtype}")
    if pixels.ndim == 2:
        return pixels
    if pixels.ndim == 3 and pixels.shape[2] == 3:
        return np.rint(pixels.mean(axis=2)).astype(np.uint8)
    raise MapFileError(f"{path}: map image must be grey or RGB, got shape {pixels.shape}")


def _read_pgm(path: Path) -> np.ndarray:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise MapFileError(f"{path}: cannot read map image ({err})") from err
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(raw) and raw[pos : pos + 1].isspace():
            pos += 1
        if raw[pos : pos + 1] == b"#":
            end = raw.find(b"\n", pos)
            pos = len(raw) if end < 0 else end + 1
            continue
        start = pos
        while pos < len(raw) and not raw[pos : pos + 1].isspace():
            pos += 1
        if start == pos:
            raise MapFileError(f"{path}: PGM header ends early after {tokens!r}")
        tokens.append(raw[start:pos])
    if tokens[0] != b"P5":
        raise MapFileError(f"{path}: expected a binary PGM (P5), got magic {tokens[0]!r}")
    try:
        w, h, maxval = (int(t) for t in tokens[1:])
    except ValueError as err:
        raise MapFileError(f"{path}: bad PGM header {tokens!r}") from err
    if w <= 0 or h <= 0:
        raise MapFileError(f"{path}: PGM size {w}x{h} must be positive")
    if not 0 < maxval <= 255:
        raise MapFileError(f"{path}: PGM maxval {maxval} not supported (8-bit only)")
    pos += 1  # the single whitespace byte after maxval
    data = raw[pos : pos + w * h]
    if len(data) != w * h:
        raise MapFileError(f"{path}: PGM has {len(data)} pixel bytes, expected {w}x{h} = {w * h}")
    pixels = np.frombuffer(data, dtype=np.uint8).reshape(h, w)
    if maxval != 255:
        pixels = np.rint(pixels.astype(np.float64) * (255.0 / maxval)).astype(np.uint8)
    return pixels.copy()


def write_atomic(path: Path, data: bytes) -> None:
    """Write `data` to `path` via a temporary file beside it and a rename: a reader (or a
    crash) sees the old file or the new one, never part of one. The file is 0644 (readable
    by all, as the run's other outputs), not mkstemp's private 0600."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _number(doc: dict[str, Any], key: str, path: Path) -> float:
    v = doc.get(key)
    if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
        raise MapFileError(f"{path}: {key} must be a number, got {v!r}")
    return float(v)


def _field(doc: dict[str, Any], key: str, kind: type, path: Path) -> Any:
    v = doc.get(key)
    if not isinstance(v, kind) or (isinstance(v, str) and not v):
        raise MapFileError(f"{path}: {key} must be a non-empty {kind.__name__}, got {v!r}")
    return v
