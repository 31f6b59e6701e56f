"""Frozen-backbone features of a data set's places, computed once and cached beside it.

The cache file `<cache_dir>/<arch>_<mode>[_b<block>][_aug<copies>s<seed>].npy` holds
(1 + copies, P, V, D) float32 features (copy 0 unaugmented; V = 8 views or 1 panorama per
place), or with `_b<block>` the (1 + copies, P, V, C, h, w) float16 activations that enter
MBConv block `block` (for training the blocks above it), and a `.json` key: the images' paths,
sizes and modification times, the architecture, the block and the augmentation. Any change to
the images or the request recomputes it.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch

from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, Backbone, PooledHead
from perception.classifier.dataset import PlaceRecord, read_rgb
from perception.classifier.preprocess import check_image, to_batch
from perception.classifier.solver import SolverConfig
from perception.classifier.training import TrainingCurves, augmented_copies, train_head
from perception.errors import ClassifierError

Progress = Callable[[int, int], None]
INPUT_MODES = ("views", "panorama", "views_pooled")


def feature_mode(mode: str) -> str:
    """The images whose features an input mode uses: 'views' for both view modes."""
    return "views" if mode == "views_pooled" else mode


def place_images(record: PlaceRecord, mode: str) -> tuple[Path, ...]:
    """The image files a model of input `mode` sees of one place: its 8 views or its panorama."""
    if mode in ("views", "views_pooled"):
        return record.views
    if mode == "panorama":
        return (record.panorama,)
    raise ClassifierError(f"unknown input mode {mode!r}; expected one of {', '.join(INPUT_MODES)}")


def cache_key(
    records: Sequence[PlaceRecord],
    arch: str,
    mode: str,
    copies: int,
    seed: int,
    block: int | None = None,
) -> str:
    """sha256 of what the features depend on."""
    files = []
    for record in records:
        for path in place_images(record, mode):
            st = path.stat()
            files.append([str(path), st.st_size, st.st_mtime_ns])
    doc = {
        "arch": arch,
        "mode": mode,
        "block": block,
        "copies": copies,
        "seed": seed,
        "files": files,
    }
    return hashlib.sha256(json.dumps(doc).encode()).hexdigest()


def place_features(
    records: Sequence[PlaceRecord],
    arch: str,
    mode: str,
    cache_dir: str | Path | None,
    backbone: Backbone | None = None,
    copies: int = 0,
    seed: int = 0,
    progress: Progress | None = None,
    block: int | None = None,
) -> np.ndarray:
    """(1 + copies, P, V, D) float32 frozen-backbone features of P places, from the cache when
    it is current, else computed (the pretrained backbone of `arch` unless one is given) and
    stored. Copy k ≥ 1 is augmented with a Generator seeded by (seed, place number, k).
    With `block`, the (1 + copies, P, V, C, h, w) float16 activations entering that block."""
    if arch not in ARCHITECTURES:
        raise ClassifierError(f"unknown architecture {arch!r}")
    if not records:
        raise ClassifierError("no places to compute features of")
    if copies < 0:
        raise ClassifierError(f"augmented copies {copies} must be >= 0")
    place_images(records[0], mode)  # an unknown mode is named before any work
    mode = feature_mode(mode)  # views_pooled shares the views' cache
    name = f"{arch}_{mode}" + (f"_b{block}" if block is not None else "")
    name += f"_aug{copies}s{seed}" if copies else ""
    key = cache_key(records, arch, mode, copies, seed, block)
    if cache_dir is not None:
        npy, meta = Path(cache_dir) / f"{name}.npy", Path(cache_dir) / f"{name}.json"
        if npy.is_file() and meta.is_file():
            try:
                stored = json.loads(meta.read_text(encoding="utf-8")).get("key")
            except (ValueError, AttributeError):  # not JSON, not UTF-8, or not an object
                stored = None
            if stored == key:
                return np.load(npy)
    if backbone is None:
        backbone = Backbone(arch, pretrained=True)
    prep = ARCHITECTURES[arch]
    n_views = len(place_images(records[0], mode))
    backbone.eval()
    out: np.ndarray | None = None
    for p, record in enumerate(records):
        paths = place_images(record, mode)
        if len(paths) != n_views:
            raise ClassifierError(f"place {record.place_id} has {len(paths)} images, not {n_views}")
        images = [read_rgb(path) for path in paths]
        for path, image in zip(paths, images, strict=True):  # named by file, before any copy
            check_image(image, str(path))
        rng = np.random.default_rng([seed, p])
        x = to_batch(augmented_copies(images, copies, rng), prep)
        with torch.inference_mode():
            feats = (
                backbone(x) if block is None else backbone.activations_before(x, block)
            ).numpy()
        if out is None:
            dtype = np.float32 if block is None else np.float16
            out = np.empty((1 + copies, len(records), n_views, *feats.shape[1:]), dtype=dtype)
        out[:, p] = feats.reshape(1 + copies, n_views, *feats.shape[1:])
        if progress:
            progress(p + 1, len(records))
    assert out is not None  # records is not empty
    if cache_dir is not None:
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
        tmp = npy.with_name(npy.name + ".tmp.npy")
        np.save(tmp, out)
        os.replace(tmp, npy)
        meta.write_text(json.dumps({"key": key, "shape": list(out.shape)}) + "\n")
    return out


def fused_log_probabilities(head: torch.nn.Module, features: np.ndarray) -> np.ndarray:
    """(P, 8) float64 place log-probabilities of (P, V, D) features: each of the V images
    through `head`, fused by the mean of their log-probabilities (as `PlaceClassifier`)."""
    p, v, d = features.shape
    with torch.inference_mode():
        logits = head(torch.from_numpy(np.ascontiguousarray(features.reshape(p * v, d))))
        log_p = torch.log_softmax(logits.double(), dim=1).numpy()
    return log_p.reshape(p, v, -1).mean(axis=1)


def place_log_probabilities(head: torch.nn.Module, features: np.ndarray, mode: str) -> np.ndarray:
    """(P, 8) float64 place log-probabilities of (P, V, D) features for a head of input
    `mode`: a `PooledHead` for 'views_pooled', else per-image fused (`fused_log_probabilities`)."""
    if mode != "views_pooled":
        return fused_log_probabilities(head, features)
    with torch.inference_mode():
        logits = head(torch.from_numpy(np.ascontiguousarray(features)))
        return torch.log_softmax(logits.double(), dim=1).numpy()


def fit_pooled_head(
    features: np.ndarray,
    labels: np.ndarray,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[torch.nn.Module], float] | None = None,
    progress: Progress | None = None,
) -> tuple[PooledHead, TrainingCurves]:
    """A fresh `PooledHead` trained on (C, P, V, D) features of P places labelled (P,): each
    copy of a place is one sample (its V views pooled by mean and max), standardised by the
    training samples' per-dimension mean and standard deviation (kept in the head)."""
    c, p, v, d = features.shape
    labels = np.asarray(labels)
    if labels.shape != (p,):
        raise ClassifierError(f"{labels.shape} labels for {p} places")
    pooled = PooledHead.pool(torch.from_numpy(features.reshape(c * p, v, d))).numpy()
    centre = pooled.mean(axis=0)
    scale = np.maximum(pooled.std(axis=0), 1e-3)
    head = PooledHead(d, len(CATEGORIES))
    with torch.no_grad():
        head.centre.copy_(torch.from_numpy(centre))
        head.scale.copy_(torch.from_numpy(scale))
        weight = rng.normal(0.0, 0.01, (len(CATEGORIES), 2 * d))
        head.linear.weight.copy_(torch.from_numpy(weight))
        head.linear.bias.zero_()
    x = (pooled - centre) / scale
    y = np.broadcast_to(labels[None, :], (c, p)).reshape(-1)

    # train_head fits head.linear; the test accuracy is of the whole head, standardisation too.
    evaluate_linear = None if evaluate is None else (lambda _: evaluate(head))

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as in fit_head: a small layer, and threads spin-wait
    try:
        curves = train_head(
            head.linear,
            x,
            y,
            solver,
            rng,
            evaluate=evaluate_linear,
            progress=progress,
        )
    finally:
        torch.set_num_threads(threads)
    return head.eval(), curves


def fit_head(
    features: np.ndarray,
    labels: np.ndarray,
    solver: SolverConfig,
    rng: np.random.Generator,
    evaluate: Callable[[torch.nn.Module], float] | None = None,
    progress: Progress | None = None,
) -> tuple[torch.nn.Linear, TrainingCurves]:
    """A fresh 8-way linear head trained on (C, P, V, D) features of P places labelled (P,):
    every copy and view of a place is one sample with the place's label."""
    c, p, v, d = features.shape
    labels = np.asarray(labels)
    if labels.shape != (p,):
        raise ClassifierError(f"{labels.shape} labels for {p} places")
    head = torch.nn.Linear(d, len(CATEGORIES))
    with torch.no_grad():  # initialised from `rng`, not torch's global generator
        head.weight.copy_(torch.from_numpy(rng.normal(0.0, 0.01, (len(CATEGORIES), d))))
        head.bias.zero_()
    x = features.reshape(c * p * v, d)
    y = np.broadcast_to(labels[None, :, None], (c, p, v)).reshape(-1)
    threads = torch.get_num_threads()
    # A 1280×8 layer gains nothing from threads, and on a loaded machine their spin-waits
    # made it 300 times slower.
    torch.set_num_threads(1)
    try:
        curves = train_head(head, x, y, solver, rng, evaluate=evaluate, progress=progress)
    finally:
        torch.set_num_threads(threads)
    return head, curves
