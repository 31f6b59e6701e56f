"""YAML numbers with an exponent and no dot are numbers, as a roboticist writes them."""

from __future__ import annotations

import math

import pytest
import yaml

from perception.yaml_io import safe_load


def test_exponents_without_a_dot_are_floats_and_the_rest_is_plain_yaml() -> None:
    doc = safe_load("a: 1e-3\nb: 5E4\nc: [-2e3, +1e0]\nd: 0.5\ne: 3\nf: 1e\ng: '1e-3'\nh: .nan\n")
    assert doc["a"] == 0.001 and doc["b"] == 50000.0 and doc["c"] == [-2000.0, 1.0]
    assert doc["d"] == 0.5 and isinstance(doc["e"], int) and doc["e"] == 3
    assert doc["f"] == "1e" and doc["g"] == "1e-3"  # not a number, and a quoted string
    assert math.isnan(doc["h"])


def test_a_key_given_twice_is_refused_with_its_line() -> None:
    with pytest.raises(yaml.YAMLError, match="key 'seed' is given twice") as err:
        safe_load("mission:\n  seed: 1\n  seed: 2\n")
    assert "line 3" in str(err.value)
    assert safe_load("a: {x: 1}\nb: {x: 2}\n") == {"a": {"x": 1}, "b": {"x": 2}}  # other maps
