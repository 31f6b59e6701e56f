"""`semantic-explorer ensemble --out OUT MODEL MODEL…`: one model file from several
`train --train-blocks` models, or ensembles of them, that share the pretrained backbone
(perception.classifier.ensemble).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the `ensemble` command."""
    e = subparsers.add_parser(
        "ensemble",
        help="combine train --train-blocks models into one (mean of their log-probabilities)",
        description="Writes OUT (safetensors) holding each member's trained blocks and head; "
        "the shared rest of the backbone runs once per view.",
    )
    e.add_argument(
        "models",
        nargs="+",
        help="efficientnet_lite0 views models or ensembles of them, two or more members in all",
    )
    e.add_argument("--out", required=True, help="model file to write (.safetensors)")
    e.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from perception.classifier.checkpoint import combine_checkpoints, save_checkpoint
    from perception.errors import ClassifierError

    if Path(args.out).suffix != ".safetensors":
        raise ClassifierError(f"--out {args.out!r} must end in .safetensors")
    seen: dict[Path, str] = {}
    for model in args.models:
        real = Path(model).resolve()
        if real in seen:
            raise ClassifierError(f"model {model!r} is given twice (as {seen[real]!r})")
        seen[real] = model
    ensemble, info = combine_checkpoints([Path(m) for m in args.models])
    save_checkpoint(ensemble, info, Path(args.out))
    blocks = ", ".join(str(k) for k in info.ensemble_blocks)
    print(f"{args.out}: ensemble of {len(info.ensemble_blocks)} members (trained blocks {blocks})")
    return 0
