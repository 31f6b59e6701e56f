"""Classifier checkpoints as safetensors: tensors only, so loading never runs code.

The header's metadata records the format version, class names, architecture, input mode,
preprocessing, and whether the file holds the whole network, or only the head (and the last
`trained_blocks` blocks of the backbone, with its head conv) on top of the pretrained backbone
that the offline packages supply.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet, Preprocessing
from perception.errors import ClassifierError

FORMAT = "semantic-explorer/place-classifier/1"
INPUT_MODES = ("views", "panorama", "views_pooled")
"""`views`: each view classified, fused by mean log-probability; `panorama`: the stitched
panorama; `views_pooled`: the views' features pooled (mean and max) into one place-level head."""


@dataclass(frozen=True)
class ModelInfo:
    """What a checkpoint says about its network."""

    arch: str
    input_mode: str
    classes: tuple[str, ...]
    preprocessing: Preprocessing
    head_only: bool
    trained_blocks: int = 0
    """Last MBConv blocks of the pretrained backbone trained too and stored with the head."""

    def __post_init__(self) -> None:
        if self.trained_blocks < 0 or (self.trained_blocks and self.head_only):
            raise ClassifierError(
                f"trained_blocks {self.trained_blocks} with head_only {self.head_only}: a model "
                "stores its head only, or its head and trained_blocks >= 1 blocks"
            )

    @property
    def pretrained_base(self) -> bool:
        """Whether the rest of the backbone comes from the offline package's ImageNet weights."""
        return self.head_only or self.trained_blocks > 0


def stored_prefixes(net: PlaceNet, info: ModelInfo) -> tuple[str, ...]:
    """The state-dict key prefixes a checkpoint of `info` holds ('' = everything)."""
    if info.trained_blocks:
        return net.trained_prefixes(info.trained_blocks)
    return ("head.",) if info.head_only else ("",)


def save_checkpoint(net: PlaceNet, info: ModelInfo, path: str | Path) -> None:
    """Write `net` (all of it, or only the parts `stored_prefixes` names) atomically to `path`."""
    prefixes = stored_prefixes(net, info)
    state = {k: v for k, v in net.state_dict().items() if k.startswith(prefixes)}
    metadata = {
        "format": FORMAT,
        "arch": info.arch,
        "input_mode": info.input_mode,
        "classes": json.dumps(list(info.classes)),
        "preprocessing": json.dumps(asdict(info.preprocessing)),
        "head_only": json.dumps(info.head_only),
        "trained_blocks": json.dumps(info.trained_blocks),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    save_file({k: v.contiguous() for k, v in state.items()}, str(tmp), metadata=metadata)
    os.replace(tmp, path)


def _read_metadata(path: Path) -> dict[str, str]:
    from safetensors import safe_open

    with safe_open(str(path), framework="pt") as handle:
        return dict(handle.metadata() or {})


def load_checkpoint(path: str | Path) -> tuple[PlaceNet, ModelInfo]:
    """Read a checkpoint written by `save_checkpoint`; the network is returned in eval mode.

    Raises ClassifierError naming the file for a missing or corrupt file, another format, an
    unknown architecture or input mode, or a class list other than the eight categories.
    """
    path = Path(path)
    if not path.is_file():
        raise ClassifierError(f"model file {str(path)!r} does not exist")
    try:
        meta = _read_metadata(path)
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError) as err:
        raise ClassifierError(
            f"model file {str(path)!r} is not a readable safetensors file: {err}"
        ) from err
    if meta.get("format") != FORMAT:
        raise ClassifierError(
            f"model file {str(path)!r} has format {meta.get('format')!r}, expected {FORMAT!r}"
        )
    try:
        classes = tuple(json.loads(meta["classes"]))
        raw = json.loads(meta["preprocessing"])
        prep = Preprocessing(int(raw["input_size"]), tuple(raw["mean"]), tuple(raw["std"]))
        info = ModelInfo(
            meta["arch"],
            meta["input_mode"],
            classes,
            prep,
            json.loads(meta["head_only"]),
            int(json.loads(meta.get("trained_blocks", "0"))),
        )
    except (KeyError, TypeError, ValueError) as err:
        raise ClassifierError(f"model file {str(path)!r} has bad metadata: {err}") from err
    if classes != CATEGORIES:
        raise ClassifierError(
            f"model file {str(path)!r} has classes {list(classes)}, expected {list(CATEGORIES)}"
        )
    if info.arch not in ARCHITECTURES:
        raise ClassifierError(f"model file {str(path)!r} has unknown architecture {info.arch!r}")
    if info.input_mode not in INPUT_MODES:
        raise ClassifierError(
            f"model file {str(path)!r} has unknown input mode {info.input_mode!r}"
        )
    pooled = info.input_mode == "views_pooled"
    net = PlaceNet(info.arch, len(classes), pretrained=info.pretrained_base, pooled=pooled)
    if info.trained_blocks > net.backbone.num_blocks:
        raise ClassifierError(
            f"model file {str(path)!r} has trained_blocks {info.trained_blocks}; {info.arch} "
            f"has {net.backbone.num_blocks} blocks to train"
        )
    prefixes = stored_prefixes(net, info)
    expected = {k for k in net.state_dict() if k.startswith(prefixes)}
    if set(tensors) != expected:
        odd = sorted(set(tensors) ^ expected)
        raise ClassifierError(
            f"model file {str(path)!r} does not fit {info.arch}: {len(odd)} tensors missing or "
            f"unexpected (first {odd[0]!r})"
        )
    try:
        net.load_state_dict(tensors, strict=False)
    except RuntimeError as err:
        first = str(err).splitlines()[0]
        raise ClassifierError(
            f"model file {str(path)!r} does not fit {info.arch}: {first}"
        ) from err
    return net.eval(), info
