"""Where the place classifier shipped in the package lives (the default of `classify`)."""

from __future__ import annotations

from pathlib import Path

SHIPPED_MODEL_NAME = "place_classifier.safetensors"
"""File name of the shipped model inside perception/classifier/shipped/."""


def shipped_model_path() -> Path:
    """Path of the shipped model: an ensemble of two EfficientNet-Lite0 models with their last
    3 blocks trained and a head on their features pooled over a place's views, `views_pooled`
    input (README, "Place classifier", says how it was trained)."""
    return Path(__file__).resolve().parent / "shipped" / SHIPPED_MODEL_NAME
