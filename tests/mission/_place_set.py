"""A tiny place data set built once per test process (through the CLI) for the perception
commands' tests: 2 places per category in 2 generated offices, 160×120 images."""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

from mission.cli import main

TINY_ARGS = [
    "--per-category",
    "2",
    "--seed",
    "3",
    "--buildings",
    "2",
    "--floorplans",
    "none",
    "--width",
    "160",
    "--height",
    "120",
]


@functools.cache
def tiny_place_set() -> Path:
    """The folder of the shared tiny data set (built on first use, removed at exit)."""
    root = Path(tempfile.mkdtemp(prefix="se_places_"))
    atexit.register(shutil.rmtree, root, True)
    out = root / "set"
    rc = main(["dataset", "build", "--out", str(out), *TINY_ARGS])
    if rc != 0:
        raise RuntimeError(f"building the tiny data set failed with exit code {rc}")
    return out


TINY_SOLVER = """base_lr: 0.01
lr_policy: fixed
max_iter: 60
test_interval: 30
batch_size: 32
"""


@functools.cache
def tiny_model() -> Path:
    """A views model (frozen EfficientNet-Lite0 + head) trained on the tiny set in 60 steps."""
    data = tiny_place_set()
    solver = data.parent / "tiny_solver.yaml"
    solver.write_text(TINY_SOLVER)
    model = data.parent / "model" / "tiny.safetensors"
    rc = main(
        [
            "train",
            "--data",
            str(data),
            "--arch",
            "efficientnet_lite0",
            "--input",
            "views",
            "--out",
            str(model),
            "--solver",
            str(solver),
            "--augment",
            "0",
            "--val-fraction",
            "0.5",
        ]
    )
    if rc != 0:
        raise RuntimeError(f"training the tiny model failed with exit code {rc}")
    return model
