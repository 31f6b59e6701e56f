"""`train`: a frozen backbone's head on cached features, or every weight; writes a checkpoint
that loads, and its curves; bad input gives one line."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from _place_set import tiny_model, tiny_place_set

from mission.cli import main
from mission.commands.train_cmd import curves_path, split_places
from perception.categories import CATEGORIES
from perception.classifier.checkpoint import load_checkpoint

PROGRESS = re.compile(r"^([\w ]+: +\d+%\||\s*$)")  # a progress bar, or blank


def test_head_on_frozen_features_writes_a_small_loadable_checkpoint() -> None:
    model = tiny_model()
    net, info = load_checkpoint(model)
    assert info.arch == "efficientnet_lite0" and info.input_mode == "views"
    assert info.head_only and info.classes == CATEGORIES
    assert model.stat().st_size < 100_000  # the head alone
    assert curves_path(model).is_file() and curves_path(model).stat().st_size > 5_000
    # the features were cached once for the data set
    cache = tiny_place_set() / "cache"
    assert any(cache.glob("efficientnet_lite0_views*.npy"))


def test_split_keeps_every_category_in_training() -> None:
    import numpy as np

    labels = np.repeat(np.arange(8), 3)
    train, val = split_places(labels, 0.5, np.random.default_rng(0))
    assert set(labels[train]) == set(range(8))
    assert len(set(train) & set(val)) == 0 and train.size + val.size == 24


@pytest.mark.slow
def test_alexnet_from_scratch_takes_a_step_and_saves_the_whole_net(tmp_path: Path) -> None:
    solver = tmp_path / "s.yaml"
    solver.write_text("base_lr: 0.001\nmax_iter: 2\ntest_interval: 1\nbatch_size: 4\n")
    model = tmp_path / "alex.safetensors"
    args = [
        "train",
        "--data",
        str(tiny_place_set()),
        "--arch",
        "alexnet",
        "--input",
        "panorama",
        "--out",
        str(model),
        "--solver",
        str(solver),
        "--val-fraction",
        "0.5",
    ]
    assert main(args) == 0
    _, info = load_checkpoint(model)
    assert not info.head_only and info.input_mode == "panorama"
    assert curves_path(model).is_file()


def _copy_without_a_view(tmp_path: Path) -> Path:
    src = tiny_place_set()
    dst = tmp_path / "broken"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("cache"))
    first = json.loads((dst / "manifest.jsonl").read_text().splitlines()[0])
    (dst / first["views"][3]).unlink()
    return dst


@pytest.mark.parametrize(
    "problem",
    [
        "missing view",
        "black view",
        "bad suffix",
        "bad fraction",
        "no data",
        "negative seed",
        "unwritable out",
        "one category",
    ],
)
def test_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str
) -> None:
    data, out, extra = str(tiny_place_set()), str(tmp_path / "m.safetensors"), []
    expected = {
        "missing view": "missing file",
        "black view": "view_5.png is all black",
        "bad suffix": "must end in .safetensors",
        "bad fraction": "--val-fraction 1.5",
        "no data": "has no manifest.jsonl",
        "negative seed": "--seed -1 must be >= 0",
        "unwritable out": "cannot be written",
        "one category": "has no place of corridor, doorway",
    }[problem]
    if problem == "missing view":
        data = str(_copy_without_a_view(tmp_path))
    elif problem == "black view":
        dst = tmp_path / "black"
        shutil.copytree(tiny_place_set(), dst, ignore=shutil.ignore_patterns("cache"))
        first = json.loads((dst / "manifest.jsonl").read_text().splitlines()[0])
        cv2.imwrite(str(dst / first["views"][5]), np.zeros((120, 160, 3), np.uint8))
        data = str(dst)
    elif problem == "bad suffix":
        out = str(tmp_path / "m.pt")
    elif problem == "bad fraction":
        extra = ["--val-fraction", "1.5"]
    elif problem == "one category":
        dst = tmp_path / "offices"
        shutil.copytree(tiny_place_set(), dst, ignore=shutil.ignore_patterns("cache"))
        lines = (dst / "manifest.jsonl").read_text().splitlines()
        offices = [line for line in lines if '"category": "office"' in line]
        (dst / "manifest.jsonl").write_text("\n".join(offices) + "\n")
        data = str(dst)
    elif problem == "negative seed":
        extra = ["--seed", "-1"]
    elif problem == "unwritable out":
        (tmp_path / "file").write_text("")  # a file where the model's folder should be
        out = str(tmp_path / "file" / "m.safetensors")
    else:
        data = str(tmp_path)
    rc = main(
        [
            "train",
            "--data",
            data,
            "--arch",
            "efficientnet_lite0",
            "--input",
            "views",
            "--out",
            out,
            *extra,
        ]
    )
    # progress bars (`classify: 40%|…`) may come first: the error is then the one other line
    err = [e for e in capsys.readouterr().err.strip().splitlines() if not PROGRESS.match(e)]
    assert rc != 0
    assert err[-1].startswith("semantic-explorer: error:") and expected in err[-1]


def test_views_pooled_head_trains_saves_and_classifies(tmp_path: Path) -> None:
    from _place_set import TINY_SOLVER

    from perception.classifier.classifier import PlaceClassifier
    from perception.classifier.dataset import load_manifest, read_rgb

    data = tiny_place_set()
    solver = tmp_path / "s.yaml"
    solver.write_text(TINY_SOLVER)
    model = tmp_path / "pooled.safetensors"
    args = ["train", "--data", str(data), "--arch", "efficientnet_lite0"]
    args += ["--input", "views_pooled", "--out", str(model), "--solver", str(solver)]
    assert main([*args, "--augment", "0", "--val-fraction", "0.5"]) == 0
    net, info = load_checkpoint(model)
    assert info.input_mode == "views_pooled" and info.head_only and net.pooled
    assert model.stat().st_size < 200_000
    # the standardisation learnt from the training features is not the identity
    assert not bool((net.head.scale == 1).all())  # type: ignore[union-attr]
    record = load_manifest(data)[0]
    result = PlaceClassifier(model).classify(views=[read_rgb(v) for v in record.views])
    assert abs(result.probabilities.sum() - 1.0) < 1e-9 and result.label in CATEGORIES


def test_views_pooled_refuses_a_network_trained_from_scratch(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["train", "--data", str(tiny_place_set()), "--arch", "alexnet"]
    args += ["--input", "views_pooled", "--out", str(tmp_path / "m.safetensors")]
    assert main(args) != 0
    assert "views_pooled needs a frozen pretrained backbone, not alexnet" in capsys.readouterr().err


def test_train_blocks_stores_the_trained_top_and_classifies(tmp_path: Path) -> None:
    import torch
    from _place_set import TINY_SOLVER

    from perception.classifier.backbones import PlaceNet
    from perception.classifier.classifier import PlaceClassifier
    from perception.classifier.dataset import load_manifest, read_rgb

    data = tiny_place_set()
    solver = tmp_path / "s.yaml"
    solver.write_text(TINY_SOLVER.replace("max_iter: 60", "max_iter: 4").replace("30", "2"))
    model = tmp_path / "top.safetensors"
    args = ["train", "--data", str(data), "--arch", "efficientnet_lite0", "--input", "views"]
    args += ["--out", str(model), "--solver", str(solver), "--train-blocks", "2"]
    assert main([*args, "--augment", "1", "--val-fraction", "0.5"]) == 0
    net, info = load_checkpoint(model)
    assert info.trained_blocks == 2 and not info.head_only and info.pretrained_base
    # the head, blocks 14 and 15 and the head conv (6.1 MB): more than a head (41 kB), less
    # than the whole network (13.6 MB)
    assert 100_000 < model.stat().st_size < 10_000_000
    assert any((data / "cache").glob("efficientnet_lite0_views_b14_aug1s0.npy"))
    pretrained = PlaceNet("efficientnet_lite0", 8, pretrained=True).state_dict()
    trained = net.state_dict()
    key = "backbone.body.net._blocks.15._project_conv.weight"
    assert not torch.equal(trained[key], pretrained[key])  # trained and stored
    key = "backbone.body.net._blocks.13._project_conv.weight"
    assert torch.equal(trained[key], pretrained[key])  # from the offline package
    record = load_manifest(data)[0]
    result = PlaceClassifier(model).classify(views=[read_rgb(v) for v in record.views])
    assert abs(result.probabilities.sum() - 1.0) < 1e-9 and result.label in CATEGORIES


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--arch", "mobilenet_v2"], "needs --arch efficientnet_lite0 --input views"),
        (["--input", "panorama"], "needs --arch efficientnet_lite0 --input views"),
        (["--train-blocks", "17"], "--train-blocks 17 must be in 1..16"),
    ],
)
def test_train_blocks_bad_arguments_give_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    args = ["train", "--data", str(tiny_place_set()), "--arch", "efficientnet_lite0"]
    args += ["--input", "views", "--out", str(tmp_path / "m.safetensors"), "--train-blocks", "3"]
    assert main([*args, *extra]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("semantic-explorer: error:") and message in err[-1]
