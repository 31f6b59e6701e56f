"""The pooled head as logistic regression: the optimum scikit-learn finds, put into a
`PooledHead`; C chosen by cross-validation over buildings; one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from sklearn.linear_model import LogisticRegression

from perception.categories import CATEGORIES
from perception.classifier.backbones import PooledHead
from perception.classifier.pooled_logistic import fit_pooled_logistic
from perception.errors import ClassifierError

K = len(CATEGORIES)


def _places(
    per_category: int, buildings: int, noise: float, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(P, 8, 16) view features around a mean per category, labels, buildings dealt in turn."""
    rng = np.random.default_rng(seed)
    means = rng.normal(0.0, 1.0, (K, 16))
    labels = np.repeat(np.arange(K), per_category)
    features = means[labels][:, None, :] + rng.normal(0.0, noise, (len(labels), 8, 16))
    return features.astype(np.float32), labels, [f"b{k % buildings}" for k in range(len(labels))]


def test_the_head_is_the_regression_on_the_views_pooled_and_standardised() -> None:
    features, labels, buildings = _places(6, 3, noise=2.0)
    fit = fit_pooled_logistic(features, labels, buildings, cs=(0.05,))
    assert fit.c == 0.05 and fit.cv_errors == {} and fit.folds == 0
    pooled = PooledHead.pool(torch.from_numpy(features)).numpy()
    z = (pooled - pooled.mean(axis=0)) / np.maximum(pooled.std(axis=0), 1e-3)
    expected = LogisticRegression(C=0.05, max_iter=3000).fit(z, labels).predict_log_proba(z)
    with torch.no_grad():
        got = torch.log_softmax(fit.head(torch.from_numpy(features)), dim=1).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-4)
    # the same places give the same head (no seed in the fit)
    again = fit_pooled_logistic(features, labels, buildings, cs=(0.05,))
    assert torch.equal(again.head.linear.weight, fit.head.linear.weight)


def test_c_is_the_one_with_fewest_held_out_errors_the_smallest_of_a_tie() -> None:
    noisy = _places(10, 5, noise=6.0)
    fit = fit_pooled_logistic(*noisy, cs=(1e-4, 0.01, 1.0), rng=np.random.default_rng(1))
    assert fit.folds == 4 and set(fit.cv_errors) == {1e-4, 0.01, 1.0}
    fewest = min(fit.cv_errors.values())
    assert fit.cv_errors[fit.c] == fewest and all(
        c >= fit.c for c, e in fit.cv_errors.items() if e == fewest
    )
    assert sum(fit.cv_errors.values()) > 0  # a set hard enough that held-out places are missed
    # places told apart by their means alone: no C errs, so the most regularised is kept
    easy = _places(4, 2, noise=0.01)
    fit = fit_pooled_logistic(*easy, cs=(1.0, 0.01, 0.1))
    assert fit.folds == 2 and set(fit.cv_errors.values()) == {0} and fit.c == 0.01


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("one building", "needs places of 2 or more buildings, not 1"),
        ("a negative C", "must be positive numbers"),
        ("a category without places", "the pooling set has 0 places of laboratory"),
        ("labels short", "labels and"),
        ("a fold of one category", "places of one category"),
    ],
)
def test_bad_input_gives_one_line(change: str, message: str) -> None:
    features, labels, buildings = _places(3, 2, noise=1.0)
    cs: tuple[float, ...] = (0.01, 0.1)
    if change == "one building":
        buildings = ["b0"] * len(labels)
    elif change == "a negative C":
        cs = (0.01, -1.0)
    elif change == "a category without places":
        labels = np.where(labels == 3, 2, labels)
    elif change == "a fold of one category":  # building b1 holds every place but one corridor
        buildings = ["b0"] + ["b1"] * (len(labels) - 1)
    else:
        labels = labels[:-1]
    with pytest.raises(ClassifierError, match=message):
        fit_pooled_logistic(features, labels, buildings, cs)
