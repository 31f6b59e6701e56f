"""`semantic-explorer train --data DIR --arch A --input M --out MODEL`: train a place classifier.

Frozen pretrained backbones (efficientnet_lite0, mobilenet_v2) train only the 8-way head, on
backbone features cached in DIR/cache (augmented copies included) and save the head alone;
`alexnet` (from scratch) and `--fine-tune` train every weight from the images. Between the
two, `--train-blocks K` (efficientnet_lite0, `views` input) trains the last K MBConv blocks,
the head conv and the head on the activations entering block 16 − K, cached in DIR/cache
like features, with the loss on each place's fused views; the model stores those parts only.
Input modes:
`views` (a per-view head, views fused), `views_pooled` (one head on the views' features
pooled by mean and max; frozen backbones only) and `panorama`.
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from perception.errors import ClassifierError

if TYPE_CHECKING:
    import torch

    from perception.classifier.backbones import PlaceNet, Preprocessing
    from perception.classifier.dataset import PlaceRecord
    from perception.classifier.solver import SolverConfig
    from perception.classifier.training import TrainingCurves

ARCH_CHOICES = ("alexnet", "efficientnet_lite0", "mobilenet_v2")


def solver_path(name: str) -> Path:
    """A solver YAML shipped in perception/classifier/solvers/ ('paper', 'head', 'blocks')."""
    return Path(str(resources.files("perception.classifier") / "solvers" / f"{name}.yaml"))


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `train` command."""
    t = subparsers.add_parser(
        "train",
        help="train a place classifier on a data set (writes MODEL and MODEL's curves PNG)",
        description="Writes MODEL (safetensors) and <MODEL stem>_curves.png beside it.",
    )
    t.add_argument("--data", required=True, help="data-set folder with manifest.jsonl")
    t.add_argument("--arch", required=True, choices=ARCH_CHOICES)
    t.add_argument(
        "--input", required=True, choices=("views", "views_pooled", "panorama"), dest="input_mode"
    )
    t.add_argument("--out", required=True, help="model file to write (.safetensors)")
    t.add_argument(
        "--solver",
        help="solver YAML (default: solvers/head.yaml for a frozen backbone, paper.yaml else)",
    )
    t.add_argument("--fine-tune", action="store_true", help="train every weight of a backbone")
    t.add_argument(
        "--train-blocks",
        type=int,
        default=0,
        help="train the last K MBConv blocks of efficientnet_lite0 too (views input; 0)",
    )
    t.add_argument(
        "--val-fraction",
        type=float,
        default=0.2,
        help="fraction of each category's places held out for the test curve (0.2; 0 = none)",
    )
    t.add_argument(
        "--augment", type=int, default=2, help="augmented copies per image for cached features (2)"
    )
    t.add_argument("--seed", type=int, default=0, help="seed of the split and of training (0)")
    t.set_defaults(func=_run)


def split_places(
    labels: np.ndarray, val_fraction: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """(train_idx, val_idx): per category round(fraction · n) random places for validation,
    at least one place always left for training."""
    if not 0.0 <= val_fraction < 1.0:
        raise ClassifierError(f"--val-fraction {val_fraction} must be in [0, 1)")
    train, val = [], []
    for c in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == c))
        k = min(int(round(val_fraction * idx.size)), idx.size - 1)
        val.append(idx[:k])
        train.append(idx[k:])
    return np.sort(np.concatenate(train)), np.sort(np.concatenate(val))


def curves_path(model: Path) -> Path:
    """Where the training curves of `model` go: <stem>_curves.png beside it."""
    return model.with_name(model.stem + "_curves.png")


def _run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from perception.categories import CATEGORIES
    from perception.classifier.backbones import ARCHITECTURES, PlaceNet
    from perception.classifier.checkpoint import ModelInfo, check_writable, save_checkpoint
    from perception.classifier.dataset import load_manifest
    from perception.classifier.solver import SolverConfig
    from perception.classifier.training import plot_curves

    out = Path(args.out)
    if out.suffix != ".safetensors":
        raise ClassifierError(f"--out {str(out)!r} must end in .safetensors")
    if args.augment < 0:
        raise ClassifierError(f"--augment {args.augment} must be >= 0")
    if args.seed < 0:
        raise ClassifierError(f"--seed {args.seed} must be >= 0")
    check_writable(out)
    records = load_manifest(args.data)
    labels = np.array([r.label for r in records])
    absent = [c for k, c in enumerate(CATEGORIES) if not (labels == k).any()]
    if absent:  # a model that never saw a category cannot name it
        raise ClassifierError(f"data set {args.data!r} has no place of {', '.join(absent)}")
    rng = np.random.default_rng(args.seed)
    train_idx, val_idx = split_places(labels, args.val_fraction, rng)
    frozen = args.arch != "alexnet" and not args.fine_tune
    pooled = args.input_mode == "views_pooled"
    if args.train_blocks:
        _check_train_blocks_input(args)
    if pooled and not frozen:
        raise ClassifierError(
            f"--input views_pooled needs a frozen pretrained backbone, not {args.arch}"
            + (" with --fine-tune" if args.fine_tune else "")
        )
    default_solver = "blocks" if args.train_blocks else "head" if frozen else "paper"
    solver = SolverConfig.from_yaml(args.solver or solver_path(default_solver))
    prep = ARCHITECTURES[args.arch]
    net = PlaceNet(args.arch, len(CATEGORIES), pretrained=args.arch != "alexnet", pooled=pooled)
    if args.train_blocks:
        curves = _train_blocks(net, records, labels, train_idx, val_idx, args, solver, rng)
    elif frozen:
        from perception.classifier.feature_cache import (
            fit_head,
            fit_pooled_head,
            place_log_probabilities,
        )

        feats = _cached_features(net, records, args, "features")
        val_feats, val_true = feats[0, val_idx], labels[val_idx]

        def evaluate_head(head: torch.nn.Module) -> float:
            pred = place_log_probabilities(head, val_feats, args.input_mode).argmax(axis=1)
            return float((pred == val_true).mean())

        with tqdm(total=solver.max_iter, desc="train head", unit="it", file=sys.stderr) as bar:
            fit = fit_pooled_head if pooled else fit_head
            head, curves = fit(
                feats[:, train_idx],
                labels[train_idx],
                solver,
                rng,
                evaluate=evaluate_head if val_idx.size else None,
                progress=lambda done, total: bar.update(done - bar.n),
            )
        net.head.load_state_dict(head.state_dict())
    else:
        curves = _train_full(net, records, labels, train_idx, val_idx, args, solver, prep, rng)
    trained = args.train_blocks
    info = ModelInfo(args.arch, args.input_mode, CATEGORIES, prep, frozen and not trained, trained)
    save_checkpoint(net, info, out)
    plot_curves(curves, str(curves_path(out)), title=f"{args.arch} ({args.input_mode})")
    val = (
        f"validation accuracy {100 * curves.test_accuracy[-1]:.1f} % on {val_idx.size} places"
        if curves.test_accuracy
        else "no validation places"
    )
    print(f"{out}: {args.arch} {args.input_mode}, {train_idx.size} training places, {val}")
    return 0


def _cached_features(
    net: PlaceNet,
    records: list[PlaceRecord],
    args: argparse.Namespace,
    desc: str,
    block: int | None = None,
) -> np.ndarray:
    """`place_features` of the data set through `net`'s backbone (cached in DIR/cache), with
    a progress bar: features, or with `block` the activations entering that block."""
    from tqdm import tqdm

    from perception.classifier.feature_cache import place_features

    with tqdm(total=len(records), desc=desc, unit="place", file=sys.stderr) as bar:
        return place_features(
            records,
            args.arch,
            args.input_mode,
            Path(args.data) / "cache",
            backbone=net.backbone,
            copies=args.augment,
            seed=args.seed,
            progress=lambda done, total: bar.update(done - bar.n),
            block=block,
        )


def _check_train_blocks_input(args: argparse.Namespace) -> None:
    """--train-blocks needs efficientnet_lite0, views input and no --fine-tune."""
    if args.arch != "efficientnet_lite0" or args.input_mode != "views" or args.fine_tune:
        raise ClassifierError(
            f"--train-blocks {args.train_blocks} needs --arch efficientnet_lite0 --input views "
            f"without --fine-tune, not --arch {args.arch} --input {args.input_mode}"
            + (" --fine-tune" if args.fine_tune else "")
        )


def _train_blocks(
    net: PlaceNet,
    records: list[PlaceRecord],
    labels: np.ndarray,
    train_idx: np.ndarray,
    val_idx: np.ndarray,
    args: argparse.Namespace,
    solver: SolverConfig,
    rng: np.random.Generator,
) -> TrainingCurves:
    """The last `args.train_blocks` blocks and the head, on cached activations below them."""
    import torch
    from tqdm import tqdm

    from perception.classifier.training import train_top

    n = net.backbone.num_blocks
    if not 1 <= args.train_blocks <= n:
        raise ClassifierError(f"--train-blocks {args.train_blocks} must be in 1..{n} (or 0)")
    block = n - args.train_blocks
    acts = _cached_features(net, records, args, "activations", block)
    val_acts, val_true = acts[0, val_idx], labels[val_idx]

    def evaluate_top(model: torch.nn.Module) -> float:
        correct = 0
        with torch.inference_mode():
            for start in range(0, len(val_acts), 16):
                x = torch.from_numpy(val_acts[start : start + 16].astype(np.float32))
                pred = model(x).argmax(dim=1).numpy()
                correct += int((pred == val_true[start : start + 16]).sum())
        return correct / max(len(val_acts), 1)

    with tqdm(total=solver.max_iter, desc="train blocks", unit="it", file=sys.stderr) as bar:
        return train_top(
            net,
            acts[:, train_idx],
            labels[train_idx],
            block,
            solver,
            rng,
            evaluate=evaluate_top if val_idx.size else None,
            progress=lambda done, total: bar.update(done - bar.n),
        )


def _train_full(
    net: PlaceNet,
    records: list[PlaceRecord],
    labels: np.ndarray,
    train_idx: np.ndarray,
    val_idx: np.ndarray,
    args: argparse.Namespace,
    solver: SolverConfig,
    prep: Preprocessing,
    rng: np.random.Generator,
) -> TrainingCurves:
    """Every weight trained from the images (each batch freshly augmented)."""
    import torch
    from tqdm import tqdm

    from perception.classifier.dataset import read_rgb
    from perception.classifier.feature_cache import place_images
    from perception.classifier.preprocess import to_batch
    from perception.classifier.training import train_network

    images, image_labels = [], []
    for i in train_idx:
        for path in place_images(records[i], args.input_mode):
            images.append(read_rgb(path))
            image_labels.append(labels[i])
    val_images = [[read_rgb(p) for p in place_images(records[i], args.input_mode)] for i in val_idx]

    def evaluate_net(model: torch.nn.Module) -> float:
        correct = 0
        with torch.inference_mode():
            for place, true in zip(val_images, labels[val_idx], strict=True):
                log_p = torch.log_softmax(model(to_batch(place, prep)).double(), dim=1)
                correct += int(log_p.mean(dim=0).argmax()) == int(true)
        return correct / max(len(val_images), 1)

    with tqdm(total=solver.max_iter, desc="train", unit="it", file=sys.stderr) as bar:
        return train_network(
            net,
            images,
            np.array(image_labels),
            prep,
            solver,
            rng,
            evaluate=evaluate_net if val_idx.size else None,
            progress=lambda done, total: bar.update(done - bar.n),
        )
