"""The scene's material palette: names the world model uses, colours and textures the 3D
scene gives them.

Walls, floors, ceilings and lights come from palettes shared by every category and picked
per building by the seed, so no category can be told by its colour alone.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """A surface: base colour RGBA in [0, 1] and an optional procedural texture kind
    (one of None, "noise", "grain", "checker", "stripes", "books", "screen", "tiles")."""

    rgba: tuple[float, float, float, float]
    texture: str | None = None


FURNITURE_MATERIALS: dict[str, Material] = {
    "wood_light": Material((0.76, 0.62, 0.45, 1.0), "grain"),
    "wood_dark": Material((0.42, 0.29, 0.19, 1.0), "grain"),
    "metal": Material((0.62, 0.64, 0.67, 1.0), "noise"),
    "metal_dark": Material((0.25, 0.26, 0.28, 1.0), "noise"),
    "plastic_white": Material((0.90, 0.90, 0.88, 1.0)),
    "plastic_black": Material((0.08, 0.08, 0.09, 1.0)),
    "fabric_blue": Material((0.18, 0.26, 0.48, 1.0), "noise"),
    "fabric_grey": Material((0.40, 0.40, 0.42, 1.0), "noise"),
    "fabric_red": Material((0.55, 0.15, 0.14, 1.0), "noise"),
    "screen": Material((0.05, 0.07, 0.10, 1.0), "screen"),
    "whiteboard": Material((0.96, 0.96, 0.97, 1.0)),
    "notice_board": Material((0.70, 0.52, 0.33, 1.0), "stripes"),
    "books": Material((0.50, 0.30, 0.25, 1.0), "books"),
    "ceramic": Material((0.95, 0.95, 0.96, 1.0)),
    "tiles": Material((0.85, 0.88, 0.90, 1.0), "tiles"),
    "glass": Material((0.65, 0.80, 0.88, 0.55)),
    "plant": Material((0.20, 0.45, 0.18, 1.0), "noise"),
    "pot": Material((0.55, 0.33, 0.22, 1.0)),
    "equipment": Material((0.78, 0.78, 0.74, 1.0), "noise"),
    "door": Material((0.55, 0.40, 0.28, 1.0), "grain"),
    "door_frame": Material((0.30, 0.30, 0.32, 1.0)),
    "bin": Material((0.30, 0.45, 0.35, 1.0)),
    "water": Material((0.55, 0.75, 0.95, 0.8)),
}
"""Materials of furniture, named by `world.Primitive.material`."""

WALL_PALETTE: tuple[Material, ...] = (
    Material((0.86, 0.85, 0.80, 1.0), "noise"),
    Material((0.80, 0.83, 0.84, 1.0), "noise"),
    Material((0.88, 0.84, 0.76, 1.0), "noise"),
)
FLOOR_PALETTE: tuple[Material, ...] = (
    Material((0.55, 0.55, 0.53, 1.0), "checker"),
    Material((0.62, 0.52, 0.40, 1.0), "grain"),
    Material((0.45, 0.48, 0.50, 1.0), "noise"),
)
CEILING = Material((0.93, 0.93, 0.92, 1.0))
