"""`semantic-explorer ensemble --out OUT MODEL MODEL… [--pooled-on DIR]`: one model file from
several `train --train-blocks` models, or ensembles of them, that share the pretrained backbone
(perception.classifier.ensemble). With `--pooled-on`, the members' features of each view of
DIR's places (a data set they did not train on) are pooled over each place's views into one
place-level head (perception.classifier.pooled_ensemble): the file has `views_pooled` input.
"""

from __future__ import annotations

import argparse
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
        help="fit a head on the members' view features pooled per place, on DIR's places "
        "(a data set the members did not train on)",
    )
    e.add_argument("--solver", help="solver YAML of the pooled head (default: solvers/head.yaml)")
    e.add_argument("--seed", type=int, default=0, help="seed of the pooled head's training (0)")
    e.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from perception.classifier.checkpoint import combine_checkpoints, save_checkpoint
    from perception.errors import ClassifierError

    if Path(args.out).suffix != ".safetensors":
        raise ClassifierError(f"--out {args.out!r} must end in .safetensors")
    if args.seed < 0:
        raise ClassifierError(f"--seed {args.seed} must be >= 0")
    seen: dict[Path, str] = {}
    for model in args.models:
        real = Path(model).resolve()
        if real in seen:
            raise ClassifierError(f"model {model!r} is given twice (as {seen[real]!r})")
        seen[real] = model
    ensemble, info = combine_checkpoints([Path(m) for m in args.models])
    pooled = ""
    if args.pooled_on is not None:
        ensemble, info, places = _pool(ensemble, info, args)
        pooled = f", a pooled head fitted on {places} places of {args.pooled_on}"
    save_checkpoint(ensemble, info, Path(args.out))
    blocks = ", ".join(str(k) for k in info.ensemble_blocks)
    print(
        f"{args.out}: ensemble of {len(info.ensemble_blocks)} members (trained blocks {blocks})"
        + pooled
    )
    return 0


def _pool(
    ensemble: PlaceEnsemble, info: ModelInfo, args: argparse.Namespace
) -> tuple[PlaceEnsemble, ModelInfo, int]:
    """The ensemble with its pooled head fitted on --pooled-on's places."""
    import numpy as np
    from tqdm import tqdm

    from mission.commands.train_cmd import solver_path
    from perception.classifier.dataset import load_manifest
    from perception.classifier.pooled_ensemble import pool_ensemble
    from perception.classifier.solver import SolverConfig

    records = load_manifest(args.pooled_on)
    solver = SolverConfig.from_yaml(args.solver or solver_path("head"))
    with tqdm(total=len(records), desc="view features", unit="place", file=sys.stderr) as bar:
        ensemble, info, _ = pool_ensemble(
            ensemble,
            info,
            records,
            solver,
            np.random.default_rng(args.seed),
            progress=lambda done, total: bar.update(done - bar.n),
        )
    return ensemble, info, len(records)
