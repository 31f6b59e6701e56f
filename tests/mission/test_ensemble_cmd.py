"""`ensemble`: train --train-blocks models combined into one file that classifies; a file
that cannot be a member, or a bad --out, gives one line."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from _place_set import tiny_model, tiny_place_set

from mission.cli import main
from perception.categories import CATEGORIES
from perception.classifier.backbones import ARCHITECTURES, PlaceNet
from perception.classifier.checkpoint import ModelInfo, load_checkpoint, save_checkpoint
from perception.classifier.ensemble import PlaceEnsemble


def _top(path: Path, blocks: int) -> Path:
    torch.manual_seed(blocks)
    net = PlaceNet("efficientnet_lite0", len(CATEGORIES), pretrained=True)
    prep = ARCHITECTURES["efficientnet_lite0"]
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


@pytest.mark.parametrize("problem", ["head-only member", "one member", "bad suffix"])
def test_ensemble_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str
) -> None:
    a = _top(tmp_path / "a.safetensors", 2)
    models, out = [str(a), str(tiny_model())], str(tmp_path / "ens.safetensors")
    expected = "is not an efficientnet_lite0 views model with trained blocks"
    if problem == "one member":
        models, expected = [str(a)], "2 or more model files, got 1"
    elif problem == "bad suffix":
        models, out, expected = [str(a), str(a)], str(tmp_path / "ens.pt"), "must end in"
    rc = main(["ensemble", *models, "--out", out])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert err[-1].startswith("semantic-explorer: error:") and expected in err[-1]
    assert not (tmp_path / "ens.safetensors").exists()
