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
from perception.classifier.backbones import PlaceNet, Preprocessing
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
        [p for p in params if p.requires_grad],
        lr=solver.base_lr,
        momentum=solver.momentum,
        weight_decay=solver.weight_decay,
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


class FusedTop(nn.Module):
    """The part of a `PlaceNet` from MBConv block `block` up, on cached activations: (B, V, C,
    h, w) activations of B places' V views → (B, 8) fused log-probabilities, the mean over the
    views of each view's log-softmax (as `views` input classifies a place).

    Only blocks `block`…, the head conv and the head learn; batch-norm layers keep their
    ImageNet statistics in training too (batches of a few places are too small to re-estimate
    them).
    """

    def __init__(self, net: PlaceNet, block: int) -> None:
        super().__init__()
        self.net = net
        self.block = block
        prefixes = net.trained_prefixes(net.backbone.num_blocks - block)
        for name, param in net.named_parameters():
            param.requires_grad_(name.startswith(prefixes))

    def train(self, mode: bool = True) -> FusedTop:
        super().train(mode)
        for module in self.modules():
            if isinstance(module, nn.BatchNorm2d):
                module.eval()
        return self

    def forward(self, activations: torch.Tensor) -> torch.Tensor:
        b, v = activations.shape[:2]
        features = self.net.backbone.features_from(activations.flatten(0, 1), self.block)
        log_p = torch.log_softmax(self.net.head(features), dim=1)
        return log_p.view(b, v, -1).mean(dim=1)


def train_top(
    net: PlaceNet,
    activations: np.ndarray,
    labels: np.ndarray,
    block: int,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[nn.Module], float] | None = None,
    progress: Progress | None = None,
) -> TrainingCurves:
    """Train blocks `block`… of `net`'s backbone and its head in place, on (C, P, V, c, h, w)
    cached activations (C copies, copy 0 unaugmented) of P places labelled (P,).

    A sample is a place: each of its V views from a random copy, the loss the cross-entropy of
    the views' fused distribution (so a view that shows nothing of its room, a bare wall, may
    stay undecided instead of being pushed towards the place's label). `evaluate(model)` gets a
    `FusedTop`.
    """
    copies, places, views = activations.shape[:3]
    y = _check_labels(places, labels, _num_outputs(net))
    top = FusedTop(net, block)

    def batch(idx: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        pick = rng.integers(0, copies, size=(idx.size, views))
        x = activations[pick, idx[:, None], np.arange(views)[None, :]]
        return torch.from_numpy(x.astype(np.float32)), y[idx]

    return _run_sgd(top, batch, places, solver, rng, evaluate, progress)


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
        if solver.clip_gradients:
            nn.utils.clip_grad_norm_(model.parameters(), solver.clip_gradients)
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
