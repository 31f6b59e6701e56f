"""The paper's Caffe solver settings as a YAML-backed dataclass, and its step learning rate."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import yaml

from perception.errors import ClassifierError
from perception.yaml_io import safe_load


@dataclass(frozen=True)
class SolverConfig:
    """SGD settings in Caffe's names. lr at iteration i = base_lr · gamma^floor(i / stepsize)
    for lr_policy "step" (the paper's), base_lr throughout for "fixed". `clip_gradients` > 0
    scales the gradient down to that L2 norm where it is longer (Caffe's; 0 = off)."""

    base_lr: float = 1e-4
    lr_policy: str = "step"
    gamma: float = 0.1
    stepsize: int = 2000
    momentum: float = 0.9
    weight_decay: float = 5e-4
    max_iter: int = 4000
    test_interval: int = 500
    batch_size: int = 32
    clip_gradients: float = 0.0

    def __post_init__(self) -> None:
        if self.lr_policy not in ("step", "fixed"):
            raise ClassifierError(f"solver lr_policy {self.lr_policy!r} must be 'step' or 'fixed'")
        for name in ("base_lr", "gamma", "stepsize", "max_iter", "test_interval", "batch_size"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ClassifierError(f"solver {name}={value!r} must be a positive number")
        if not (isinstance(self.clip_gradients, int | float) and self.clip_gradients >= 0):
            raise ClassifierError(f"solver clip_gradients={self.clip_gradients!r} must be >= 0")
        for name in ("momentum", "weight_decay"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0 <= value < 1):
                raise ClassifierError(f"solver {name}={value!r} must be in [0, 1)")

    def learning_rate(self, iteration: int) -> float:
        """The learning rate at `iteration` (0-based)."""
        if self.lr_policy == "fixed":
            return self.base_lr
        return self.base_lr * self.gamma ** (iteration // self.stepsize)

    @staticmethod
    def from_yaml(path: str | Path) -> SolverConfig:
        """Read a solver YAML; unknown keys and wrong types are errors naming the key."""
        path = Path(path)
        try:
            raw = safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            raise ClassifierError(f"solver file {str(path)!r} is unreadable: {err}") from err
        if not isinstance(raw, dict):
            raise ClassifierError(f"solver file {str(path)!r} must hold a mapping")
        known = {f.name: f.type for f in fields(SolverConfig)}
        unknown = sorted(set(raw) - set(known))
        if unknown:
            raise ClassifierError(f"solver file {str(path)!r} has unknown keys {unknown}")
        ints = ("stepsize", "max_iter", "test_interval", "batch_size")
        for key in ints:
            if key in raw and not isinstance(raw[key], int):
                raise ClassifierError(f"solver {key}={raw[key]!r} must be an integer")
        return SolverConfig(**raw)

    def as_dict(self) -> dict[str, object]:
        """The settings as a plain dict (for YAML and reports)."""
        return asdict(self)
