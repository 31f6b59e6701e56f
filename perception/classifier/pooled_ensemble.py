"""An ensemble's place-level head: the members' features of each view of a data set the
members did not train on, pooled over each place's 8 views (mean and max) and fitted as one
linear `PooledHead` (MVCNN-style view pooling, in place of averaging per-view decisions), by
logistic regression with its strength cross-validated over buildings
(perception.classifier.pooled_logistic).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import torch

from perception.classifier.checkpoint import ModelInfo
from perception.classifier.dataset import PlaceRecord, read_rgb
from perception.classifier.ensemble import PlaceEnsemble
from perception.classifier.pooled_logistic import (
    DEFAULT_CS,
    PooledFit,
    check_pooling_labels,
    fit_pooled_logistic,
)
from perception.classifier.preprocess import to_batch
from perception.classifier.training import Progress
from perception.errors import ClassifierError
from perception.views import N_VIEWS


def ensemble_view_features(
    ensemble: PlaceEnsemble,
    info: ModelInfo,
    records: Sequence[PlaceRecord],
    progress: Progress | None = None,
) -> np.ndarray:
    """(P, 8, M · D) float32: every member's features of every view of every place.

    Raises ClassifierError naming a place that does not have exactly 8 views."""
    out = []
    ensemble.eval()
    with torch.inference_mode():
        for k, record in enumerate(records):
            if len(record.views) != N_VIEWS:
                raise ClassifierError(
                    f"place {record.place_id!r} has {len(record.views)} views; a pooled "
                    f"ensemble pools {N_VIEWS}"
                )
            views = [read_rgb(p) for p in record.views]
            batch = to_batch(views, info.preprocessing, f"place {record.place_id!r} view")
            out.append(ensemble.member_features(batch).flatten(1).numpy())
            if progress is not None:
                progress(k + 1, len(records))
    return np.stack(out).astype(np.float32)


def pool_ensemble(
    ensemble: PlaceEnsemble,
    info: ModelInfo,
    records: Sequence[PlaceRecord],
    cs: Sequence[float] = DEFAULT_CS,
    rng: np.random.Generator | None = None,
    progress: Progress | None = None,
    fit_progress: Progress | None = None,
) -> tuple[PlaceEnsemble, ModelInfo, PooledFit]:
    """The ensemble given a `PooledHead` fitted on `records` (`views_pooled` input) with the
    best of `cs` (`rng` deals the buildings into folds): its members unchanged, their own
    heads kept in the file but not used. `progress` counts places, `fit_progress` fits.

    The places should be ones the members never saw (their features on training places are
    more confident than on new ones). Raises ClassifierError for an ensemble that is already
    pooled or for fewer than two places of some category."""
    if ensemble.pooled_head is not None or info.input_mode != "views":
        raise ClassifierError("the ensemble is pooled already; pool an ensemble of views models")
    labels = np.array([r.label for r in records])
    check_pooling_labels(labels)  # before the features, the long part
    features = ensemble_view_features(ensemble, info, records, progress)
    buildings = [r.building for r in records]
    fit = fit_pooled_logistic(features, labels, buildings, cs, rng, fit_progress)
    ensemble.pooled_head = fit.head
    return ensemble.eval(), replace(info, input_mode="views_pooled"), fit
