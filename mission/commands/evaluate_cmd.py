"""`semantic-explorer evaluate --data DIR --repeats R --train-per-category K --out OUT`: the
paper's protocol (repeated random splits by place) for the CNN, the laser-feature SVM and
AdaBoost, and the colour-histogram guard; writes OUT/table1.md, table1.csv, results.json and
confusion_<method>.png.

Methods: `cnn_views`, `cnn_views_pooled` and `cnn_panorama` (an 8-way head on frozen ImageNet
EfficientNet-Lite0 features, cached in DIR/cache; `views_pooled` pools the views' features by
mean and max into one place-level head), `alexnet` (the paper's network from scratch on panoramas,
every repeat; costly on a CPU, so its iterations are capped by --alexnet-max-iter), `svm` and
`adaboost` (23 Mozos features of the 360° scan) and `colour_histogram`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mission.errors import UsageError

if TYPE_CHECKING:
    from perception.classifier.dataset import PlaceRecord
    from perception.classifier.evaluation import Method
    from perception.classifier.solver import SolverConfig

METHODS = (
    "cnn_views",
    "cnn_views_pooled",
    "cnn_panorama",
    "alexnet",
    "svm",
    "adaboost",
    "colour_histogram",
)
DEFAULT_METHODS = (
    "cnn_views",
    "cnn_views_pooled",
    "cnn_panorama",
    "svm",
    "adaboost",
    "colour_histogram",
)
CNN_ARCH = "efficientnet_lite0"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `evaluate` command."""
    e = subparsers.add_parser(
        "evaluate",
        help="the paper's Table 1 protocol on a data set: CNN vs SVM/AdaBoost vs colour",
    )
    e.add_argument("--data", required=True, help="data-set folder with manifest.jsonl")
    e.add_argument("--repeats", type=int, default=20, help="random splits (20)")
    e.add_argument("--train-per-category", type=int, default=40, help="training places (40)")
    e.add_argument("--out", required=True, help="output folder")
    e.add_argument(
        "--methods",
        default=",".join(DEFAULT_METHODS),
        help=f"comma-separated subset of {','.join(METHODS)} (default: all but alexnet)",
    )
    e.add_argument("--augment", type=int, default=1, help="augmented copies per CNN image (1)")
    e.add_argument("--alexnet-max-iter", type=int, default=300, help="alexnet iterations (300)")
    e.add_argument("--seed", type=int, default=0, help="seed of the splits (0)")
    e.set_defaults(func=_run)


def parse_methods(text: str) -> tuple[str, ...]:
    """The methods named in a comma-separated list, in the given order; UsageError otherwise."""
    names = tuple(m.strip() for m in text.split(",") if m.strip())
    unknown = [m for m in names if m not in METHODS]
    if unknown or not names:
        raise UsageError(f"--methods {text!r}: unknown {unknown}; choose from {', '.join(METHODS)}")
    return names


class HeadMethod:
    """The CNN: a fresh 8-way head on cached (C, P, V, D) features per split, views fused
    (`mode` 'views' or 'panorama') or pooled into one place-level head ('views_pooled')."""

    def __init__(
        self,
        features: np.ndarray,
        labels: np.ndarray,
        solver: SolverConfig,
        seed: int,
        mode: str = "views",
    ) -> None:
        self.features, self.labels, self.solver, self.mode = features, labels, solver, mode
        self.rng = np.random.default_rng(seed)
        self.head: object | None = None

    def fit(self, train_idx: np.ndarray) -> None:
        from perception.classifier.feature_cache import fit_head, fit_pooled_head

        fit = fit_pooled_head if self.mode == "views_pooled" else fit_head
        self.head, _ = fit(
            self.features[:, train_idx], self.labels[train_idx], self.solver, self.rng
        )

    def predict(self, test_idx: np.ndarray) -> np.ndarray:
        from perception.classifier.feature_cache import place_log_probabilities

        if self.head is None:
            raise UsageError("predict called before fit")
        log_p = place_log_probabilities(self.head, self.features[0, test_idx], self.mode)  # type: ignore[arg-type]
        return np.asarray(log_p.argmax(axis=1))


class AlexNetMethod:
    """The paper's AlexNet trained from scratch on each split's panoramas."""

    def __init__(
        self, images: list[np.ndarray], labels: np.ndarray, solver: SolverConfig, seed: int
    ) -> None:
        self.images, self.labels, self.solver = images, labels, solver
        self.rng = np.random.default_rng(seed)
        self.net: object | None = None

    def fit(self, train_idx: np.ndarray) -> None:
        from perception.categories import CATEGORIES
        from perception.classifier.backbones import ARCHITECTURES, PlaceNet
        from perception.classifier.training import train_network

        net = PlaceNet("alexnet", len(CATEGORIES), pretrained=False)
        train_network(
            net,
            [self.images[i] for i in train_idx],
            self.labels[train_idx],
            ARCHITECTURES["alexnet"],
            self.solver,
            self.rng,
        )
        self.net = net

    def predict(self, test_idx: np.ndarray) -> np.ndarray:
        import torch

        from perception.classifier.backbones import ARCHITECTURES
        from perception.classifier.preprocess import to_batch

        if self.net is None:
            raise UsageError("predict called before fit")
        out = []
        with torch.inference_mode():
            for start in range(0, test_idx.size, 32):
                chunk = [self.images[i] for i in test_idx[start : start + 32]]
                out.append(self.net(to_batch(chunk, ARCHITECTURES["alexnet"])).argmax(1).numpy())  # type: ignore[operator]
        return np.concatenate(out)


def _bar_progress(bar: Any) -> Callable[[int, int], None]:
    def progress(done: int, total: int) -> None:
        bar.update(done - bar.n)

    return progress


def _laser_features(records: list[PlaceRecord]) -> np.ndarray:
    from perception.classifier.dataset import read_scan
    from perception.laser_features import scan_features

    return np.stack([scan_features(read_scan(r.scan)) for r in records])


def _colour_features(records: list[PlaceRecord]) -> np.ndarray:
    from perception.classifier.dataset import read_rgb
    from perception.classifier.evaluation import colour_histogram

    return np.stack([colour_histogram([read_rgb(v) for v in r.views]) for r in records])


def _run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from mission.commands.train_cmd import solver_path
    from perception.classifier.dataset import load_manifest, read_rgb
    from perception.classifier.evaluation import (
        SklearnMethod,
        adaboost_model,
        colour_histogram_model,
        run_protocol,
        svm_model,
        write_table1,
    )
    from perception.classifier.feature_cache import place_features
    from perception.classifier.solver import SolverConfig

    methods = parse_methods(args.methods)
    if args.repeats <= 0:
        raise UsageError(f"--repeats {args.repeats} must be > 0")
    if args.train_per_category <= 0:
        raise UsageError(f"--train-per-category {args.train_per_category} must be > 0")
    if args.seed < 0:
        raise UsageError(f"--seed {args.seed} must be >= 0")
    if args.augment < 0:
        raise UsageError(f"--augment {args.augment} must be >= 0")
    if args.alexnet_max_iter <= 0:
        raise UsageError(f"--alexnet-max-iter {args.alexnet_max_iter} must be > 0")
    data = Path(args.data)
    records = load_manifest(data)
    labels = np.array([r.label for r in records])
    counts = np.bincount(labels, minlength=8)
    if counts.min() <= args.train_per_category:
        from perception.categories import CATEGORIES

        c = int(np.argmin(counts))
        raise UsageError(
            f"category {CATEGORIES[c]} has {counts[c]} places; need more than "
            f"--train-per-category {args.train_per_category}"
        )
    head_solver = SolverConfig.from_yaml(solver_path("head"))
    built: dict[str, Method] = {}
    laser: np.ndarray | None = None
    for k, name in enumerate(methods):
        seed = args.seed * 100 + k
        if name in ("cnn_views", "cnn_views_pooled", "cnn_panorama"):
            mode = name.removeprefix("cnn_")
            with tqdm(
                total=len(records), desc=f"features {mode}", unit="place", file=sys.stderr
            ) as bar:
                feats = place_features(
                    records,
                    CNN_ARCH,
                    mode,
                    data / "cache",
                    copies=args.augment,
                    seed=0,
                    progress=_bar_progress(bar),
                )
            built[name] = HeadMethod(feats, labels, head_solver, seed, mode)
        elif name == "alexnet":
            import cv2

            paper = SolverConfig.from_yaml(solver_path("paper"))
            solver = SolverConfig(
                **{
                    **paper.as_dict(),
                    "max_iter": args.alexnet_max_iter,
                    "stepsize": max(1, args.alexnet_max_iter // 2),
                }
            )
            images = [
                cv2.resize(read_rgb(r.panorama), (256, 256), interpolation=cv2.INTER_AREA)
                for r in records
            ]
            built[name] = AlexNetMethod(images, labels, solver, seed)
        elif name in ("svm", "adaboost"):
            if laser is None:
                laser = _laser_features(records)
            built[name] = SklearnMethod(
                laser, labels, svm_model if name == "svm" else adaboost_model
            )
        else:
            built[name] = SklearnMethod(_colour_features(records), labels, colour_histogram_model)
    rng = np.random.default_rng(args.seed)
    with tqdm(total=args.repeats, desc="repeats", unit="split", file=sys.stderr) as bar:
        results = run_protocol(
            labels,
            built,
            args.repeats,
            args.train_per_category,
            rng,
            progress=lambda done, total: bar.update(done - bar.n),
        )
    out = Path(args.out)
    write_table1(results, out)
    setup = {
        "data": str(data),
        "places": int(labels.size),
        "places_per_category": counts.tolist(),
        "repeats": args.repeats,
        "train_per_category": args.train_per_category,
        "methods": list(methods),
        "cnn_arch": CNN_ARCH,
        "augment": args.augment,
        "alexnet_max_iter": args.alexnet_max_iter if "alexnet" in methods else None,
        "seed": args.seed,
    }
    (out / "setup.json").write_text(json.dumps(setup, indent=2) + "\n")
    overall = ", ".join(f"{n} {100 * np.mean(r.overall):.1f} %" for n, r in results.items())
    print(f"overall: {overall}: {out / 'table1.md'}")
    return 0
