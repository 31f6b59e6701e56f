"""`ensemble`: train --train-blocks models combined into one file that classifies; a file
that cannot be a member, or a bad --out, gives one line."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import torch
from _place_set import tiny_model, tiny_place_set

from mission.cli import main
from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet
from perception.classifier.checkpoint import ModelInfo, load_checkpoint, save_checkpoint
from perception.classifier.ensemble import PlaceEnsemble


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
