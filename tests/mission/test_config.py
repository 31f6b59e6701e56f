"""The mission's YAML config: every parameter round-trips, files override defaults, flags
override files, and each bad input is one line naming the file, the key and the value."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.app import SimMission
from mission.cli import EXIT_ERROR, build_parser, main
from mission.commands.run_cmd import effective_mission
from mission.config import (
    ConfigError,
    _apply,
    apply_overrides,
    config_to_yaml,
    load_config,
    mission_from_dict,
    write_config_atomic,
)
from mission.errors import UsageError
from motion.path_follower import FollowerParams
from trees.exploration import MISSION_EXPLORATION, TreeParams


def _leaves(value: Any, prefix: str = "") -> set[str]:
    """Dotted names of every plain field under a dataclass, walking nested ones."""
    out: set[str] = set()
    for f in dataclasses.fields(value):
        child = getattr(value, f.name)
        name = f"{prefix}{f.name}"
        out |= _leaves(child, name + ".") if dataclasses.is_dataclass(child) else {name}
    return out


def _doc_leaves(doc: dict[str, Any], prefix: str = "") -> set[str]:
    out: set[str] = set()
    for k, v in doc.items():
        out |= _doc_leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}"}
    return out


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "mission.yaml"
    path.write_text(text)
    return path


def test_the_defaults_round_trip_through_a_file(tmp_path: Path) -> None:
    path = _write(tmp_path, config_to_yaml(SimMission()))
    assert load_config(path) == SimMission()


def test_the_printed_config_names_every_parameter() -> None:
    doc = yaml.safe_load(config_to_yaml(SimMission()))
    expected = {f"mission.{n}" for n in _leaves(SimMission()) if not n.startswith("params.")}
    for name in _leaves(TreeParams()):
        section = name.split(".")[0]
        is_section = dataclasses.is_dataclass(getattr(TreeParams(), section))
        expected.add(name if is_section else f"tree.{name}")
    assert _doc_leaves(doc) == expected


_positive = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=30, deadline=None)
@given(
    linear=_positive,
    lookahead=_positive,
    seed=st.integers(min_value=0, max_value=2**31),
    band=st.tuples(_positive, _positive).filter(lambda b: b[0] < b[1]),
)
def test_any_valid_mission_round_trips(
    linear: float, lookahead: float, seed: int, band: tuple[float, float]
) -> None:
    params = dataclasses.replace(
        TreeParams(),
        follower=FollowerParams(max_linear_mps=linear, lookahead_m=lookahead),
        laser_band_m=band,
    )
    mission = SimMission(world="office:7", seed=seed, model=Path("m.safetensors"), params=params)
    assert mission_from_dict(yaml.safe_load(config_to_yaml(mission)), "x") == mission


def test_a_nested_value_takes_effect_and_keeps_its_siblings(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "mission: {seed: 4, max_sim_time_s: 60}\n"
        "exploration:\n  strategy: nearest\n  costmap:\n    robot_radius_m: 0.2\n"
        "tree: {laser_band_m: [0.1, 0.5]}\n",
    )
    mission = load_config(path)
    assert mission.seed == 4 and mission.max_sim_time_s == 60.0
    assert isinstance(mission.max_sim_time_s, float)
    exploration = mission.params.exploration
    assert exploration.strategy == "nearest" and exploration.costmap.robot_radius_m == 0.2
    # the siblings keep the mission's defaults, not the bare dataclass's
    assert exploration.costmap.inflation_margin_m == MISSION_EXPLORATION.costmap.inflation_margin_m
    assert exploration.costmap.wall_cost_scale == MISSION_EXPLORATION.costmap.wall_cost_scale
    assert mission.params.laser_band_m == (0.1, 0.5)
    assert mission.params.follower == TreeParams().follower


def test_an_empty_file_is_the_defaults(tmp_path: Path) -> None:
    assert load_config(_write(tmp_path, "# nothing\n")) == SimMission()


def test_flags_override_the_file_and_absent_flags_do_not(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "mission: {world: 'office:2', seed: 5, dt_s: 0.05}\nexploration: {strategy: nearest}\n",
    )
    parser = build_parser()
    args = parser.parse_args(["run", "--config", str(path), "--seed", "9", "--max-sim-time", "30"])
    mission = effective_mission(args)
    assert mission.seed == 9 and mission.max_sim_time_s == 30.0
    assert mission.world == "office:2" and mission.dt_s == 0.05
    assert mission.params.exploration.strategy == "nearest"
    args = parser.parse_args(["run", "--config", str(path), "--strategy", "explore_lite"])
    assert effective_mission(args).params.exploration.strategy == "explore_lite"
    assert effective_mission(args).seed == 5


def test_overrides_are_checked_like_the_file() -> None:
    mission = apply_overrides(SimMission(), {"follower.lookahead_m": 0.6}, "test")
    assert mission.params.follower.lookahead_m == 0.6
    with pytest.raises(ConfigError, match="follower.lookahead_m -1"):
        apply_overrides(SimMission(), {"follower.lookahead_m": -1}, "test")


def test_print_config_writes_the_effective_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "follower: {max_linear_mps: 0.25}\n")
    assert main(["run", "--config", str(path), "--dt", "0.2", "--print-config"]) == 0
    printed = capsys.readouterr().out
    mission = mission_from_dict(yaml.safe_load(printed), "stdout")
    assert mission.params.follower.max_linear_mps == 0.25 and mission.dt_s == 0.2
    assert not (tmp_path / "out").exists()


def test_the_config_is_written_atomically(tmp_path: Path) -> None:
    mission = SimMission(seed=3)
    write_config_atomic(tmp_path / "config.yaml", mission)
    assert load_config(tmp_path / "config.yaml") == mission
    assert [p.name for p in tmp_path.iterdir()] == ["config.yaml"]


@pytest.mark.parametrize(
    ("text", "key", "value"),
    [
        ("follower: {max_linear_mps: fast}\n", "follower.max_linear_mps", "'fast'"),
        ("mission: {seed: true}\n", "mission.seed", "True"),
        ("mission: {seed: 1.5}\n", "mission.seed", "1.5"),
        ("mission: {world: 3}\n", "mission.world", "3"),
        ("exploration: {costmap: {unknown_is_lethal: 1}}\n", "unknown_is_lethal", "1"),
        ("exploration: {costmap: {robot_radius: 1}}\n", "exploration.costmap.robot_radius", "1"),
        ("exploration: {costmap: {robot_radius_m: -1}}\n", "costmap.robot_radius_m", "-1"),
        ("exploration: {strategy: greedy}\n", "exploration.strategy", "'greedy'"),
        ("exploration: {costmap: 3}\n", "exploration.costmap", "3"),
        ("planner: {speed: 1}\n", "planner", "{'speed': 1}"),
        ("mission: {params: {}}\n", "mission.params", "{}"),
        ("tree: {follower: {}}\n", "tree.follower", "{}"),
        ("tree: {laser_band_m: [0.5]}\n", "tree.laser_band_m", "[0.5]"),
        ("tree: {laser_band_m: [0.5, 0.1]}\n", "tree.laser_band_m", "[0.5, 0.1]"),
        ("tree: {stitch_mode: fast}\n", "tree.stitch_mode", "'fast'"),
        ("tree: {resolution_m: 0.0001}\n", "tree.resolution_m", "0.0001"),
        ("mission: {dt_s: 1000}\n", "mission.dt_s", "1000"),
        ("exploration: {frontiers: {sensor_range_m: 0}}\n", "sensor_range_m", "0"),
        ("exploration: {costmap: {robot_radius_m: 50}}\n", "costmap.robot_radius_m", "50"),
        ("mission: {max_sim_time_s: .nan}\n", "mission.max_sim_time_s", "nan"),
        ("mission: {dt_s: 0}\n", "mission.dt_s", "0"),
        ("stuck: {window_s: -2}\n", "stuck.window_s", "-2"),
        ("occupancy: {occupied_thresh: 0.3}\n", "occupancy.occupied_thresh", "0.3"),
        ("rotation: {gain_per_s: 0}\n", "rotation.gain_per_s", "0"),
        ("recovery: {max_in_place: 0}\n", "recovery.max_in_place", "0"),
        ("recovery: {max_in_place: 2.5}\n", "recovery.max_in_place", "2.5"),
        # two sections that must agree: the trail the planner opens and what the follower drives
        (
            "exploration: {costmap: {trail_clearance_m: 0.15}}\n",
            "exploration.costmap.trail_clearance_m",
            "0.15",
        ),
        ("safety: {contact_m: 0.22}\n", "safety.contact_m", "0.22"),
        ("semantic_map: {door_max_width_m: 0}\n", "semantic_map.door_max_width_m", "0"),
        (
            "semantic_map: {rooms: {min_room_area_m2: 500}}\n",
            "semantic_map.rooms.min_room_area_m2",
            "500",
        ),
        ("semantic_map: {fronts: {passage_m: -1}}\n", "semantic_map.fronts.passage_m", "-1"),
    ],
)
def test_a_bad_entry_is_one_line_naming_file_key_and_value(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, key: str, value: str
) -> None:
    path = _write(tmp_path, text)
    assert main(["run", "--config", str(path), "--out", str(tmp_path / "o")]) == EXIT_ERROR
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and key in lines[0] and value in lines[0], lines[0]
    assert "Params(" not in lines[0]  # a section is named, never printed whole
    assert not (tmp_path / "o").exists()


def test_an_unknown_mission_key_lists_the_keys_that_mission_takes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "mission: {bogus: 1}\n")
    assert main(["run", "--config", str(path), "--print-config"]) == EXIT_ERROR
    hint = capsys.readouterr().err.split("mission has ")[1]
    assert "world" in hint and "seed" in hint and "params" not in hint  # params is refused


@dataclasses.dataclass(frozen=True)
class _Band:
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self) -> None:
        if not self.low < self.high:
            raise ValueError(f"low {self.low} must be < high {self.high}")


def test_values_that_only_make_sense_together_are_taken_together() -> None:
    # alone, either end would empty the range [low, high]
    assert _apply(_Band(), {"low": 2.0, "high": 3.0}, "f.yaml", "band") == _Band(2.0, 3.0)
    assert _apply(_Band(), {"high": 3.0, "low": 2.0}, "f.yaml", "band") == _Band(2.0, 3.0)
    with pytest.raises(ConfigError, match=r"band.low 2.0: low 2.0 must be < high 1.0"):
        _apply(_Band(), {"low": 2.0}, "f.yaml", "band")


def test_values_fine_alone_but_refused_together_name_both() -> None:
    assert _apply(_Band(), {"low": 0.5}, "f.yaml", "band") == _Band(low=0.5)
    with pytest.raises(ConfigError) as info:
        _apply(_Band(), {"low": 0.5, "high": 0.4}, "f.yaml", "band")
    message = str(info.value)
    assert message.startswith("f.yaml: ") and "band.low=0.5" in message
    assert "band.high=0.4" in message and "must be < high" in message


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("mission: [1,\n", "not valid YAML at line"), ("- 1\n- 2\n", "expected a mapping")],
)
def test_a_broken_file_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragment: str
) -> None:
    path = _write(tmp_path, text)
    assert main(["run", "--config", str(path)]) == EXIT_ERROR
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and str(path) in lines[0] and fragment in lines[0], lines


def test_a_missing_file_is_a_usage_error(tmp_path: Path) -> None:
    missing = tmp_path / "absent.yaml"
    with pytest.raises(UsageError, match="absent.yaml"):
        load_config(missing)
