"""Classifier checkpoints as safetensors: tensors only, so loading never runs code.

The header's metadata records the format version, class names, architecture, input mode,
preprocessing, and whether the file holds the whole network, or only the head (and the last
`trained_blocks` blocks of the backbone, with its head conv) on top of the pretrained backbone
that the offline packages supply, or an ensemble of such tops (`ensemble_blocks`, one entry per
member, see perception.classifier.ensemble).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet, Preprocessing
from perception.classifier.ensemble import PlaceEnsemble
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
    ensemble_blocks: tuple[int, ...] = ()
    """For an ensemble (PlaceEnsemble): each member's trained blocks; () for one network."""

    def __post_init__(self) -> None:
        if self.trained_blocks < 0 or (self.trained_blocks and self.head_only):
            raise ClassifierError(
                f"trained_blocks {self.trained_blocks} with head_only {self.head_only}: a model "
                "stores its head only, or its head and trained_blocks >= 1 blocks"
            )
        if self.ensemble_blocks and (
            self.head_only
            or self.trained_blocks
            or self.input_mode not in ("views", "views_pooled")
        ):
            raise ClassifierError(
                f"ensemble_blocks {list(self.ensemble_blocks)} with head_only {self.head_only}, "
                f"trained_blocks {self.trained_blocks}, input {self.input_mode!r}: an ensemble "
                "has views or views_pooled input and its members' blocks only"
            )

    @property
    def pretrained_base(self) -> bool:
        """Whether the rest of the backbone comes from the offline package's ImageNet weights."""
        return self.head_only or self.trained_blocks > 0 or bool(self.ensemble_blocks)


def stored_prefixes(net: PlaceNet | PlaceEnsemble, info: ModelInfo) -> tuple[str, ...]:
    """The state-dict key prefixes a checkpoint of `info` holds ('' = everything)."""
    if isinstance(net, PlaceEnsemble):
        return net.stored_prefixes()
    if info.trained_blocks:
        return net.trained_prefixes(info.trained_blocks)
    return ("head.",) if info.head_only else ("",)


def save_checkpoint(net: PlaceNet | PlaceEnsemble, info: ModelInfo, path: str | Path) -> None:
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
        "ensemble_blocks": json.dumps(list(info.ensemble_blocks)),
    }
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_file({k: v.contiguous() for k, v in state.items()}, str(tmp), metadata=metadata)
        os.replace(tmp, path)
    except (OSError, SafetensorError) as err:
        raise ClassifierError(f"model file {str(path)!r} cannot be written: {err}") from err


def check_writable(path: str | Path) -> None:
    """Raise ClassifierError naming `path` unless a model file can be written there (its
    folder is made when missing): checked before hours of training, not after."""
    path = Path(path)
    probe = path.with_name(path.name + ".probe")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise ClassifierError(f"model file {str(path)!r} cannot be written: {err}") from err


def _read_metadata(path: Path) -> dict[str, str]:
    from safetensors import safe_open

    with safe_open(str(path), framework="pt") as handle:
        return dict(handle.metadata() or {})


def load_checkpoint(path: str | Path) -> tuple[PlaceNet | PlaceEnsemble, ModelInfo]:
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
        prep = Preprocessing(raw["input_size"], tuple(raw["mean"]), tuple(raw["std"]))
        info = ModelInfo(
            meta["arch"],
            meta["input_mode"],
            classes,
            prep,
            json.loads(meta["head_only"]),
            int(json.loads(meta.get("trained_blocks", "0"))),
            tuple(int(k) for k in json.loads(meta.get("ensemble_blocks", "[]"))),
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
    for name, tensor in tensors.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise ClassifierError(f"model file {str(path)!r} has non-finite values in {name!r}")
    net = _network_for(info, path)
    prefixes = stored_prefixes(net, info)
    expected = {k for k in net.state_dict() if k.startswith(prefixes)}
    if set(tensors) != expected:
        odd = sorted(set(tensors) ^ expected)
        raise ClassifierError(
            f"model file {str(path)!r} does not fit {info.arch}: {len(odd)} tensors missing or "
            f"unexpected (first {odd[0]!r})"
        )
    own = net.state_dict()
    for name, tensor in sorted(tensors.items()):
        if tensor.shape != own[name].shape:
            raise ClassifierError(
                f"model file {str(path)!r} does not fit {info.arch}: tensor {name!r} has shape "
                f"{tuple(tensor.shape)}, the network's is {tuple(own[name].shape)}"
            )
    try:
        net.load_state_dict(tensors, strict=False)
    except RuntimeError as err:
        first = str(err).splitlines()[0]
        raise ClassifierError(
            f"model file {str(path)!r} does not fit {info.arch}: {first}"
        ) from err
    return net.eval(), info


def _network_for(info: ModelInfo, path: Path) -> PlaceNet | PlaceEnsemble:
    """The network a checkpoint of `info` fills, its pretrained parts already loaded."""
    if info.ensemble_blocks:
        if info.arch != "efficientnet_lite0":
            raise ClassifierError(
                f"model file {str(path)!r} is an ensemble of {info.arch}; only "
                "efficientnet_lite0 members can share a backbone"
            )
        pooled = info.input_mode == "views_pooled"
        try:
            return PlaceEnsemble(info.arch, len(info.classes), info.ensemble_blocks, pooled)
        except ClassifierError as err:
            raise ClassifierError(f"model file {str(path)!r}: {err}") from err
    pooled = info.input_mode == "views_pooled"
    net = PlaceNet(info.arch, len(info.classes), pretrained=info.pretrained_base, pooled=pooled)
    if info.trained_blocks > net.backbone.num_blocks:
        raise ClassifierError(
            f"model file {str(path)!r} has trained_blocks {info.trained_blocks}; {info.arch} "
            f"has {net.backbone.num_blocks} blocks to train"
        )
    return net


def combine_checkpoints(paths: Sequence[str | Path]) -> tuple[PlaceEnsemble, ModelInfo]:
    """One ensemble of two or more members from `train --train-blocks` checkpoints
    (efficientnet_lite0, `views` input) and ensembles of them, whose members join one by one
    (so a member can be added to the shipped model); each member keeps its trained blocks and
    head, and the files are unchanged. A pooled ensemble's members join without its pooled
    head (it was fitted to those members' features alone): the result has `views` input.

    Raises ClassifierError naming a file that cannot be a member, or one whose preprocessing
    differs from the first file's (load_checkpoint already insists on the same classes).
    """
    members: list[tuple[PlaceNet, int]] = []
    first: ModelInfo | None = None
    for path in paths:
        net, info = load_checkpoint(path)
        if isinstance(net, PlaceNet) and info.trained_blocks:
            found = [(net, info.trained_blocks)]
        elif isinstance(net, PlaceEnsemble):
            found = list(zip(net.nets, net.member_blocks, strict=True))
        else:
            found = []
        views = info.input_mode == "views" or (
            isinstance(net, PlaceEnsemble) and info.input_mode == "views_pooled"
        )
        if not found or info.arch != "efficientnet_lite0" or not views:
            raise ClassifierError(
                f"model file {str(path)!r} is not an efficientnet_lite0 views model with trained "
                "blocks (train --train-blocks) or an ensemble of them; only those share a "
                "backbone in an ensemble"
            )
        if first is None:
            first = info
        elif info.preprocessing != first.preprocessing:
            raise ClassifierError(
                f"model file {str(path)!r} has preprocessing {info.preprocessing}, "
                f"{str(paths[0])!r} {first.preprocessing}: the members share their input"
            )
        members.extend(found)
    if first is None or len(members) < 2:
        raise ClassifierError(f"an ensemble needs 2 or more members, got {len(members)}")
    ensemble = PlaceEnsemble(first.arch, len(first.classes), [k for _, k in members])
    for member, (net, _) in zip(ensemble.members, members, strict=True):
        member.load_state_dict(net.state_dict())
    info = ModelInfo(
        first.arch,
        "views",
        first.classes,
        first.preprocessing,
        head_only=False,
        ensemble_blocks=ensemble.member_blocks,
    )
    return ensemble.eval(), info
