"""ONNX export of a place network and an onnxruntime session to run it on the CPU."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from perception.classifier.backbones import PlaceNet
from perception.classifier.checkpoint import ModelInfo
from perception.errors import ClassifierError


def export_onnx(net: PlaceNet, info: ModelInfo, path: str | Path) -> Path:
    """Write `net` as ONNX (input "images" (N, 3, S, S), output "logits" (N, 8)) atomically."""
    path = Path(path)
    size = info.preprocessing.input_size
    tmp = path.with_name(path.name + ".tmp")
    torch.onnx.export(
        net.eval(),
        (torch.zeros(1, 3, size, size),),
        str(tmp),
        input_names=["images"],
        output_names=["logits"],
        dynamic_axes={"images": {0: "n"}, "logits": {0: "n"}},
        opset_version=17,
        dynamo=False,
    )
    os.replace(tmp, path)
    return path


def open_session(net: PlaceNet, info: ModelInfo, checkpoint: Path, threads: int) -> Any:
    """An onnxruntime session for the checkpoint, exporting `<checkpoint>.onnx` when it is
    missing or older than the checkpoint."""
    try:
        import onnxruntime as ort
    except ImportError as err:
        raise ClassifierError("runtime 'onnx' needs the onnxruntime package") from err
    onnx_path = checkpoint.with_suffix(".onnx")
    if not os.access(checkpoint.parent, os.W_OK):  # e.g. the model shipped in site-packages
        cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "semantic-explorer"
        cache.mkdir(parents=True, exist_ok=True)
        onnx_path = cache / onnx_path.name
    if not onnx_path.exists() or onnx_path.stat().st_mtime < checkpoint.stat().st_mtime:
        export_onnx(net, info, onnx_path)
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return ort.InferenceSession(str(onnx_path), options, providers=["CPUExecutionProvider"])
