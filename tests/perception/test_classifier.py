"""Checkpoints round-trip and refuse bad files; the classifier fuses views and checks input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet
from perception.classifier.checkpoint import (
    ModelInfo,
    combine_checkpoints,
    load_checkpoint,
    save_checkpoint,
)
from perception.classifier.classifier import Classification, PlaceClassifier, fuse_views
from perception.errors import ClassifierError


def _info(arch: str = "mobilenet_v2", mode: str = "views", head_only: bool = True) -> ModelInfo:
    return ModelInfo(arch, mode, CATEGORIES, ARCHITECTURES[arch], head_only)


@pytest.fixture(scope="module")
def head_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    torch.manual_seed(0)
    net = PlaceNet("mobilenet_v2", len(CATEGORIES), pretrained=True)
    path = tmp_path_factory.mktemp("model") / "head.safetensors"
    save_checkpoint(net, _info(), path)
    return path


def _rng_views(n: int = 8, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 256, (240, 320, 3), dtype=np.uint8) for _ in range(n)]


def test_head_only_checkpoint_round_trips(head_checkpoint: Path) -> None:
    net, info = load_checkpoint(head_checkpoint)
    assert info == _info()
    torch.manual_seed(0)
    original = PlaceNet("mobilenet_v2", len(CATEGORIES), pretrained=True)
    assert torch.equal(net.head.state_dict()["weight"], original.head.state_dict()["weight"])
    assert head_checkpoint.stat().st_size < 100_000  # the head alone, not the backbone


def test_full_checkpoint_round_trips(tmp_path: Path) -> None:
    net = PlaceNet("alexnet", len(CATEGORIES), pretrained=False)
    save_checkpoint(net, _info("alexnet", "panorama", head_only=False), tmp_path / "a.st")
    loaded, info = load_checkpoint(tmp_path / "a.st")
    assert info.arch == "alexnet" and not info.head_only
    for (k, v), (k2, v2) in zip(net.state_dict().items(), loaded.state_dict().items(), strict=True):
        assert k == k2 and torch.equal(v, v2)


def test_classify_fuses_views_by_mean_log_probability(head_checkpoint: Path) -> None:
    clf = PlaceClassifier(head_checkpoint)
    views = _rng_views()
    per_view = clf.log_probabilities(views)
    result = clf.classify(views=views)
    expected = np.exp(per_view.mean(axis=0))
    expected /= expected.sum()
    np.testing.assert_allclose(result.probabilities, expected, rtol=1e-9)
    assert result.label == CATEGORIES[int(np.argmax(expected))]
    assert abs(result.probabilities.sum() - 1.0) < 1e-9


def test_onnx_runtime_agrees_with_torch(head_checkpoint: Path, tmp_path: Path) -> None:
    views = _rng_views(2)
    a = PlaceClassifier(head_checkpoint).log_probabilities(views)
    b = PlaceClassifier(head_checkpoint, runtime="onnx").log_probabilities(views)
    np.testing.assert_allclose(a, b, atol=1e-4)


def test_the_onnx_export_prints_no_exporter_remarks(tmp_path: Path) -> None:
    """The shipped EfficientNet-Lite0 pair: its export used to print 3 UserWarnings."""
    import warnings

    from perception.classifier.checkpoint import load_checkpoint
    from perception.classifier.onnx_runtime import export_onnx
    from perception.classifier.shipped_model import shipped_model_path

    net, info = load_checkpoint(shipped_model_path())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        export_onnx(net, info, tmp_path / "m.onnx")
    assert (tmp_path / "m.onnx").stat().st_size > 0
    assert [str(w.message) for w in caught if w.category is UserWarning] == []  # what users see


def test_fusion_of_confident_views() -> None:
    log_p = np.log(np.full((3, 8), 0.01))
    log_p[:, 2] = np.log(0.93)
    out = Classification.from_log_probabilities(fuse_views(log_p))
    assert out.label == CATEGORIES[2] and out.probabilities[2] > 0.9


@pytest.mark.parametrize(
    ("view", "message"),
    [
        (np.zeros((240, 320, 3), np.uint8), "view 3 is all black"),
        (np.full((240, 320), 90, np.uint8), r"view 3 has shape \(240, 320\)"),
        (np.full((240, 320, 4), 90, np.uint8), "expected \\(H, W, 3\\)"),
        (np.full((240, 320, 3), 0.5, np.float32), "view 3 has dtype float32"),
    ],
)
def test_bad_views_are_named(head_checkpoint: Path, view: np.ndarray, message: str) -> None:
    views = _rng_views()
    views[3] = view
    with pytest.raises(ClassifierError, match=message):
        PlaceClassifier(head_checkpoint).classify(views=views)


def test_missing_and_corrupt_checkpoints_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ClassifierError, match="does not exist"):
        load_checkpoint(tmp_path / "none.safetensors")
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"\x00\x01garbage" * 10)
    with pytest.raises(ClassifierError, match="not a readable safetensors"):
        load_checkpoint(corrupt)


GOOD_PREP = {"input_size": 224, "mean": [0.5] * 3, "std": [0.5] * 3}


def _head_checkpoint(
    path: Path,
    classes: list[str] | tuple[str, ...] = CATEGORIES,
    prep: dict[str, object] | None = None,
    weight: torch.Tensor | None = None,
) -> Path:
    """A head-only mobilenet_v2 checkpoint at `path` with the given metadata and head weight."""
    from safetensors.torch import save_file

    meta = {
        "format": "semantic-explorer/place-classifier/1",
        "arch": "mobilenet_v2",
        "input_mode": "views",
        "classes": json.dumps(list(classes)),
        "preprocessing": json.dumps(GOOD_PREP if prep is None else prep),
        "head_only": "true",
    }
    head = torch.zeros(len(classes), 1280) if weight is None else weight
    save_file({"head.weight": head, "head.bias": torch.zeros(len(classes))}, str(path), meta)
    return path


def test_a_checkpoint_with_another_class_list_is_refused(tmp_path: Path) -> None:
    path = _head_checkpoint(tmp_path / "other.safetensors", classes=["kitchen", "bathroom"])
    with pytest.raises(ClassifierError, match="has classes \\['kitchen', 'bathroom'\\]"):
        load_checkpoint(path)


@pytest.mark.parametrize(
    ("prep", "named"),
    [
        ({**GOOD_PREP, "input_size": 0}, "input_size 0"),
        ({**GOOD_PREP, "mean": [0.5] * 2}, "mean \\[0.5, 0.5\\]"),
        ({**GOOD_PREP, "mean": "abc"}, "mean \\['a', 'b', 'c'\\]"),
        ({**GOOD_PREP, "std": [0.5, 0.0, 0.5]}, "std .* must be > 0"),
    ],
)
def test_a_checkpoint_with_unusable_preprocessing_is_refused_by_name(
    tmp_path: Path, prep: dict[str, object], named: str
) -> None:
    path = _head_checkpoint(tmp_path / "prep.safetensors", prep=prep)
    with pytest.raises(ClassifierError, match=f"bad metadata: {named}"):
        load_checkpoint(path)


def test_a_checkpoint_with_nan_weights_is_refused_by_name(tmp_path: Path) -> None:
    weight = torch.zeros(8, 1280)
    weight[3, 7] = float("nan")
    path = _head_checkpoint(tmp_path / "nan.safetensors", weight=weight)
    with pytest.raises(ClassifierError, match="non-finite values in 'head.weight'"):
        load_checkpoint(path)


def test_a_checkpoint_with_a_tensor_of_another_shape_names_it(tmp_path: Path) -> None:
    path = _head_checkpoint(tmp_path / "shape.safetensors", weight=torch.zeros(8, 1024))
    with pytest.raises(
        ClassifierError, match=r"tensor 'head.weight' has shape \(8, 1024\), the network's is"
    ):
        load_checkpoint(path)


def test_unknown_architecture_is_named() -> None:
    with pytest.raises(ClassifierError, match="unknown architecture 'resnet'"):
        PlaceNet("resnet", 8, pretrained=False)


@pytest.fixture(scope="module")
def pooled_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    torch.manual_seed(1)
    net = PlaceNet("mobilenet_v2", len(CATEGORIES), pretrained=True, pooled=True)
    with torch.no_grad():  # a non-trivial standardisation, which must survive the file
        net.head.centre.uniform_(0.0, 0.5)  # type: ignore[operator]
        net.head.scale.uniform_(0.5, 2.0)  # type: ignore[operator]
    path = tmp_path_factory.mktemp("model") / "pooled.safetensors"
    save_checkpoint(net, _info(mode="views_pooled"), path)
    return path


def test_pooled_checkpoint_round_trips_with_its_standardisation(pooled_checkpoint: Path) -> None:
    net, info = load_checkpoint(pooled_checkpoint)
    assert info.input_mode == "views_pooled" and net.pooled
    torch.manual_seed(1)
    original = PlaceNet("mobilenet_v2", len(CATEGORIES), pretrained=True, pooled=True)
    with torch.no_grad():
        original.head.centre.uniform_(0.0, 0.5)  # type: ignore[operator]
        original.head.scale.uniform_(0.5, 2.0)  # type: ignore[operator]
    for key, value in original.head.state_dict().items():
        assert torch.equal(net.head.state_dict()[key], value), key
    assert pooled_checkpoint.stat().st_size < 200_000  # the head alone


def test_pooled_model_classifies_the_views_mean_and_max_features(
    pooled_checkpoint: Path,
) -> None:
    from perception.classifier.preprocess import to_batch

    clf = PlaceClassifier(pooled_checkpoint)
    views = _rng_views()
    result = clf.classify(views=views)
    with torch.inference_mode():
        feats = clf.net.backbone(to_batch(views, ARCHITECTURES["mobilenet_v2"]))
        z = torch.cat([feats.mean(0), feats.amax(0)])
        z = (z - clf.net.head.centre) / clf.net.head.scale  # type: ignore[operator]
        logits = clf.net.head.linear(z).double()  # type: ignore[operator]
    expected = torch.softmax(logits, 0).numpy()
    np.testing.assert_allclose(result.probabilities, expected, rtol=1e-5)
    # the order of the views does not matter
    shuffled = clf.classify(views=views[::-1])
    np.testing.assert_allclose(shuffled.probabilities, result.probabilities, atol=1e-6)
    with pytest.raises(ClassifierError, match="classifies views; none given"):
        clf.classify(panorama=views[0])
    with pytest.raises(ClassifierError, match="pools the 8 views of a place; got 1"):
        clf.classify(views=views[:1])  # one image: not what the pooled head was trained on


def test_pooled_onnx_runtime_agrees_with_torch(pooled_checkpoint: Path) -> None:
    views = _rng_views(8, seed=3)
    a = PlaceClassifier(pooled_checkpoint).classify(views=views).probabilities
    b = PlaceClassifier(pooled_checkpoint, runtime="onnx").classify(views=views).probabilities
    np.testing.assert_allclose(a, b, atol=1e-4)


def _trained_top(blocks: int, seed: int) -> tuple[PlaceNet, ModelInfo]:
    """An efficientnet_lite0 views network as if its last `blocks` blocks were trained (seed
    ≥ 1: block 15 and the random head differ from the package's) and its ModelInfo."""
    torch.manual_seed(seed)
    net = PlaceNet("efficientnet_lite0", len(CATEGORIES), pretrained=True)
    with torch.no_grad():
        net.backbone.body.net._blocks[15]._project_conv.weight.mul_(1.0 + 0.5 * seed)
    info = ModelInfo(
        "efficientnet_lite0",
        "views",
        CATEGORIES,
        ARCHITECTURES["efficientnet_lite0"],
        head_only=False,
        trained_blocks=blocks,
    )
    return net, info


def test_a_trained_blocks_checkpoint_stores_the_top_and_refuses_a_mismatch(tmp_path: Path) -> None:
    from safetensors import safe_open
    from safetensors.torch import load_file, save_file

    net, info = _trained_top(blocks=2, seed=1)
    path = tmp_path / "top.safetensors"
    save_checkpoint(net, info, path)
    stored = load_file(str(path))
    assert all(
        k.startswith(
            (
                "head.",
                "backbone.body.net._blocks.14.",
                "backbone.body.net._blocks.15.",
                "backbone.body.net._conv_head.",
                "backbone.body.net._bn1.",
            )
        )
        for k in stored
    )
    loaded, loaded_info = load_checkpoint(path)
    assert loaded_info == info
    for (k, v), (k2, v2) in zip(net.state_dict().items(), loaded.state_dict().items(), strict=True):
        assert k == k2 and torch.equal(v, v2), k
    # metadata claiming one trained block for a file holding two is refused, naming the file
    with safe_open(str(path), framework="pt") as handle:
        meta = dict(handle.metadata())
    meta["trained_blocks"] = "1"
    save_file(stored, str(tmp_path / "bad.safetensors"), meta)
    with pytest.raises(ClassifierError, match="bad.safetensors.*does not fit efficientnet_lite0"):
        load_checkpoint(tmp_path / "bad.safetensors")
    meta["trained_blocks"] = "2"
    meta["head_only"] = "true"
    save_file(stored, str(tmp_path / "bad.safetensors"), meta)
    with pytest.raises(ClassifierError, match="trained_blocks 2 with head_only True"):
        load_checkpoint(tmp_path / "bad.safetensors")
    meta["head_only"] = "false"
    meta["trained_blocks"] = "40"
    save_file(stored, str(tmp_path / "bad.safetensors"), meta)
    with pytest.raises(ClassifierError, match="trained_blocks 40"):
        load_checkpoint(tmp_path / "bad.safetensors")


def _top_model(tmp_path: Path, name: str, blocks: int, seed: int) -> Path:
    """An efficientnet_lite0 `--train-blocks` checkpoint whose top differs from the package's."""
    net, info = _trained_top(blocks, seed)
    path = tmp_path / name
    save_checkpoint(net, info, path)
    return path


def test_an_ensemble_averages_its_members_and_round_trips(tmp_path: Path) -> None:
    from safetensors.torch import load_file

    paths = [
        _top_model(tmp_path, "a.safetensors", 2, 1),
        _top_model(tmp_path, "b.safetensors", 3, 2),
    ]
    ensemble, info = combine_checkpoints(paths)
    assert info.ensemble_blocks == (2, 3) and info.pretrained_base and not info.trained_blocks
    assert ensemble.first_block == 13  # blocks 0..12 are the package's in both members
    save_checkpoint(ensemble, info, tmp_path / "ens.safetensors")
    stored = load_file(str(tmp_path / "ens.safetensors"))
    assert any(k.startswith("members.1.backbone.body.net._blocks.13.") for k in stored)
    assert not any(k.startswith("members.0.backbone.body.net._blocks.13.") for k in stored)
    loaded, loaded_info = load_checkpoint(tmp_path / "ens.safetensors")
    assert loaded_info == info
    x = torch.randn(3, 3, 224, 224)
    with torch.inference_mode():
        members = [load_checkpoint(p)[0](x).log_softmax(dim=1) for p in paths]
        expected = torch.stack(members).mean(dim=0)
        torch.testing.assert_close(loaded(x), expected, atol=1e-5, rtol=1e-5)
    # the classifier fuses the ensemble's per-view log-probabilities over the views
    views = _rng_views(8, seed=4)
    a = PlaceClassifier(tmp_path / "ens.safetensors").classify(views=views).probabilities
    b = PlaceClassifier(tmp_path / "ens.safetensors", runtime="onnx").classify(views=views)
    np.testing.assert_allclose(a, b.probabilities, atol=1e-4)


def test_an_ensemble_refuses_unfit_members_and_bad_metadata(
    tmp_path: Path, head_checkpoint: Path
) -> None:
    from safetensors import safe_open
    from safetensors.torch import load_file, save_file

    top = _top_model(tmp_path, "top.safetensors", 2, 1)
    with pytest.raises(ClassifierError, match="head.safetensors.*is not an efficientnet_lite0"):
        combine_checkpoints([top, head_checkpoint])
    with pytest.raises(ClassifierError, match="2 or more members, got 1"):
        combine_checkpoints([top])
    ensemble, info = combine_checkpoints([top, top])
    save_checkpoint(ensemble, info, tmp_path / "ens.safetensors")
    stored = load_file(str(tmp_path / "ens.safetensors"))
    with safe_open(str(tmp_path / "ens.safetensors"), framework="pt") as handle:
        meta = dict(handle.metadata())
    for blocks, message in (("[2]", "needs 2 or more members"), ("[2, 3]", "does not fit")):
        save_file(stored, str(tmp_path / "bad.safetensors"), {**meta, "ensemble_blocks": blocks})
        with pytest.raises(ClassifierError, match=f"bad.safetensors.*{message}"):
            load_checkpoint(tmp_path / "bad.safetensors")
    save_file(stored, str(tmp_path / "bad.safetensors"), {**meta, "trained_blocks": "2"})
    with pytest.raises(ClassifierError, match=r"ensemble_blocks \[2, 2\] with .*trained_blocks 2"):
        load_checkpoint(tmp_path / "bad.safetensors")


def test_pooling_refuses_an_ensemble_pooled_already(tmp_path: Path) -> None:
    from dataclasses import replace

    from perception.classifier.ensemble import PlaceEnsemble
    from perception.classifier.pooled_ensemble import pool_ensemble

    top = _top_model(tmp_path, "top.safetensors", 2, 1)
    _, info = combine_checkpoints([top, top])
    pooled = PlaceEnsemble(info.arch, len(CATEGORIES), info.ensemble_blocks, pooled=True)
    with pytest.raises(ClassifierError, match="pooled already"):
        pool_ensemble(pooled, replace(info, input_mode="views_pooled"), [])
