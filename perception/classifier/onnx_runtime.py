"""ONNX export of a place network and an onnxruntime session to run it on the CPU."""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path
from typing import Any

import torch

from perception.classifier.backbones import PlaceNet
from perception.classifier.checkpoint import ModelInfo
from perception.classifier.ensemble import PlaceEnsemble
from perception.errors import ClassifierError


def export_onnx(net: PlaceNet | PlaceEnsemble, info: ModelInfo, path: str | Path) -> Path:
    """Write `net` as ONNX (input "images" (N, 3, S, S), output "logits" (N, 8), or (1, 8)
    for a pooled head over one place's N views) atomically."""
    path = Path(path)
    size = info.preprocessing.input_size
    tmp = path.with_name(path.name + ".tmp")
    pooled = info.input_mode == "views_pooled"
    axes = {"images": {0: "n"}} if pooled else {"images": {0: "n"}, "logits": {0: "n"}}
    with warnings.catch_warnings():
        # The exporter notes each strided slice that it leaves unfolded (3 lines an export):
        # a remark on the graph's size, not on its results.
        warnings.filterwarnings("ignore", "Constant folding - Only steps=1", UserWarning)
        torch.onnx.export(
            net.eval(),
            (torch.zeros(2 if pooled else 1, 3, size, size),),
            str(tmp),
            input_names=["images"],
            output_names=["logits"],
            dynamic_axes=axes,
            opset_version=17,
            dynamo=False,
        )
    os.replace(tmp, path)
    return path


def open_session(
    net: PlaceNet | PlaceEnsemble, info: ModelInfo, checkpoint: Path, threads: int
) -> Any:
    """An onnxruntime session for the checkpoint. The ONNX export lives in the user's cache
    ($XDG_CACHE_HOME or ~/.cache, /semantic-explorer), named by a digest of the checkpoint's
    bytes, so it never lands in the source tree and a changed checkpoint is exported anew."""
    try:
        import onnxruntime as ort
    except ImportError as err:
        raise ClassifierError("runtime 'onnx' needs the onnxruntime package") from err
    digest = hashlib.sha256(checkpoint.read_bytes()).hexdigest()[:16]
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "semantic-explorer"
    cache.mkdir(parents=True, exist_ok=True)
    onnx_path = cache / f"{checkpoint.stem}-{digest}.onnx"
    if not onnx_path.exists():
        export_onnx(net, info, onnx_path)
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return ort.InferenceSession(str(onnx_path), options, providers=["CPUExecutionProvider"])
