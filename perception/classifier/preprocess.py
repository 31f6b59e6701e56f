"""Images (uint8 RGB) → normalised tensors for a backbone, with input checks."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
import torch

from perception.classifier.backbones import Preprocessing
from perception.errors import ClassifierError


def check_image(image: np.ndarray, name: str) -> None:
    """Raise ClassifierError naming `name` unless `image` is a usable (H, W, 3) uint8 RGB image."""
    if not isinstance(image, np.ndarray):
        raise ClassifierError(f"{name} is a {type(image).__name__}, not an image array")
    if image.dtype != np.uint8:
        raise ClassifierError(f"{name} has dtype {image.dtype}; expected uint8 RGB")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ClassifierError(f"{name} has shape {image.shape}; expected (H, W, 3) RGB")
    if image.shape[0] < 8 or image.shape[1] < 8:
        raise ClassifierError(f"{name} is only {image.shape[1]}x{image.shape[0]} px")
    if int(image.max()) <= 5:
        raise ClassifierError(f"{name} is all black (max value {int(image.max())})")


def to_batch(
    images: Sequence[np.ndarray], prep: Preprocessing, names: str = "image"
) -> torch.Tensor:
    """N RGB images of any size → (N, 3, S, S) float32, resized to S = prep.input_size and
    normalised as (x/255 − mean) / std. The n-th image is called f"{names} {n}" in errors."""
    if len(images) == 0:
        raise ClassifierError("no images to classify")
    size = prep.input_size
    mean = np.asarray(prep.mean, dtype=np.float32)
    std = np.asarray(prep.std, dtype=np.float32)
    out = np.empty((len(images), size, size, 3), dtype=np.float32)
    for i, image in enumerate(images):
        check_image(image, f"{names} {i}")
        interp = cv2.INTER_AREA if min(image.shape[:2]) > size else cv2.INTER_LINEAR
        resized = cv2.resize(image, (size, size), interpolation=interp)
        out[i] = (resized.astype(np.float32) / 255.0 - mean) / std
    return torch.from_numpy(out.transpose(0, 3, 1, 2).copy())
