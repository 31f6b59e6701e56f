"""World specs of the command line: `default`, `office:SEED`, `office-narrow:SEED` and
`floorplan:PATH`."""

from __future__ import annotations

import numpy as np

from mission.backends.sim.errors import WorldSpecError
from mission.backends.sim.world import World

WORLD_SPECS = "default | office:SEED | office-narrow:SEED | floorplan:PATH"
"""The accepted forms, for help texts and error messages."""


def load_world(spec: str, seed: int = 0) -> World:
    """The world a spec names.

    `default` is the procedural office of `generator.DEFAULT_SEED`; `office:SEED` the one of
    SEED, `office-narrow:SEED` its form with narrow rooms; `floorplan:PATH` the real plan PATH
    with its `_gt_segmentation` file beside it, categories and furniture drawn with `seed`.
    A generated building is the same whatever `seed`: there `seed` (≥ 0) draws only the
    robot's start in a corridor, and 0 keeps the building's own start. Raises WorldSpecError
    naming a bad spec or seed.
    """
    if seed < 0:
        raise WorldSpecError(f"world seed {seed} must be >= 0")
    text = spec.strip()
    kind, sep, value = text.partition(":")
    if text == "default":
        from mission.backends.sim.generator import DEFAULT_SEED, generate_office

        world = generate_office(DEFAULT_SEED)
        world.name = "default"
        return _with_start(world, seed)
    if sep and kind in ("office", "office-narrow"):
        try:
            office_seed = int(value)
        except ValueError:
            raise WorldSpecError(f"world spec {spec!r}: seed {value!r} is not an integer") from None
        from mission.backends.sim.generator import generate_office

        return _with_start(generate_office(office_seed, narrow=kind == "office-narrow"), seed)
    if sep and kind == "floorplan" and value:
        from mission.backends.sim.floorplan import build_floorplan

        return build_floorplan(value, seed)
    raise WorldSpecError(f"unknown world spec {spec!r}; expected {WORLD_SPECS}")


def _with_start(world: World, seed: int) -> World:
    """`world` (a generated building) with the start of `seed`: its own for 0, otherwise one
    drawn in a corridor from the building's seed and `seed`."""
    from mission.backends.sim.generator import pick_start

    if seed:
        world.start = pick_start(world, np.random.default_rng([world.seed, seed]), "corridor")
    return world
