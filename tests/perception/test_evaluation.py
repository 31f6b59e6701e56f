"""The evaluation protocol: splits by place, per-category accuracy, and the table files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from perception.categories import CATEGORIES
from perception.classifier.evaluation import (
    SklearnMethod,
    colour_histogram,
    per_category_accuracy,
    run_protocol,
    split_by_place,
    svm_model,
    write_table1,
)
from perception.errors import ClassifierError

LABELS = np.repeat(np.arange(8), 12)


def test_split_keeps_train_and_test_places_apart_with_the_asked_counts() -> None:
    train, test = split_by_place(LABELS, 8, np.random.default_rng(0))
    assert set(train).isdisjoint(test)
    assert len(train) + len(test) == len(LABELS)
    assert np.bincount(LABELS[train]).tolist() == [8] * 8
    assert np.bincount(LABELS[test]).tolist() == [4] * 8


def test_split_refuses_too_few_places() -> None:
    with pytest.raises(ClassifierError, match="category corridor has 12 places"):
        split_by_place(LABELS, 12, np.random.default_rng(0))


def test_per_category_accuracy() -> None:
    true = np.array([0, 0, 1, 1])
    pred = np.array([0, 1, 1, 1])
    acc = per_category_accuracy(true, pred)
    assert acc[0] == 0.5 and acc[1] == 1.0 and np.isnan(acc[2])


class _Oracle:
    def fit(self, train_idx: np.ndarray) -> None:
        self.seen = set(train_idx.tolist())

    def predict(self, test_idx: np.ndarray) -> np.ndarray:
        assert self.seen.isdisjoint(test_idx.tolist())  # never tested on a training place
        return LABELS[test_idx]


class _Constant:
    def fit(self, train_idx: np.ndarray) -> None:
        pass

    def predict(self, test_idx: np.ndarray) -> np.ndarray:
        return np.zeros(len(test_idx), dtype=int)


def test_protocol_scores_methods_on_the_same_splits_and_writes_table1(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    feats = LABELS[:, None] + rng.normal(0, 0.05, (len(LABELS), 4))
    methods = {
        "oracle": _Oracle(),
        "constant": _Constant(),
        "svm": SklearnMethod(feats, LABELS, svm_model),
    }
    results = run_protocol(LABELS, methods, repeats=3, train_per_category=8, rng=rng)
    assert results["oracle"].overall == [1.0, 1.0, 1.0]
    assert results["constant"].overall == pytest.approx([1 / 8] * 3)
    assert results["svm"].overall == [1.0, 1.0, 1.0]
    assert results["constant"].category_mean()[0] == 1.0
    write_table1(results, tmp_path)
    md = (tmp_path / "table1.md").read_text()
    assert "| overall | 100.0 ± 0.0 | 12.5 ± 0.0 | 100.0 ± 0.0 |" in md
    rows = list(csv.reader((tmp_path / "table1.csv").open()))
    assert rows[0] == ["category", "oracle", "constant", "svm"] and len(rows) == 10
    summary = json.loads((tmp_path / "results.json").read_text())
    assert summary["oracle"]["repeats"] == 3
    assert set(summary["svm"]["per_category_mean"]) == set(CATEGORIES)
    assert (tmp_path / "confusion_svm.png").stat().st_size > 1000


def test_colour_histogram_tells_colours_apart() -> None:
    red = np.zeros((20, 20, 3), np.uint8)
    red[..., 0] = 200
    blue = np.zeros((20, 20, 3), np.uint8)
    blue[..., 2] = 200
    h_red, h_blue = colour_histogram([red]), colour_histogram([blue])
    assert h_red.sum() == pytest.approx(1.0)
    assert np.abs(h_red - h_blue).sum() > 0.5
