"""The paper's evaluation protocol: repeated random splits by place, per-category accuracy.

Each method is anything with `fit(train_idx)` and `predict(test_idx) -> labels` over one
shared list of N places; the protocol draws, per category, `train_per_category` places for
training and tests on the rest, `repeats` times, and reports per-category mean ± std.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from perception.categories import CATEGORIES, display_name
from perception.errors import ClassifierError


class Method(Protocol):
    """A classifier under evaluation, indexed by place number."""

    def fit(self, train_idx: np.ndarray) -> None: ...

    def predict(self, test_idx: np.ndarray) -> np.ndarray: ...


def split_by_place(
    labels: np.ndarray, train_per_category: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """(train_idx, test_idx): per category `train_per_category` random places train, the
    rest test, so no test place is seen in training. Raises when a category has too few."""
    train, test = [], []
    for c in range(len(CATEGORIES)):
        idx = np.flatnonzero(labels == c)
        if idx.size <= train_per_category:
            raise ClassifierError(
                f"category {CATEGORIES[c]} has {idx.size} places; "
                f"need more than --train-per-category {train_per_category}"
            )
        idx = rng.permutation(idx)
        train.append(idx[:train_per_category])
        test.append(idx[train_per_category:])
    return np.concatenate(train), np.concatenate(test)


def per_category_accuracy(true: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """(8,) fraction of each category's places labelled correctly (NaN for an absent one)."""
    out = np.full(len(CATEGORIES), np.nan)
    for c in range(len(CATEGORIES)):
        mask = true == c
        if mask.any():
            out[c] = float((pred[mask] == c).mean())
    return out


def confusion(true: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """(8, 8) counts, rows true category, columns predicted."""
    m = np.zeros((len(CATEGORIES), len(CATEGORIES)), dtype=np.int64)
    np.add.at(m, (true, pred), 1)
    return m


@dataclass
class MethodResult:
    """Accuracies of one method over all repeats."""

    per_category: list[list[float]] = field(default_factory=list)
    overall: list[float] = field(default_factory=list)
    confusion: np.ndarray = field(default_factory=lambda: np.zeros((8, 8), dtype=np.int64))

    def category_mean(self) -> np.ndarray:
        """(8,) mean accuracy per category over repeats."""
        return np.nanmean(np.array(self.per_category), axis=0)

    def category_std(self) -> np.ndarray:
        """(8,) standard deviation of the accuracy per category over repeats."""
        return np.nanstd(np.array(self.per_category), axis=0)

    def summary(self) -> dict[str, object]:
        """Mean and std (over repeats) per category and overall, as plain numbers."""
        return {
            "overall_mean": float(np.mean(self.overall)),
            "overall_std": float(np.std(self.overall)),
            "per_category_mean": dict(zip(CATEGORIES, self.category_mean().tolist(), strict=True)),
            "per_category_std": dict(zip(CATEGORIES, self.category_std().tolist(), strict=True)),
            "repeats": len(self.overall),
            "confusion": self.confusion.tolist(),
        }


def run_protocol(
    labels: np.ndarray,
    methods: Mapping[str, Method],
    repeats: int,
    train_per_category: int,
    rng: np.random.Generator,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, MethodResult]:
    """Evaluate every method on the same `repeats` splits; labels are (N,) category indices."""
    results = {name: MethodResult() for name in methods}
    for r in range(repeats):
        train_idx, test_idx = split_by_place(labels, train_per_category, rng)
        for name, method in methods.items():
            method.fit(train_idx)
            pred = np.asarray(method.predict(test_idx))
            true = labels[test_idx]
            res = results[name]
            res.per_category.append(per_category_accuracy(true, pred).tolist())
            res.overall.append(float((pred == true).mean()))
            res.confusion += confusion(true, pred)
        if progress:
            progress(r + 1, repeats)
    return results


class SklearnMethod:
    """A scikit-learn estimator on a fixed (N, D) feature matrix."""

    def __init__(self, features: np.ndarray, labels: np.ndarray, make: Callable[[], object]):
        self.features, self.labels, self.make = features, labels, make
        self.model: object | None = None

    def fit(self, train_idx: np.ndarray) -> None:
        self.model = self.make()
        self.model.fit(self.features[train_idx], self.labels[train_idx])  # type: ignore[attr-defined]

    def predict(self, test_idx: np.ndarray) -> np.ndarray:
        if self.model is None:
            raise ClassifierError("predict called before fit")
        return self.model.predict(self.features[test_idx])  # type: ignore[attr-defined]


def svm_model() -> object:
    """RBF SVM on standardised laser features (the paper's SVM baseline)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    return make_pipeline(StandardScaler(), SVC(C=10.0, gamma="scale"))


def adaboost_model() -> object:
    """AdaBoost of decision stumps-to-depth-2 trees (the Mozos-style baseline)."""
    from sklearn.ensemble import AdaBoostClassifier
    from sklearn.tree import DecisionTreeClassifier

    return AdaBoostClassifier(DecisionTreeClassifier(max_depth=2), n_estimators=200, random_state=0)


def colour_histogram_model() -> object:
    """Linear SVM on colour histograms: the guard against a data set colour alone separates."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import LinearSVC

    return make_pipeline(StandardScaler(), LinearSVC(C=0.1, max_iter=5000))


def colour_histogram(images: list[np.ndarray], bins: int = 8) -> np.ndarray:
    """(3·bins² ... ) feature: the normalised joint HSV hue–saturation histogram plus a value
    histogram, summed over a place's images; RGB uint8 inputs."""
    total = np.zeros(bins * bins + bins, dtype=np.float64)
    for image in images:
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        hs = cv2.calcHist([hsv], [0, 1], None, [bins, bins], [0, 180, 0, 256]).ravel()
        v = cv2.calcHist([hsv], [2], None, [bins], [0, 256]).ravel()
        total += np.concatenate([hs, v])
    return total / max(total.sum(), 1.0)


def write_table1(results: Mapping[str, MethodResult], out_dir: str | Path) -> None:
    """OUT/table1.md and table1.csv (per category mean ± std and overall, a column per method),
    OUT/results.json, and OUT/confusion_<method>.png."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(results)

    def cell(mean: float, std: float) -> str:
        return f"{100 * mean:.1f} ± {100 * std:.1f}"

    rows = [
        [display_name(c)]
        + [cell(results[n].category_mean()[k], results[n].category_std()[k]) for n in names]
        for k, c in enumerate(CATEGORIES)
    ]
    rows.append(
        ["overall"]
        + [
            cell(float(np.mean(results[n].overall)), float(np.std(results[n].overall)))
            for n in names
        ]
    )
    header = ["category", *names]
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    (out / "table1.md").write_text("\n".join(md) + "\n")
    with (out / "table1.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    summaries = {name: res.summary() for name, res in results.items()}
    (out / "results.json").write_text(json.dumps(summaries, indent=2))
    for name, res in results.items():
        _plot_confusion(res.confusion, out / f"confusion_{name}.png", name)


def _plot_confusion(matrix: np.ndarray, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    norm = matrix / np.maximum(matrix.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(6.5, 5.5), dpi=110)
    ax.imshow(norm, cmap="Blues", vmin=0.0, vmax=1.0)
    labels = [display_name(c) for c in CATEGORIES]
    ax.set_xticks(range(8), labels, rotation=45, ha="right")
    ax.set_yticks(range(8), labels)
    for i in range(8):
        for j in range(8):
            ax.text(
                j,
                i,
                f"{norm[i, j]:.2f}",
                ha="center",
                va="center",
                fontsize=7,
                color="white" if norm[i, j] > 0.5 else "black",
            )
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"confusion: {title}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
