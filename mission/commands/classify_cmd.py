"""`semantic-explorer classify`: the category distribution of one place, or of a whole data set.

    classify PLACE_DIR_OR_IMAGE [--model M] [--plot OUT.png]
    classify --data DIR --out OUT [--model M]

A place folder holds view_0.png … view_7.png (and panorama.png); an image is one view or a
panorama, as the model's input mode asks. `--data` writes OUT/summary.json (accuracy,
per-category accuracy, confusion) and OUT/predictions.jsonl.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from perception.errors import ClassifierError

MAX_THREADS = 256
"""The most inference threads `--threads` takes (torch allocates per-thread state)."""
PLOT_SUFFIXES = (".png", ".svg", ".pdf")
"""What `--plot` can write."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `classify` command."""
    c = subparsers.add_parser(
        "classify",
        help="classify a place folder or image (or a data set with --data) into 8 categories",
    )
    c.add_argument("place", nargs="?", help="a place folder (view_i.png, panorama.png) or image")
    c.add_argument("--model", help="model file (default: the shipped model)")
    c.add_argument("--plot", help="write the distribution as a bar chart (.png, .svg or .pdf)")
    c.add_argument("--data", help="classify every place of this data set instead")
    c.add_argument("--out", help="with --data: folder for summary.json and predictions.jsonl")
    c.add_argument("--runtime", choices=("torch", "onnx"), default="torch", help="(torch)")
    c.add_argument("--threads", type=int, default=2, help="inference threads (2)")
    c.set_defaults(func=_run)


def place_inputs(path: Path, input_mode: str) -> dict[str, object]:
    """The keyword arguments of `PlaceClassifier.classify` for a place folder or one image."""
    from perception.classifier.dataset import VIEWS_PER_PLACE, read_rgb

    if path.is_dir():
        if input_mode in ("views", "views_pooled"):
            files = [path / f"view_{i}.png" for i in range(VIEWS_PER_PLACE)]
            missing = [f.name for f in files if not f.is_file()]
            if missing:
                raise ClassifierError(f"place folder {str(path)!r} lacks {', '.join(missing)}")
            return {"views": [read_rgb(f) for f in files]}
        pano = path / "panorama.png"
        if not pano.is_file():
            raise ClassifierError(f"place folder {str(path)!r} lacks panorama.png")
        return {"panorama": read_rgb(pano)}
    if not path.is_file():
        raise ClassifierError(f"{str(path)!r}: no such place folder or image")
    image = read_rgb(path)
    return {"panorama": image} if input_mode == "panorama" else {"views": [image]}


def plot_distribution(probabilities: np.ndarray, title: str, path: Path) -> None:
    """A bar chart of the (8,) distribution, the chosen label highlighted (the paper's Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from perception.categories import CATEGORIES, display_name

    best = int(np.argmax(probabilities))
    colours = ["tab:orange" if i == best else "tab:blue" for i in range(len(CATEGORIES))]
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    ax.bar(range(len(CATEGORIES)), probabilities, color=colours)
    ax.set_xticks(
        range(len(CATEGORIES)), [display_name(c) for c in CATEGORIES], rotation=30, ha="right"
    )
    ax.set_ylim(0.0, 1.0)
    ax.set_ylabel("probability")
    ax.set_title(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def _run(args: argparse.Namespace) -> int:
    from mission.errors import UsageError
    from perception.classifier.classifier import PlaceClassifier
    from perception.classifier.shipped_model import shipped_model_path

    if args.place is None and args.data is None:
        raise UsageError("give a place folder or image, or --data DIR")
    if args.place is not None and args.data is not None:
        raise UsageError(f"give {args.place!r} or --data {args.data!r}, not both")
    if args.data is not None and args.out is None:
        raise UsageError("--data needs --out for summary.json")
    if not 1 <= args.threads <= MAX_THREADS:
        raise UsageError(f"--threads {args.threads} must be 1..{MAX_THREADS}")
    if args.plot and Path(args.plot).suffix.lower() not in PLOT_SUFFIXES:
        raise UsageError(f"--plot {args.plot!r} must end in {', '.join(PLOT_SUFFIXES)}")
    import torch

    torch.set_num_threads(args.threads)
    model = Path(args.model) if args.model else shipped_model_path()
    classifier = PlaceClassifier(model, runtime=args.runtime, threads=args.threads)
    if args.data is not None:
        return _classify_data(classifier, Path(args.data), Path(args.out))
    result = classifier.classify(**place_inputs(Path(args.place), classifier.info.input_mode))  # type: ignore[arg-type]
    from perception.categories import display_name

    for name, p in result.as_dict().items():
        print(f"{display_name(name):<14} {p:.3f}")
    print(f"label: {display_name(result.label)}")
    if args.plot:
        plot_distribution(
            result.probabilities, f"{args.place}: {display_name(result.label)}", Path(args.plot)
        )
    return 0


def _classify_data(classifier: object, data: Path, out: Path) -> int:
    from tqdm import tqdm

    from perception.categories import CATEGORIES
    from perception.classifier.classifier import PlaceClassifier
    from perception.classifier.dataset import load_manifest, read_rgb
    from perception.classifier.evaluation import confusion, per_category_accuracy
    from perception.classifier.preprocess import check_image

    assert isinstance(classifier, PlaceClassifier)
    records = load_manifest(data)
    mode = classifier.info.input_mode
    true, pred, lines = [], [], []
    for record in tqdm(records, desc="classify", unit="place", file=sys.stderr):
        paths = record.views if mode in ("views", "views_pooled") else (record.panorama,)
        images = [read_rgb(path) for path in paths]
        for path, image in zip(paths, images, strict=True):  # named by file
            check_image(image, str(path))
        if mode in ("views", "views_pooled"):
            result = classifier.classify(views=images)
        else:
            result = classifier.classify(panorama=images[0])
        true.append(record.label)
        pred.append(CATEGORIES.index(result.label))
        lines.append(
            json.dumps(
                {
                    "place_id": record.place_id,
                    "category": record.category,
                    "label": result.label,
                    "probabilities": result.as_dict(),
                }
            )
        )
    t, p = np.array(true), np.array(pred)
    per = per_category_accuracy(t, p)
    accuracy = float((t == p).mean())
    per_category = {
        c: (None if np.isnan(a) else float(a)) for c, a in zip(CATEGORIES, per, strict=True)
    }
    summary: dict[str, object] = {
        "model": str(classifier.path),
        "input_mode": mode,
        "places": int(t.size),
        "accuracy": accuracy,
        "per_category": per_category,
        "places_per_category": {c: int((t == k).sum()) for k, c in enumerate(CATEGORIES)},
        "confusion": confusion(t, p).tolist(),
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "predictions.jsonl").write_text("".join(line + "\n" for line in lines))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    worst = min((a, c) for c, a in per_category.items() if a is not None)
    print(
        f"accuracy {100 * accuracy:.1f} % on {t.size} places "
        f"(lowest: {worst[1]} {100 * worst[0]:.1f} %): {out / 'summary.json'}"
    )
    return 0
