"""A `PooledHead` fitted as L2-regularised multinomial logistic regression to its optimum
(scikit-learn's L-BFGS): one answer for given places, no learning-rate schedule and no seed to
it. Its inverse regularisation strength C is chosen from a grid by cross-validation over
buildings: each fold holds out whole buildings, as a new building is what the head will meet.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression

from perception.categories import CATEGORIES
from perception.classifier.backbones import PooledHead
from perception.classifier.training import Progress
from perception.errors import ClassifierError

DEFAULT_CS = (0.001, 0.003, 0.01, 0.03, 0.1)
"""The grid of C tried by default (scikit-learn's C: the log-loss summed over the places is
weighed C times against ½‖w‖², on standardised features)."""

MAX_FOLDS = 4
MAX_ITER = 3000


@dataclass(frozen=True)
class PooledFit:
    """A fitted head, the C it was fitted with, and the cross-validation behind that choice:
    `cv_errors[C]` places misnamed when held out with their building (empty for one C)."""

    head: PooledHead
    c: float
    cv_errors: dict[float, int]
    folds: int


def fit_pooled_logistic(
    features: np.ndarray,
    labels: np.ndarray,
    buildings: Sequence[str],
    cs: Sequence[float] = DEFAULT_CS,
    rng: np.random.Generator | None = None,
    progress: Progress | None = None,
) -> PooledFit:
    """A `PooledHead` on (P, V, D) features of P places labelled (P,) in `buildings` (P,).

    With more than one C, buildings are dealt at random (`rng`) into min(4, buildings) folds;
    the C with the fewest held-out errors wins (the smallest C of a tie, the most regularised),
    and the head is refitted on all places with it. Raises ClassifierError for a C ≤ 0, for a
    category with fewer than 2 places, or for a grid on places of one building."""
    p, _, d = features.shape
    labels = np.asarray(labels)
    groups = np.asarray(buildings)
    if labels.shape != (p,) or groups.shape != (p,):
        raise ClassifierError(f"{labels.shape} labels and {groups.shape} buildings for {p} places")
    if not cs or any(not (np.isfinite(c) and c > 0) for c in cs):
        raise ClassifierError(f"C values {list(cs)} must be positive numbers")
    check_pooling_labels(labels)
    n_buildings = len(np.unique(groups))
    if len(cs) > 1 and n_buildings < 2:
        raise ClassifierError(
            f"choosing C by cross-validation needs places of 2 or more buildings, not "
            f"{n_buildings}; give one C"
        )
    pooled = PooledHead.pool(torch.from_numpy(features.astype(np.float32))).numpy()
    folds = min(MAX_FOLDS, n_buildings) if len(cs) > 1 else 0
    fits = folds * len(cs) + 1
    cv_errors: dict[float, int] = {}
    if folds:
        cv_errors = _cross_validate(pooled, labels, groups, cs, folds, rng, progress, fits)
    best = min(cs, key=lambda c: (cv_errors.get(c, 0), c))
    clf, centre, scale = _fit(pooled, labels, best)
    if progress is not None:
        progress(fits, fits)
    head = PooledHead(d, len(CATEGORIES))
    with torch.no_grad():
        head.centre.copy_(torch.from_numpy(centre))
        head.scale.copy_(torch.from_numpy(scale))
        head.linear.weight.copy_(torch.from_numpy(clf.coef_.astype(np.float32)))
        head.linear.bias.copy_(torch.from_numpy(clf.intercept_.astype(np.float32)))
    return PooledFit(head.eval(), best, cv_errors, folds)


def check_pooling_labels(labels: np.ndarray) -> None:
    """Raises ClassifierError naming a category with fewer than 2 of the (P,) labelled places
    (a caller can check before it computes the places' features)."""
    counts = np.bincount(np.asarray(labels), minlength=len(CATEGORIES))
    if counts.min() < 2:
        short = CATEGORIES[int(np.argmin(counts))]
        raise ClassifierError(
            f"the pooling set has {int(counts.min())} places of {short}; it needs 2 or more of "
            "every category"
        )


def _cross_validate(
    pooled: np.ndarray,
    labels: np.ndarray,
    groups: np.ndarray,
    cs: Sequence[float],
    folds: int,
    rng: np.random.Generator | None,
    progress: Progress | None,
    fits: int,
) -> dict[float, int]:
    """Held-out errors per C: the buildings dealt at random into `folds` folds, each fold's
    places named by a regression fitted on the others'. `progress` counts fits out of `fits`."""
    dealt = (rng or np.random.default_rng(0)).permutation(np.unique(groups))
    fold_of = {b: k % folds for k, b in enumerate(dealt)}
    fold = np.array([fold_of[b] for b in groups])
    errors: dict[float, int] = {}
    done = 0
    for c in cs:
        errors[c] = 0
        for k in range(folds):
            held = fold == k
            clf, centre, scale = _fit(pooled[~held], labels[~held], c)
            errors[c] += int((clf.predict((pooled[held] - centre) / scale) != labels[held]).sum())
            done += 1
            if progress is not None:
                progress(done, fits)
    return errors


def _fit(
    pooled: np.ndarray, labels: np.ndarray, c: float
) -> tuple[LogisticRegression, np.ndarray, np.ndarray]:
    """Logistic regression on (N, 2D) pooled features standardised by their own mean and std
    (returned with it). Raises ClassifierError where L-BFGS does not converge or the places
    are of one category (a fold of a small set can leave the others only that)."""
    centre = pooled.mean(axis=0)
    scale = np.maximum(pooled.std(axis=0), 1e-3)
    if len(np.unique(labels)) < 2:
        raise ClassifierError(
            f"a pooled head cannot be fitted on places of one category ({len(labels)} places); "
            "give more buildings or one C"
        )
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        try:
            clf = LogisticRegression(C=c, max_iter=MAX_ITER).fit((pooled - centre) / scale, labels)
        except ConvergenceWarning as exc:
            raise ClassifierError(
                f"the pooled head with C {c} did not converge in {MAX_ITER} iterations"
            ) from exc
    return clf, centre, scale
