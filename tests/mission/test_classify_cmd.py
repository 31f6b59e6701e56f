"""`classify`: a place folder or image gives a distribution and a label, a data set gives
summary.json; the shipped model names most places of a fresh simulator set; bad input, one line."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from _place_set import tiny_model, tiny_place_set
from safetensors.torch import load_file, save_file

from mission.cli import main
from perception.categories import CATEGORIES
from perception.classifier.classifier import PlaceClassifier
from perception.classifier.shipped_model import shipped_model_path
from perception.errors import ClassifierError

PROGRESS = re.compile(r"^([\w ]+: +\d+%\||\s*$)")  # a progress bar, or blank


def _place(name: str = "office_0000") -> Path:
    return tiny_place_set() / "places" / name


def test_place_folder_prints_the_distribution_and_plots_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plot = tmp_path / "fig7.png"
    model = tiny_model()
    capsys.readouterr()  # what building the fixtures printed
    rc = main(["classify", str(_place()), "--model", str(model), "--plot", str(plot)])
    assert rc == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(CATEGORIES) + 1
    probs = [float(line.split()[-1]) for line in lines[:-1]]
    assert sum(probs) == pytest.approx(1.0, abs=0.01)
    assert lines[-1].startswith("label: ")
    best = lines[int(np.argmax(probs))].rsplit(" ", 1)[0].strip()
    assert lines[-1] == f"label: {best}"
    assert plot.stat().st_size > 5_000


def test_one_image_is_one_view_of_a_views_model(capsys: pytest.CaptureFixture[str]) -> None:
    tiny_model()
    capsys.readouterr()
    assert main(["classify", str(_place() / "view_2.png"), "--model", str(tiny_model())]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("label: ")


def test_whole_data_set_writes_summary(tmp_path: Path) -> None:
    out = tmp_path / "cls"
    assert (
        main(
            [
                "classify",
                "--data",
                str(tiny_place_set()),
                "--out",
                str(out),
                "--model",
                str(tiny_model()),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["per_category"]) == set(CATEGORIES)
    assert 0.0 <= summary["accuracy"] <= 1.0 and summary["places"] == 16
    assert len((out / "predictions.jsonl").read_text().splitlines()) == 16


def test_shipped_model_names_most_places_of_a_fresh_set(tmp_path: Path) -> None:
    """A set from seeds and buildings the shipped model never saw (its members were trained
    on seed 1, its pooled head on seeds 31 and 32)."""
    data = tmp_path / "fresh"
    assert (
        main(
            [
                "dataset",
                "build",
                "--out",
                str(data),
                "--per-category",
                "2",
                "--seed",
                "7",
                "--buildings",
                "2",
                "--floorplans",
                "none",
            ]
        )
        == 0
    )
    out = tmp_path / "cls"
    assert main(["classify", "--data", str(data), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == str(shipped_model_path())
    assert summary["accuracy"] >= 0.75  # chance is 1/8; the full figure is in bench/README.md


def test_wrong_arrays_are_refused_by_the_classifier() -> None:
    clf = PlaceClassifier(tiny_model())
    good = np.full((120, 160, 3), 90, np.uint8)
    with pytest.raises(ClassifierError, match="dtype float32"):
        clf.classify(views=[good.astype(np.float32)] * 8)
    with pytest.raises(ClassifierError, match="shape"):
        clf.classify(views=[good[..., 0]] * 8)
    with pytest.raises(ClassifierError, match="shape"):
        clf.classify(views=[np.dstack([good, good[..., :1]])] * 8)
    with pytest.raises(ClassifierError, match="classifies views"):
        clf.classify(panorama=good)


def _other_classes(model: Path, out: Path) -> Path:
    from safetensors import safe_open

    with safe_open(str(model), framework="pt") as handle:
        meta = dict(handle.metadata())
    meta["classes"] = json.dumps(list(CATEGORIES[:7]) + ["kitchen"])
    save_file(load_file(str(model)), str(out), metadata=meta)
    return out


@pytest.mark.parametrize(
    "problem",
    [
        "all black",
        "missing view",
        "tiny image",
        "missing model",
        "corrupt model",
        "classes",
        "missing data file",
        "threads",
        "plot format",
        "black view in a data set",
    ],
)
def test_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str
) -> None:
    place = tmp_path / "place"
    shutil.copytree(_place(), place)
    model = str(tiny_model())
    target = [str(place)]
    if problem == "all black":
        cv2.imwrite(str(place / "view_4.png"), np.zeros((120, 160, 3), np.uint8))
        expected = "view 4 is all black"
    elif problem == "missing view":
        (place / "view_3.png").unlink()
        expected = "lacks view_3.png"
    elif problem == "tiny image":
        cv2.imwrite(str(tmp_path / "t.png"), np.full((4, 4, 3), 99, np.uint8))
        target, expected = [str(tmp_path / "t.png")], "only 4x4 px"
    elif problem == "missing model":
        model, expected = str(tmp_path / "none.safetensors"), "does not exist"
    elif problem == "corrupt model":
        (tmp_path / "bad.safetensors").write_bytes(b"\x00garbage" * 10)
        model, expected = str(tmp_path / "bad.safetensors"), "not a readable safetensors"
    elif problem == "classes":
        model = str(_other_classes(tiny_model(), tmp_path / "other.safetensors"))
        expected = "kitchen"
    elif problem == "black view in a data set":
        data = tmp_path / "data"
        shutil.copytree(tiny_place_set(), data, ignore=shutil.ignore_patterns("cache"))
        cv2.imwrite(str(data / "places" / "office_0001" / "view_2.png"), np.zeros((8, 8, 3)))
        target = ["--data", str(data), "--out", str(tmp_path / "o")]
        expected = "office_0001/view_2.png is all black"
    elif problem == "threads":
        target, expected = [str(place), "--threads", "100000"], "--threads 100000 must be 1..256"
    elif problem == "plot format":
        target, expected = [str(place), "--plot", str(tmp_path / "p.txt")], "must end in .png"
    else:
        data = tmp_path / "data"
        shutil.copytree(tiny_place_set(), data, ignore=shutil.ignore_patterns("cache"))
        (data / "places" / "water_room_0001" / "scan.npz").unlink()
        target, expected = ["--data", str(data), "--out", str(tmp_path / "o")], "missing file"
    rc = main(["classify", *target, "--model", model])
    # progress bars (`classify: 40%|…`) may come first: the error is then the one other line
    err = [e for e in capsys.readouterr().err.strip().splitlines() if not PROGRESS.match(e)]
    assert rc != 0
    assert len(err) == 1 and err[0].startswith("semantic-explorer: error:") and expected in err[0]
