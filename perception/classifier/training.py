"""Training the place network with the paper's SGD solver.

Two ways: `train_head` fits the linear head on cached features of a frozen pretrained
backbone (cheap: features are computed once, augmented copies included); `train_network`
trains every weight from images (AlexNet from scratch, or full fine-tuning).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from perception.classifier.augment import augment
from perception.classifier.backbones import Backbone, Preprocessing
from perception.classifier.preprocess import to_batch
from perception.classifier.solver import SolverConfig
from perception.errors import ClassifierError

Progress = Callable[[int, int], None]
"""Called as progress(done, total) after each iteration."""


@dataclass
class TrainingCurves:
    """Loss per iteration, test accuracy every `test_interval` iterations (paper Fig. 12)."""

    iterations: list[int] = field(default_factory=list)
    loss: list[float] = field(default_factory=list)
    test_iterations: list[int] = field(default_factory=list)
    test_accuracy: list[float] = field(default_factory=list)


def extract_features(
    backbone: Backbone,
    images: Sequence[np.ndarray],
    prep: Preprocessing,
    batch_size: int = 32,
    progress: Progress | None = None,
) -> np.ndarray:
    """(N, D) float32 features of N RGB uint8 images through a frozen backbone."""
    backbone.eval()
    out = np.empty((len(images), backbone.feature_dim), dtype=np.float32)
    with torch.inference_mode():
        for start in range(0, len(images), batch_size):
            chunk = images[start : start + batch_size]
            out[start : start + len(chunk)] = backbone(to_batch(chunk, prep)).numpy()
            if progress:
                progress(start + len(chunk), len(images))
    return out


def augmented_copies(
    images: Sequence[np.ndarray], copies: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """The images followed by `copies` augmented versions of each (image-major order)."""
    out = list(images)
    for _ in range(copies):
        out += [augment(img, rng) for img in images]
    return out


def _sgd(params: Sequence[nn.Parameter], solver: SolverConfig) -> torch.optim.SGD:
    return torch.optim.SGD(
        params, lr=solver.base_lr, momentum=solver.momentum, weight_decay=solver.weight_decay
    )


def _check_labels(n: int, labels: np.ndarray, num_classes: int) -> torch.Tensor:
    labels = np.asarray(labels)
    if labels.shape != (n,):
        raise ClassifierError(f"{labels.shape[0] if labels.ndim else 0} labels for {n} samples")
    if n == 0:
        raise ClassifierError("no training samples")
    if labels.min() < 0 or labels.max() >= num_classes:
        raise ClassifierError(f"labels outside 0..{num_classes - 1}: {sorted(set(labels))}")
    return torch.from_numpy(labels.astype(np.int64))


def train_head(
    head: nn.Linear,
    features: np.ndarray,
    labels: np.ndarray,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[nn.Module], float] | None = None,
    progress: Progress | None = None,
) -> TrainingCurves:
    """Fit `head` in place on (N, D) cached features with integer labels (N,).

    `evaluate(head)` returns the test accuracy, called every `test_interval` iterations.
    """
    x = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
    y = _check_labels(len(x), labels, head.out_features)
    return _run_sgd(head, lambda idx: (x[idx], y[idx]), len(x), solver, rng, evaluate, progress)


def train_network(
    net: nn.Module,
    images: Sequence[np.ndarray],
    labels: np.ndarray,
    prep: Preprocessing,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[nn.Module], float] | None = None,
    progress: Progress | None = None,
) -> TrainingCurves:
    """Train every weight of `net` on RGB uint8 images, each batch freshly augmented."""
    y = _check_labels(len(images), labels, _num_outputs(net))

    def batch(idx: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        return to_batch([augment(images[i], rng) for i in idx], prep), y[idx]

    return _run_sgd(net, batch, len(images), solver, rng, evaluate, progress)


def _num_outputs(net: nn.Module) -> int:
    last = [m for m in net.modules() if isinstance(m, nn.Linear)][-1]
    return last.out_features


def _run_sgd(
    model: nn.Module,
    batch: Callable[[np.ndarray], tuple[torch.Tensor, torch.Tensor]],
    n: int,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[nn.Module], float] | None,
    progress: Progress | None,
) -> TrainingCurves:
    optimiser = _sgd(list(model.parameters()), solver)
    curves = TrainingCurves()
    order = rng.permutation(n)
    cursor = 0
    for it in range(solver.max_iter):
        if cursor + solver.batch_size > n:
            order, cursor = rng.permutation(n), 0
        idx = order[cursor : cursor + solver.batch_size]
        cursor += solver.batch_size
        for group in optimiser.param_groups:
            group["lr"] = solver.learning_rate(it)
        model.train()
        x, y = batch(idx)
        optimiser.zero_grad()
        loss = nn.functional.cross_entropy(model(x), y)
        loss.backward()
        optimiser.step()
        curves.iterations.append(it + 1)
        curves.loss.append(loss.item())
        if evaluate is not None and (
            (it + 1) % solver.test_interval == 0 or it + 1 == solver.max_iter
        ):
            model.eval()
            curves.test_iterations.append(it + 1)
            curves.test_accuracy.append(float(evaluate(model)))
        if progress:
            progress(it + 1, solver.max_iter)
    model.eval()
    return curves


def plot_curves(curves: TrainingCurves, path: str, title: str = "training") -> None:
    """Loss and test accuracy against iterations as a PNG (the paper's Fig. 12)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax_loss = plt.subplots(figsize=(7, 4), dpi=110)
    ax_loss.plot(curves.iterations, curves.loss, color="tab:red", lw=0.8, label="training loss")
    ax_loss.set_xlabel("iteration")
    ax_loss.set_ylabel("loss", color="tab:red")
    if curves.test_iterations:
        ax_acc = ax_loss.twinx()
        ax_acc.plot(
            curves.test_iterations,
            curves.test_accuracy,
            "o-",
            color="tab:blue",
            label="test accuracy",
        )
        ax_acc.set_ylabel("test accuracy", color="tab:blue")
        ax_acc.set_ylim(0.0, 1.0)
    ax_loss.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
