"""YAML numbers with an exponent and no dot are numbers, as a roboticist writes them."""

from __future__ import annotations

import math

from perception.yaml_io import safe_load


def test_exponents_without_a_dot_are_floats_and_the_rest_is_plain_yaml() -> None:
    doc = safe_load("a: 1e-3\nb: 5E4\nc: [-2e3, +1e0]\nd: 0.5\ne: 3\nf: 1e\ng: '1e-3'\nh: .nan\n")
    assert doc["a"] == 0.001 and doc["b"] == 50000.0 and doc["c"] == [-2000.0, 1.0]
    assert doc["d"] == 0.5 and isinstance(doc["e"], int) and doc["e"] == 3
    assert doc["f"] == "1e" and doc["g"] == "1e-3"  # not a number, and a quoted string
    assert math.isnan(doc["h"])
