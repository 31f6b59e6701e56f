"""YAML read as a roboticist writes it: `1e-3` and `5E4` are numbers, as in JSON (PyYAML
follows YAML 1.1, which reads an exponent without a dot as a string)."""

from __future__ import annotations

import re
from typing import Any

import yaml


class _Loader(yaml.SafeLoader):
    """yaml.SafeLoader with YAML 1.2's floats."""


class Dumper(yaml.SafeDumper):
    """yaml.SafeDumper that quotes the strings `safe_load` would read as numbers ("1e3")."""


for _cls in (_Loader, Dumper):
    _cls.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )


def safe_load(text: str) -> Any:
    """`yaml.safe_load(text)`, with numbers such as 1e-3 read as floats."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
