"""`evaluate`: the paper's protocol on a tiny set writes Table 1 and its companions."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from _place_set import tiny_place_set

from mission.cli import main
from perception.categories import CATEGORIES


def test_tiny_protocol_writes_the_tables(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "eval"
    methods = "cnn_views,cnn_views_pooled,svm,adaboost,colour_histogram"
    rc = main(
        [
            "evaluate",
            "--data",
            str(tiny_place_set()),
            "--repeats",
            "2",
            "--train-per-category",
            "1",
            "--out",
            str(out),
            "--methods",
            methods,
            "--augment",
            "0",
        ]
    )
    assert rc == 0
    assert "overall: cnn_views" in capsys.readouterr().out
    md = (out / "table1.md").read_text().splitlines()
    assert md[0] == (
        "| category | cnn_views | cnn_views_pooled | svm | adaboost | colour_histogram |"
    )
    assert len(md) == 2 + len(CATEGORIES) + 1 and md[-1].startswith("| overall |")
    rows = list(csv.reader((out / "table1.csv").open()))
    assert len(rows) == 1 + len(CATEGORIES) + 1
    results = json.loads((out / "results.json").read_text())
    assert set(results) == set(methods.split(","))
    for summary in results.values():
        assert summary["repeats"] == 2 and 0.0 <= summary["overall_mean"] <= 1.0
        assert sum(map(sum, summary["confusion"])) == 2 * 8  # 1 test place a category
    for name in methods.split(","):
        assert (out / f"confusion_{name}.png").stat().st_size > 5_000
    assert json.loads((out / "setup.json").read_text())["places"] == 16


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--train-per-category", "2"], "need more than --train-per-category 2"),
        (["--methods", "cnn_views,bogus"], "unknown ['bogus']"),
        (["--repeats", "0"], "--repeats 0 must be > 0"),
        (["--seed", "-1"], "--seed -1 must be >= 0"),
        (["--augment", "-1"], "--augment -1 must be >= 0"),
    ],
)
def test_bad_input_gives_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], expected: str
) -> None:
    rc = main(["evaluate", "--data", str(tiny_place_set()), "--out", str(tmp_path), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert err[-1].startswith("semantic-explorer: error:") and expected in err[-1]
