"""The mission's YAML config: every parameter of a `SimMission`, read and validated by walking
its dataclasses, so a new parameter in any of them is configurable with no change here.

Layout: `mission:` holds `SimMission`'s own values (world, seed, dt_s, ...); each dataclass
field of `TreeParams` is a section of its own (`exploration:`, `follower:`, ...) nested as its
dataclasses are; `TreeParams`' plain values sit under `tree:`. Every key is optional.
"""

from __future__ import annotations

import dataclasses
import math
import os
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import yaml

from mapping.frontiers import STRATEGIES
from mapping.occupancy import MISSION_RESOLUTION_M
from mission.app import SimMission
from mission.errors import UsageError
from perception.yaml_io import Dumper, safe_load

MISSION_SECTION = "mission"
TREE_SECTION = "tree"


class ConfigError(UsageError):
    """A config file (or a flag over it) is unreadable or holds a wrong key or value."""


def _positive(v: Any) -> bool:
    return bool(v > 0)


def _non_negative(v: Any) -> bool:
    return bool(v >= 0)


# Checks of values whose dataclass has no __post_init__ to refuse them (or that are only
# refused deep inside a run); the dataclasses' own checks run on top of these.
_CHECKS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "mission.seed": (_non_negative, "must be ≥ 0"),
    "mission.dt_s": (lambda v: 0 < v <= 1.0, "must be in (0, 1] s: the robot senses once a tick"),
    "mission.max_sim_time_s": (_positive, "must be > 0"),
    "mission.coverage_every_s": (_positive, "must be > 0"),
    "mission.runtime": (lambda v: v in ("onnx", "torch"), "must be 'onnx' or 'torch'"),
    "exploration.strategy": (lambda v: v in STRATEGIES, f"must be one of {STRATEGIES}"),
    "exploration.visited_radius_m": (_non_negative, "must be ≥ 0"),
    "exploration.hysteresis.margin": (_non_negative, "must be ≥ 0"),
    "exploration.hysteresis.match_radius_m": (_non_negative, "must be ≥ 0"),
    "rotation.max_angular_radps": (_positive, "must be > 0"),
    "rotation.min_angular_radps": (_positive, "must be > 0"),
    "rotation.gain_per_s": (_positive, "must be > 0"),
    "rotation.tolerance_rad": (_positive, "must be > 0"),
    "recovery.back_up_m": (_non_negative, "must be ≥ 0"),
    "recovery.spin_rad": (_non_negative, "must be ≥ 0"),
    "recovery.wait_s": (_non_negative, "must be ≥ 0"),
    "recovery.max_in_place": (_positive, "must be > 0"),
    "recovery.in_place_m": (_non_negative, "must be ≥ 0"),
    "tree.resolution_m": (
        lambda v: MISSION_RESOLUTION_M[0] <= v <= MISSION_RESOLUTION_M[1],
        f"must be in {MISSION_RESOLUTION_M[0]}..{MISSION_RESOLUTION_M[1]} m",
    ),
    "tree.floor_near_m": (_positive, "must be > 0"),
    "tree.laser_band_m": (lambda v: 0 <= v[0] < v[1], "must be [low, high] with 0 ≤ low < high"),
    "tree.settle_s": (_non_negative, "must be ≥ 0"),
    "tree.reselect_after_s": (_non_negative, "must be ≥ 0"),
    "tree.stitch_mode": (lambda v: v in ("orb", "known"), "must be 'orb' or 'known'"),
}


def _sections(mission: SimMission) -> dict[str, Any]:
    """Section name → the dataclass instance it configures, with the keys it excludes."""
    out: dict[str, Any] = {MISSION_SECTION: mission, TREE_SECTION: mission.params}
    for f in dataclasses.fields(mission.params):
        value = getattr(mission.params, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = value
    return out


def _plain_fields(instance: Any) -> list[str]:
    """Names of the fields of `instance` that are values, not nested dataclasses."""
    return [
        f.name
        for f in dataclasses.fields(instance)
        if not dataclasses.is_dataclass(getattr(instance, f.name))
    ]


def _to_plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, tuple):
        return [_to_plain(v) for v in value]
    return value


def mission_to_dict(mission: SimMission) -> dict[str, Any]:
    """The config document of `mission`: every section and every key, with its value."""
    doc: dict[str, Any] = {}
    for section, instance in _sections(mission).items():
        if instance is mission.params:
            doc[section] = {k: _to_plain(getattr(instance, k)) for k in _plain_fields(instance)}
        elif instance is mission:
            doc[section] = {
                f.name: _to_plain(getattr(mission, f.name))
                for f in dataclasses.fields(mission)
                if f.name != "params"
            }
        else:
            doc[section] = _to_plain(instance)
    return doc


class _Dumper(Dumper):
    """Sections as blocks, lists (pairs like a band [low, high]) on one line."""


_Dumper.add_representer(
    list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True)
)


CONFIG_HEADER = (
    "# semantic-explorer mission config: every key is optional; a missing key keeps its\n"
    "# default. Units are in the names (_m metres, _s seconds, _rad radians, _mps m/s).\n"
)
"""How every config that `config_to_yaml` writes begins (it marks a run's folder)."""


def config_to_yaml(mission: SimMission) -> str:
    """Every parameter of `mission` as a YAML config that `load_config` reads back equal."""
    return CONFIG_HEADER + yaml.dump(
        mission_to_dict(mission), Dumper=_Dumper, sort_keys=False, allow_unicode=True
    )


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _fail(source: str, key: str, value: Any, reason: str) -> ConfigError:
    return ConfigError(f"{source}: {key} {value!r}: {reason}")


def _convert(value: Any, hint: Any, source: str, key: str) -> Any:
    """`value` (as YAML gives it) checked against the field type `hint`, converted to it."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in (o for o in options if o is not type(None)):
            try:
                return _convert(value, option, source, key)
            except ConfigError as err:
                errors.append(err)
        raise errors[0] if len(errors) == 1 else _fail(source, key, value, f"expected {hint}")
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple) or len(value) != len(args):
            raise _fail(source, key, value, f"expected a list of {len(args)} values")
        return tuple(_convert(v, a, source, key) for v, a in zip(value, args, strict=True))
    if hint is bool:
        if not isinstance(value, bool):
            raise _fail(source, key, value, "expected true or false")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(source, key, value, "expected an integer")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(source, key, value, "expected a number")
        if not math.isfinite(value):
            raise _fail(source, key, value, "expected a finite number")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise _fail(source, key, value, "expected a string")
        return value
    if hint is Path:
        if not isinstance(value, str) or not value:
            raise _fail(source, key, value, "expected a path")
        return Path(value)
    raise _fail(source, key, value, f"cannot read a value of type {hint}")


def _apply(instance: Any, values: Any, source: str, prefix: str) -> Any:
    """`instance` (a frozen dataclass) with `values` (a mapping from the YAML) over it; nested
    dataclasses recurse. Every key is checked, then all values together; when they are refused
    together, a value refused alone is named alone (values that only make sense together, such
    as a new range, pass)."""
    if not isinstance(values, Mapping):
        raise _fail(source, prefix, values, "expected a mapping of keys to values")
    hints = typing.get_type_hints(type(instance))
    names = [f.name for f in dataclasses.fields(instance)]
    if isinstance(instance, SimMission):  # its params are the tree's sections, not a key
        names.remove("params")
    changes: dict[str, Any] = {}
    for name, value in values.items():
        key = _join(prefix, name)
        if name not in names:
            raise _fail(source, key, value, f"unknown key; {prefix} has {', '.join(names)}")
        current = getattr(instance, name)
        if dataclasses.is_dataclass(current):
            changes[name] = _apply(current, value, source, key)
            continue
        converted = _convert(value, hints[name], source, key)
        check = _CHECKS.get(key)
        if check is not None and not check[0](converted):
            raise _fail(source, key, value, check[1])
        changes[name] = converted
    try:
        return dataclasses.replace(instance, **changes)
    except Exception as err:
        for name, converted in changes.items():
            if dataclasses.is_dataclass(converted):
                continue
            try:
                dataclasses.replace(instance, **{name: converted})
            except Exception as alone:  # the dataclass's own __post_init__ refuses it
                key, value = _join(prefix, name), values[name]
                raise _fail(source, key, value, str(alone).splitlines()[0]) from alone
        # values fine alone, refused together (e.g. two thresholds)
        given = ", ".join(
            _join(prefix, k) if dataclasses.is_dataclass(v) else f"{_join(prefix, k)}={v!r}"
            for k, v in changes.items()
        )
        raise ConfigError(f"{source}: {given}: {str(err).splitlines()[0]}") from err


def mission_from_dict(document: Any, source: str, base: SimMission | None = None) -> SimMission:
    """`base` (default: `SimMission()`) with a parsed config `document` over it; `source` names
    the file (or flag) in errors. Raises ConfigError on an unknown section or key, a value of
    the wrong type, or one its dataclass refuses."""
    mission = base or SimMission()
    if document is None:
        return mission
    if not isinstance(document, Mapping):
        raise ConfigError(f"{source}: expected a mapping of sections, got {document!r}")
    sections = _sections(mission)
    for section, values in document.items():
        if section not in sections:
            raise _fail(
                source, str(section), values, f"unknown section; expected {', '.join(sections)}"
            )
        if section == MISSION_SECTION:
            mission = _apply(mission, values, source, section)
        elif section == TREE_SECTION:
            if isinstance(values, Mapping):
                nested = [k for k in values if k not in _plain_fields(mission.params)]
                if nested:
                    key = f"{section}.{nested[0]}"
                    raise _fail(source, key, values[nested[0]], "is a section of its own")
            params = _apply(mission.params, values, source, section)
            mission = dataclasses.replace(mission, params=params)
        else:
            params = _apply(mission.params, {section: values}, source, "")
            mission = dataclasses.replace(mission, params=params)
    return mission


def load_config(path: str | Path, base: SimMission | None = None) -> SimMission:
    """The mission a YAML config file describes, over `base`; raises ConfigError naming the
    file for a missing or broken file and the file, key and value for a bad entry."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(f"config file {str(path)!r} does not exist") from err
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {err}") from err
    try:
        document = safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ConfigError(f"{path}: not valid YAML{where}: {problem}") from err
    return mission_from_dict(document, str(path), base)


def apply_overrides(mission: SimMission, overrides: Mapping[str, Any], source: str) -> SimMission:
    """`mission` with dotted keys set (`{"mission.seed": 3, "exploration.strategy": "nearest"}`),
    checked exactly as a config file's entries are."""
    document: dict[str, Any] = {}
    for dotted, value in overrides.items():
        *parents, leaf = dotted.split(".")
        node = document
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return mission_from_dict(document, source, mission)


def write_config_atomic(path: Path, mission: SimMission) -> None:
    """Write `mission`'s config to `path` via a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(config_to_yaml(mission), encoding="utf-8")
    os.replace(tmp, path)
