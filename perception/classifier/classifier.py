"""Classify a place from its 8 views or its panorama into the eight categories.

`views` input classifies each view and fuses them by the mean of their log-probabilities
(the product of the per-view distributions, renormalised); `views_pooled` input pools the
views' backbone features (mean and max over views) into one place-level head; `panorama`
input resizes the stitched panorama to the network's square input, as the paper does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from perception.categories import CATEGORIES
from perception.classifier.checkpoint import ModelInfo, load_checkpoint
from perception.classifier.preprocess import to_batch
from perception.errors import ClassifierError
from perception.views import N_VIEWS


@dataclass(frozen=True)
class Classification:
    """A place's distribution over `CATEGORIES` ((8,) float64, sums to 1) and its label."""

    probabilities: np.ndarray
    label: str

    @staticmethod
    def from_log_probabilities(log_p: np.ndarray) -> Classification:
        """Normalise (8,) log-probabilities and take Label = argmax_j p(label_j | z)."""
        p = np.exp(log_p - log_p.max())
        p /= p.sum()
        return Classification(p, CATEGORIES[int(np.argmax(p))])

    def as_dict(self) -> dict[str, float]:
        """{category: probability}, in `CATEGORIES` order."""
        return {c: float(v) for c, v in zip(CATEGORIES, self.probabilities, strict=True)}


def fuse_views(log_probabilities: np.ndarray) -> np.ndarray:
    """(V, 8) per-view log-probabilities → (8,) fused by their mean."""
    if log_probabilities.ndim != 2 or log_probabilities.shape[1] != len(CATEGORIES):
        raise ClassifierError(f"per-view log-probabilities of shape {log_probabilities.shape}")
    return log_probabilities.mean(axis=0)


class PlaceClassifier:
    """A loaded model; `classify(views=…)` or `classify(panorama=…)` as its input mode asks.

    With `runtime="onnx"` the network runs in onnxruntime from an ONNX file exported next to
    the checkpoint (made on first use), else in torch eager mode.
    """

    def __init__(self, checkpoint: str | Path, runtime: str = "torch", threads: int = 2) -> None:
        if runtime not in ("torch", "onnx"):
            raise ClassifierError(f"unknown runtime {runtime!r}; expected 'torch' or 'onnx'")
        self.path = Path(checkpoint)
        self.net, self.info = load_checkpoint(self.path)
        self.runtime = runtime
        self._threads = threads
        self._session = None
        if runtime == "onnx":
            from perception.classifier.onnx_runtime import open_session

            self._session = open_session(self.net, self.info, self.path, threads)

    @property
    def model_info(self) -> ModelInfo:
        """What the checkpoint says about the network."""
        return self.info

    def log_probabilities(self, images: Sequence[np.ndarray], names: str = "view") -> np.ndarray:
        """(N, 8) log-probabilities of N RGB uint8 images; for a `views_pooled` model the N
        images are one place's views and the result is (1, 8)."""
        batch = to_batch(images, self.info.preprocessing, names)
        if self._session is not None:
            logits = torch.from_numpy(self._session.run(None, {"images": batch.numpy()})[0])
        else:
            with torch.inference_mode():
                logits = self.net(batch)
        return torch.log_softmax(logits.double(), dim=1).numpy()

    def classify(
        self, views: Sequence[np.ndarray] | None = None, panorama: np.ndarray | None = None
    ) -> Classification:
        """Classify one place from the input this model was trained on."""
        if self.info.input_mode in ("views", "views_pooled"):
            if views is None or len(views) == 0:
                raise ClassifierError(f"model {str(self.path)!r} classifies views; none given")
            if self.info.input_mode == "views_pooled":
                if len(views) != N_VIEWS:
                    raise ClassifierError(
                        f"model {str(self.path)!r} pools the {N_VIEWS} views of a place; "
                        f"got {len(views)}"
                    )
                return Classification.from_log_probabilities(self.log_probabilities(views)[0])
            return Classification.from_log_probabilities(fuse_views(self.log_probabilities(views)))
        if panorama is None:
            raise ClassifierError(f"model {str(self.path)!r} classifies panoramas; none given")
        return Classification.from_log_probabilities(
            self.log_probabilities([panorama], "panorama")[0]
        )
