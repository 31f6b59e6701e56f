"""Reading a place data set: `DIR/manifest.jsonl`, one JSON object a line, one place each.

Each line: {"place_id": str, "category": one of CATEGORIES, "building": str, "room": int,
"pose": {"x": m, "y": m, "yaw": rad}, "views": [8 paths], "panorama": path, "scan": path}
with paths relative to DIR; `scan` is an .npz holding the 360° virtual scan (`ranges`,
`angle_min`, `angle_increment`, `range_max`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from perception.categories import CATEGORIES, category_index
from perception.errors import ClassifierError
from perception.sensors import LaserScan

MANIFEST = "manifest.jsonl"
VIEWS_PER_PLACE = 8


@dataclass(frozen=True)
class PlaceRecord:
    """One place of a data set; paths are absolute."""

    place_id: str
    category: str
    building: str
    room: int
    pose: tuple[float, float, float]
    views: tuple[Path, ...]
    panorama: Path
    scan: Path

    @property
    def label(self) -> int:
        """Index of the category in `CATEGORIES`."""
        return CATEGORIES.index(self.category)


def load_manifest(data_dir: str | Path) -> list[PlaceRecord]:
    """All places of a data set, checked: every field present, every file there.

    Raises ClassifierError naming the line and the problem (missing manifest, bad JSON,
    unknown category, missing file).
    """
    root = Path(data_dir)
    path = root / MANIFEST
    if not path.is_file():
        raise ClassifierError(f"data set {str(root)!r} has no {MANIFEST}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ClassifierError(f"{path} cannot be read as UTF-8 text: {err}") from err
    records = []
    first_line: dict[str, int] = {}  # place id → the line that listed it
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path}:{number}"
        try:
            raw = json.loads(line)
            views = tuple(root / v for v in raw["views"])
            record = PlaceRecord(
                place_id=str(raw["place_id"]),
                category=CATEGORIES[category_index(raw["category"])],
                building=str(raw["building"]),
                room=int(raw["room"]),
                pose=(float(raw["pose"]["x"]), float(raw["pose"]["y"]), float(raw["pose"]["yaw"])),
                views=views,
                panorama=root / raw["panorama"],
                scan=root / raw["scan"],
            )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            raise ClassifierError(
                f"{where}: bad place record ({type(err).__name__}: {err})"
            ) from err
        if len(record.views) != VIEWS_PER_PLACE:
            raise ClassifierError(f"{where}: {len(record.views)} views, expected {VIEWS_PER_PLACE}")
        for file in (*record.views, record.panorama, record.scan):
            if not file.is_file():
                raise ClassifierError(f"{where}: missing file {str(file)!r}")
        if record.place_id in first_line:  # it would count twice, in training and in scores
            raise ClassifierError(
                f"{where}: place {record.place_id!r} is listed again (first at line "
                f"{first_line[record.place_id]})"
            )
        first_line[record.place_id] = number
        records.append(record)
    if not records:
        raise ClassifierError(f"data set {str(root)!r} lists no places")
    return records


def read_rgb(path: Path) -> np.ndarray:
    """An image file as (H, W, 3) uint8 RGB; ClassifierError naming an unreadable file."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ClassifierError(f"image {str(path)!r} is unreadable")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_scan(path: Path) -> LaserScan:
    """A place's 360° scan from its .npz file."""
    try:
        with np.load(path) as data:
            ranges = data["ranges"].astype(np.float32)
            angle_min = float(data["angle_min"])
            inc = float(data["angle_increment"])
            range_max = float(data["range_max"])
            range_min = float(data["range_min"]) if "range_min" in data else 0.0
    except (OSError, KeyError, ValueError) as err:
        raise ClassifierError(f"scan {str(path)!r} is unreadable: {err}") from err
    return LaserScan(
        angle_min, angle_min + inc * (len(ranges) - 1), inc, range_min, range_max, ranges
    )
