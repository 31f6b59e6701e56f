"""`semantic-explorer ensemble --out OUT MODEL MODEL… [--pooled-on DIR…] [--pooled-c C,…]`:
one model file from several `train --train-blocks` models, or ensembles of them, that share the
pretrained backbone (perception.classifier.ensemble). With `--pooled-on`, the members' features
of each view of DIR's places (data sets they did not train on; the option may be repeated) are
pooled over each place's views into one place-level head, a logistic regression whose C is
cross-validated over buildings (perception.classifier.pooled_ensemble): the file has
`views_pooled` input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from perception.classifier.checkpoint import ModelInfo
    from perception.classifier.ensemble import PlaceEnsemble


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `ensemble` command."""
    e = subparsers.add_parser(
        "ensemble",
        help="combine train --train-blocks models into one (mean of their log-probabilities, "
        "or with --pooled-on a head on their view features pooled per place)",
        description="Writes OUT (safetensors) holding each member's trained blocks and head; "
        "the shared rest of the backbone runs once per view.",
    )
    e.add_argument(
        "models",
        nargs="+",
        help="efficientnet_lite0 views models or ensembles of them, two or more members in all",
    )
    e.add_argument("--out", required=True, help="model file to write (.safetensors)")
    e.add_argument(
        "--pooled-on",
        metavar="DIR",
        action="append",
        help="fit a head on the members' view features pooled per place, on DIR's places "
        "(a data set the members did not train on); repeat it to pool on several sets",
    )
    e.add_argument(
        "--pooled-c",
        metavar="C,…",
        help="inverse L2 strengths tried for the pooled head, one chosen by cross-validation "
        "over buildings (default: perception.classifier.pooled_logistic's, 0.001 to 0.1)",
    )
    e.add_argument("--seed", type=int, default=0, help="seed dealing buildings into the folds (0)")
    e.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from perception.classifier.checkpoint import combine_checkpoints, save_checkpoint
    from perception.errors import ClassifierError

    if Path(args.out).suffix != ".safetensors":
        raise ClassifierError(f"--out {args.out!r} must end in .safetensors")
    if args.seed < 0:
        raise ClassifierError(f"--seed {args.seed} must be >= 0")
    if args.pooled_c is not None and args.pooled_on is None:
        raise ClassifierError("--pooled-c needs --pooled-on")
    _refuse_twice("model", args.models)
    ensemble, info = combine_checkpoints([Path(m) for m in args.models])
    pooled = ""
    if args.pooled_on is not None:
        ensemble, info, pooled = _pool(ensemble, info, args)
    save_checkpoint(ensemble, info, Path(args.out))
    blocks = ", ".join(str(k) for k in info.ensemble_blocks)
    print(
        f"{args.out}: ensemble of {len(info.ensemble_blocks)} members (trained blocks {blocks})"
        + pooled
    )
    return 0


def _pool(
    ensemble: PlaceEnsemble, info: ModelInfo, args: argparse.Namespace
) -> tuple[PlaceEnsemble, ModelInfo, str]:
    """The ensemble with its pooled head fitted on --pooled-on's places, and a line's end
    saying on what and with which C."""
    from contextlib import ExitStack

    import numpy as np
    from tqdm import tqdm

    from perception.classifier.dataset import load_manifest
    from perception.classifier.pooled_ensemble import pool_ensemble
    from perception.classifier.pooled_logistic import DEFAULT_CS

    _refuse_twice("--pooled-on", args.pooled_on)
    cs = DEFAULT_CS if args.pooled_c is None else _c_values(args.pooled_c)
    records = [r for folder in args.pooled_on for r in load_manifest(folder)]
    with ExitStack() as bars:
        places = bars.enter_context(
            tqdm(total=len(records), desc="view features", unit="place", file=sys.stderr)
        )
        fits: list[tqdm[None]] = []  # opened when the fits start, so its clock starts then

        def count_fits(done: int, total: int) -> None:
            if not fits:
                bar = tqdm(total=total, desc="pooled head fits", unit="fit", file=sys.stderr)
                fits.append(bars.enter_context(bar))
            fits[0].update(done - fits[0].n)

        ensemble, info, fit = pool_ensemble(
            ensemble,
            info,
            records,
            cs,
            np.random.default_rng(args.seed),
            progress=lambda done, total: places.update(done - places.n),
            fit_progress=count_fits,
        )
    chosen = f"C {fit.c:g}"
    if fit.cv_errors:
        tried = ", ".join(f"{c:g}: {e}" for c, e in fit.cv_errors.items())
        chosen += f" (held-out errors over {fit.folds} folds of buildings: {tried})"
    sets = ", ".join(args.pooled_on)
    return ensemble, info, f", a pooled head fitted on {len(records)} places of {sets}, {chosen}"


def _refuse_twice(what: str, paths: list[str]) -> None:
    """Raises ClassifierError naming a path given twice (the same file or folder)."""
    from perception.errors import ClassifierError

    seen: dict[Path, str] = {}
    for path in paths:
        real = Path(path).resolve()
        if real in seen:
            raise ClassifierError(f"{what} {path!r} is given twice (as {seen[real]!r})")
        seen[real] = path


def _c_values(text: str) -> tuple[float, ...]:
    """--pooled-c's comma-separated positive numbers. Raises ClassifierError naming the text."""
    from perception.errors import ClassifierError

    try:
        cs = tuple(float(part) for part in text.split(","))
    except ValueError:
        cs = ()
    if not cs or any(not (math.isfinite(c) and c > 0) for c in cs):
        raise ClassifierError(f"--pooled-c {text!r} must be positive numbers separated by commas")
    return cs
