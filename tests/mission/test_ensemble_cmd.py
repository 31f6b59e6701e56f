"""`ensemble`: train --train-blocks models combined into one file that classifies; a file
that cannot be a member, or a bad --out, gives one line."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from _place_set import tiny_model, tiny_place_set

from mission.cli import main
from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet
from perception.classifier.checkpoint import ModelInfo, load_checkpoint, save_checkpoint
from perception.classifier.classifier import PlaceClassifier
from perception.classifier.dataset import load_manifest, read_rgb
from perception.classifier.ensemble import PlaceEnsemble
from perception.classifier.preprocess import to_batch


def _top(path: Path, blocks: int, input_size: int = 224) -> Path:
    torch.manual_seed(blocks)
    net = PlaceNet("efficientnet_lite0", len(CATEGORIES), pretrained=True)
    prep = replace(ARCHITECTURES["efficientnet_lite0"], input_size=input_size)
    save_checkpoint(
        net, ModelInfo("efficientnet_lite0", "views", CATEGORIES, prep, False, blocks), path
    )
    return path


def test_ensemble_writes_a_model_of_its_members(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = _top(tmp_path / "a.safetensors", 1), _top(tmp_path / "b.safetensors", 4)
    out = tmp_path / "ens.safetensors"
    assert main(["ensemble", str(a), str(b), "--out", str(out)]) == 0
    assert "ensemble of 2 members (trained blocks 1, 4)" in capsys.readouterr().out
    net, info = load_checkpoint(out)
    assert isinstance(net, PlaceEnsemble) and info.ensemble_blocks == (1, 4)
    place = sorted((tiny_place_set() / "places").iterdir())[0]
    capsys.readouterr()
    assert main(["classify", str(place), "--model", str(out)]) == 0
    assert any(c in capsys.readouterr().out for c in CATEGORIES)


def test_an_ensemble_joins_a_new_ensemble_member_by_member(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b, c = (_top(tmp_path / f"{n}.safetensors", k) for n, k in (("a", 1), ("b", 4), ("c", 2)))
    pair, three = tmp_path / "pair.safetensors", tmp_path / "three.safetensors"
    assert main(["ensemble", str(a), str(b), "--out", str(pair)]) == 0
    assert main(["ensemble", str(pair), str(c), "--out", str(three)]) == 0
    assert "ensemble of 3 members (trained blocks 1, 4, 2)" in capsys.readouterr().out
    net, info = load_checkpoint(three)
    assert isinstance(net, PlaceEnsemble) and info.ensemble_blocks == (1, 4, 2)
    # the members are the files' networks, weights and all
    for member, source in zip(net.nets, (a, b, c), strict=True):
        expected = load_checkpoint(source)[0].state_dict()
        got = member.state_dict()
        assert all(torch.equal(got[k], expected[k]) for k in expected)


@pytest.mark.parametrize(
    "problem",
    ["head-only member", "one member", "bad suffix", "other preprocessing", "a member twice"],
)
def test_ensemble_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str
) -> None:
    a = _top(tmp_path / "a.safetensors", 2)
    models, out = [str(a), str(tiny_model())], str(tmp_path / "ens.safetensors")
    expected = "is not an efficientnet_lite0 views model with trained blocks"
    if problem == "one member":
        models, expected = [str(a)], "2 or more members, got 1"
    elif problem == "other preprocessing":
        other = _top(tmp_path / "o.safetensors", 2, input_size=256)
        models, expected = [str(a), str(other)], "the members share their input"
    elif problem == "a member twice":
        models, expected = [str(a), str(tmp_path / "." / "a.safetensors")], "is given twice"
    elif problem == "bad suffix":
        models, out, expected = [str(a), str(a)], str(tmp_path / "ens.pt"), "must end in"
    rc = main(["ensemble", *models, "--out", out])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert err[-1].startswith("semantic-explorer: error:") and expected in err[-1]
    assert not (tmp_path / "ens.safetensors").exists()


def test_a_pooled_ensemble_fits_its_head_on_a_data_set_and_classifies(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = _top(tmp_path / "a.safetensors", 1), _top(tmp_path / "b.safetensors", 4)
    out, data = tmp_path / "pooled.safetensors", tiny_place_set()
    args = ["ensemble", str(a), str(b), "--out", str(out), "--pooled-on", str(data)]
    assert main(args) == 0
    said = capsys.readouterr().out
    assert f"a pooled head fitted on 16 places of {data}, C " in said
    # the tiny set's 2 buildings are the 2 folds; every C of the default grid is reported
    assert "held-out errors over 2 folds of buildings: 0.001: " in said and "0.1: " in said
    net, info = load_checkpoint(out)
    assert isinstance(net, PlaceEnsemble) and net.pooled_head is not None
    assert info.input_mode == "views_pooled" and info.ensemble_blocks == (1, 4)
    for member, source in zip(net.nets, (a, b), strict=True):  # the members are unchanged
        expected = load_checkpoint(source)[0].state_dict()
        assert all(torch.equal(member.state_dict()[k], expected[k]) for k in expected)
    # one place's 8 views in, one decision out: the head on both members' features, pooled
    records = load_manifest(data)
    batch = to_batch([read_rgb(p) for p in records[0].views], info.preprocessing, "view")
    with torch.inference_mode():
        features = torch.cat([m.backbone(batch) for m in net.nets], dim=1)
        torch.testing.assert_close(net(batch), net.pooled_head(features[None]))
    # the head learnt its training places (a random one names 1 in 8)
    torch_model = PlaceClassifier(out)
    right = sum(
        torch_model.classify(views=[read_rgb(p) for p in r.views]).label == r.category
        for r in records
    )
    assert right >= 14
    views = [read_rgb(p) for p in records[3].views]
    onnx = PlaceClassifier(out, runtime="onnx").classify(views=views).probabilities
    np.testing.assert_allclose(torch_model.classify(views=views).probabilities, onnx, atol=1e-4)
    assert main(["classify", str(records[0].views[0].parent), "--model", str(out)]) == 0


def test_a_pooled_ensembles_members_join_another_without_its_head(tmp_path: Path) -> None:
    a, b, c = (_top(tmp_path / f"{n}.safetensors", k) for n, k in (("a", 1), ("b", 4), ("c", 2)))
    pooled, three = tmp_path / "pooled.safetensors", tmp_path / "three.safetensors"
    args = ["ensemble", str(a), str(b), "--out", str(pooled), "--pooled-on"]
    assert main([*args, str(tiny_place_set()), "--pooled-c", "0.01"]) == 0
    assert main(["ensemble", str(pooled), str(c), "--out", str(three)]) == 0
    net, info = load_checkpoint(three)
    assert isinstance(net, PlaceEnsemble) and net.pooled_head is None
    assert info.input_mode == "views" and info.ensemble_blocks == (1, 4, 2)


def test_pooling_on_two_sets_fits_on_their_places_together(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = _top(tmp_path / "a.safetensors", 1), _top(tmp_path / "b.safetensors", 2)
    first, second = tiny_place_set(), tmp_path / "again"
    shutil.copytree(first, second)
    out = tmp_path / "pooled.safetensors"
    args = ["ensemble", str(a), str(b), "--out", str(out), "--pooled-c", "0.003"]
    assert main([*args, "--pooled-on", str(first), "--pooled-on", str(second)]) == 0
    assert f"fitted on 32 places of {first}, {second}, C 0.003\n" in capsys.readouterr().out
    assert load_checkpoint(out)[1].input_mode == "views_pooled"


@pytest.mark.parametrize(
    "problem",
    [
        "no data set",
        "a category missing",
        "a view missing",
        "a negative seed",
        "a set twice",
        "a bad C",
        "C without pooling",
    ],
)
def test_pooling_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str
) -> None:
    a, b = _top(tmp_path / "a.safetensors", 1), _top(tmp_path / "b.safetensors", 2)
    models, data = [str(a), str(b)], tmp_path / "set"
    pooling = ["--pooled-on", str(data)]
    extra: list[str] = []
    if problem == "no data set":
        expected = "has no manifest.jsonl"
    elif problem == "a negative seed":
        extra, expected = ["--seed", "-1"], "--seed -1 must be >= 0"
    elif problem == "a set twice":
        extra, expected = ["--pooled-on", f"{data}/."], "is given twice"
    elif problem == "a bad C":
        extra, expected = ["--pooled-c", "0.01,-1"], "--pooled-c '0.01,-1' must be positive"
    elif problem == "C without pooling":
        pooling, extra, expected = [], ["--pooled-c", "0.01"], "--pooled-c needs --pooled-on"
    else:
        shutil.copytree(tiny_place_set(), data)
        if problem == "a category missing":
            lines = (data / "manifest.jsonl").read_text().splitlines()
            kept = [line for line in lines if json.loads(line)["category"] != "office"]
            (data / "manifest.jsonl").write_text("\n".join(kept) + "\n")
            expected = "the pooling set has 0 places of office"
        else:
            view = load_manifest(data)[5].views[2]
            view.unlink()
            expected = view.name
    out = tmp_path / "ens.safetensors"
    rc = main(["ensemble", *models, "--out", str(out), *pooling, *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert err[-1].startswith("semantic-explorer: error:") and expected in err[-1]
    assert not out.exists()
