"""Image augmentation for training: flips, crops and photometric jitter, seeded by a Generator."""

from __future__ import annotations

import numpy as np


def augment(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A randomly flipped, cropped (80–100 % of each side) and brightness/contrast-jittered
    copy of an (H, W, 3) uint8 image; same dtype, possibly smaller."""
    h, w = image.shape[:2]
    if rng.random() < 0.5:
        image = image[:, ::-1]
    ch, cw = int(h * rng.uniform(0.8, 1.0)), int(w * rng.uniform(0.8, 1.0))
    y0, x0 = int(rng.integers(0, h - ch + 1)), int(rng.integers(0, w - cw + 1))
    crop = image[y0 : y0 + ch, x0 : x0 + cw].astype(np.float32)
    gain, bias = rng.uniform(0.8, 1.2), rng.uniform(-20.0, 20.0)
    return np.clip(crop * gain + bias, 0, 255).astype(np.uint8)
