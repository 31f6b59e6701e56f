"""The scene's material palette: names the world model uses, colours and textures the 3D
scene gives them.

Walls, floors, ceilings and lights come from palettes shared by every category, picked per
building (walls, ceilings, lights) or per room (floors) by the seed, whatever the room's
category, so no category can be told by its colour alone.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """A surface: base colour RGBA in [0, 1] and an optional procedural texture kind
    (one of None, "noise", "grain", "checker", "stripes", "books", "screen", "tiles",
    "poster", "mirror", "fins", "sign", "window", "veneer", and for walls "plaster",
    "masonry")."""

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
    "fabric_green": Material((0.12, 0.38, 0.22, 1.0), "noise"),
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
    "door": Material((0.55, 0.40, 0.28, 1.0), "veneer"),
    "door_frame": Material((0.30, 0.30, 0.32, 1.0), "noise"),
    "bin": Material((0.30, 0.45, 0.35, 1.0)),
    "water": Material((0.55, 0.75, 0.95, 0.8)),
    # kitchens and washrooms
    "laminate_grey": Material((0.62, 0.64, 0.66, 1.0), "noise"),
    "laminate_beige": Material((0.80, 0.74, 0.62, 1.0), "noise"),
    "laminate_blue": Material((0.42, 0.55, 0.68, 1.0), "noise"),
    "mirror": Material((0.78, 0.84, 0.88, 1.0), "mirror"),
    "steel": Material((0.80, 0.81, 0.83, 1.0), "noise"),
    "red": Material((0.78, 0.10, 0.08, 1.0)),
    # shared wall detail (every category has it, so none is told by it)
    "skirting": Material((0.22, 0.22, 0.24, 1.0), "noise"),
    "socket": Material((0.90, 0.90, 0.88, 1.0), "sign"),
    "radiator": Material((0.92, 0.92, 0.90, 1.0), "fins"),
    "sign": Material((0.20, 0.28, 0.40, 1.0), "sign"),
    "window": Material((0.62, 0.76, 0.92, 1.0), "window"),
    "window_frame": Material((0.88, 0.89, 0.90, 1.0), "noise"),
    "light_panel": Material((0.99, 0.99, 0.97, 1.0)),
    "poster_a": Material((0.93, 0.90, 0.82, 1.0), "poster"),
    "poster_b": Material((0.20, 0.30, 0.52, 1.0), "poster"),
    "poster_c": Material((0.85, 0.45, 0.20, 1.0), "poster"),
    "poster_d": Material((0.25, 0.45, 0.30, 1.0), "poster"),
    "picture_frame": Material((0.12, 0.12, 0.12, 1.0)),
    "lamp": Material((0.95, 0.88, 0.62, 1.0)),
}
"""Materials of furniture, named by `world.Primitive.material`."""

WALL_PALETTE: tuple[Material, ...] = (
    Material((0.86, 0.85, 0.80, 1.0), "plaster"),
    Material((0.80, 0.83, 0.84, 1.0), "plaster"),
    Material((0.88, 0.84, 0.76, 1.0), "masonry"),
    Material((0.82, 0.82, 0.80, 1.0), "masonry"),
)
"""Wall surfaces, one picked per building; both kinds carry fine detail everywhere, so a
feature matcher finds corners on any stretch of wall."""
FLOOR_PALETTE: tuple[Material, ...] = (
    Material((0.55, 0.55, 0.53, 1.0), "checker"),
    Material((0.62, 0.52, 0.40, 1.0), "grain"),
    Material((0.45, 0.48, 0.50, 1.0), "noise"),
    Material((0.34, 0.37, 0.46, 1.0), "noise"),
    Material((0.70, 0.66, 0.57, 1.0), "noise"),
    Material((0.58, 0.42, 0.34, 1.0), "checker"),
)
"""Floor finishes: one for the building's floor plane (seen in door openings) and one drawn
for each room, whatever its category."""
CEILING = Material((0.93, 0.93, 0.92, 1.0))
