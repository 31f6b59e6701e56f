"""`run --record` writes a rosbag2 mission that `replay` turns back into the same grid, cell
for cell, and the same place labels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mission.backends.ros2 import conversions as conv
from mission.bags import BagTopics, bag_topics, read_bag
from mission.cli import main
from mission.recording import encode_clearing
from mission.replay import replay_bag
from perception.sensors import CameraMount, LaserScan


def test_clearing_is_coded_by_rep_117() -> None:
    scan = LaserScan(-0.5, 0.5, 0.5, 0.1, 4.0, np.array([1.0, np.inf, np.inf], np.float32), 1.0)
    coded = encode_clearing(scan, np.array([4.0, 4.0, 0.0]))
    assert coded[0] == np.float32(1.0) and np.isposinf(coded[1]) and np.isnan(coded[2])
    assert np.isposinf(encode_clearing(scan, None)[1:]).all()


def test_a_partial_clearing_cannot_be_coded() -> None:
    scan = LaserScan(-0.5, 0.5, 1.0, 0.1, 4.0, np.array([np.inf, 2.0], np.float32), 1.0)
    with pytest.raises(Exception, match="2.5 m is between 0 and range_max"):
        encode_clearing(scan, np.array([2.5, 0.0]))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rec") / "run"
    assert main(["run", "--world", "office:3", "--max-sim-time", "40", "--out", str(out),
                 "--record"]) == 0  # fmt: skip
    return out


def test_the_bag_holds_the_mission_streams(recorded: Path) -> None:
    topics = bag_topics(recorded / "bag")
    t = BagTopics()
    for name in (t.tf, t.odom, t.scan, t.color, t.depth, t.camera_info, t.map, t.semantic_map):
        assert name in topics, name
    assert topics[t.place] == conv.STRING
    places = len(list((recorded / "places").iterdir()))
    messages, problems = read_bag(recorded / "bag", [t.color, t.place])
    counts = {t.color: 0, t.place: 0}
    for m in messages:
        counts[m.topic] += 1
    assert not problems
    assert counts == {t.color: 8 * places, t.place: places}  # images only at captures
    # /tf_static once, latched, so Foxglove/RViz can place the scan and the camera images.
    assert topics[t.tf_static] == conv.TF_MESSAGE
    assert "durability: transient_local" in (recorded / "bag" / "metadata.yaml").read_text()
    statics, problems = read_bag(recorded / "bag", [t.tf_static])
    (static,) = list(statics)
    assert not problems
    pairs = {(tr.header.frame_id, tr.child_frame_id): tr.transform for tr in static.msg.transforms}
    assert set(pairs) == {("base_link", "base_scan"), ("base_link", "camera_color_optical_frame")}
    camera = pairs[("base_link", "camera_color_optical_frame")]
    assert camera.translation.z == pytest.approx(CameraMount().z_m, abs=0.2)  # camera ~0.5 m up
    optical_z = conv.rotation_from_quaternion(camera.rotation)[:, 2]
    assert optical_z[0] > 0.9  # the optical axis looks forward along base_link's x


def test_replay_rebuilds_the_grid_cell_for_cell_and_the_labels(
    recorded: Path, tmp_path: Path
) -> None:
    result = replay_bag(recorded / "bag", tmp_path / "replay")
    assert result.report["problems"] == {} and result.report["skipped_messages"] == 0
    # The live grid's final values, from the bag's last /map, against the replayed grid.
    messages, _ = read_bag(recorded / "bag", [BagTopics().map])
    geometry, values = list(messages)[-1].value
    assert result.grid is not None and result.grid.geometry == geometry
    assert np.array_equal(result.grid.to_ros(), values)
    # Exact log-odds when the last place was recorded (the live run's resume state).
    with np.load(recorded / "state.npz") as state:
        live_log_odds = state["log_odds"]
    assert result.place_log_odds is not None
    assert np.array_equal(result.place_log_odds, live_log_odds)

    def places(out: Path) -> list[dict[str, object]]:
        docs = [
            json.loads((p / "place.json").read_text()) for p in sorted((out / "places").iterdir())
        ]
        return [{k: d[k] for k in ("index", "pose", "label")} for d in docs]

    live, replayed = places(recorded), places(tmp_path / "replay")
    assert len(live) >= 1 and replayed == live
    assert result.report["labels"] == [p["label"] for p in live]
    for name in ("map.yaml", "map.pgm", "semantic_map.png", "semantic_map.json", "report.json"):
        assert (tmp_path / "replay" / name).is_file(), name
    assert (tmp_path / "replay" / "map.pgm").read_bytes() == (recorded / "map.pgm").read_bytes()


def test_a_place_event_that_reuses_an_index_never_overwrites_a_place(
    recorded: Path, tmp_path: Path
) -> None:
    from rosbags.rosbag2 import Reader, Writer

    ts = conv.typestore_for()
    copy = tmp_path / "bag"
    with Reader(recorded / "bag") as src, Writer(copy, version=9) as dst:
        out = {c.id: dst.add_connection(c.topic, c.msgtype, typestore=ts) for c in src.connections}
        for c, stamp, data in src.messages():
            if c.topic == BagTopics().place:  # indices 0, 0, 1, 2, …: the second says 0
                msg = ts.deserialize_cdr(data, c.msgtype)
                doc = json.loads(msg.data)
                doc["index"] = max(0, doc["index"] - 1)
                msg.data = json.dumps(doc)
                data = ts.serialize_cdr(msg, c.msgtype)
            dst.write(out[c.id], stamp, data)
    live = sorted(p.name for p in (recorded / "places").iterdir())
    assert len(live) >= 2
    report = replay_bag(copy, tmp_path / "replay").report
    assert sorted(p.name for p in (tmp_path / "replay" / "places").iterdir()) == live
    assert report["places"] == len(live) and report["problems"]["invalid"] == 1  # the one only
    assert any("index 0 was used before: written as 1" in line for line in report["problem_lines"])


def _record_until_place(out: Path, place: int, sig: int) -> tuple[int, str]:
    """Run `run --record` on office:3 into `out`, send `sig` once place `place` is on disk,
    and return the exit code and stderr."""
    import subprocess
    import sys
    import time

    cmd = [sys.executable, "-m", "mission.cli", "run", "--world", "office:3", "--out", str(out),
           "--max-sim-time", "600", "--record"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    folder = out / "places" / f"{place:03d}"
    deadline = time.monotonic() + 120
    while not folder.is_dir() and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()[1]  # it died before that place
        time.sleep(0.2)
    proc.send_signal(sig)
    assert folder.is_dir(), f"no place {place} within 120 s"
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    return proc.returncode, err


def test_a_recording_stopped_by_sigterm_keeps_its_places_and_a_readable_bag(
    tmp_path: Path,
) -> None:
    import signal

    out = tmp_path / "run"
    code, err = _record_until_place(out, 1, signal.SIGTERM)  # what kill, systemd, ros2 launch send
    log = (out / "mission.log").read_text()[-1500:] if (out / "mission.log").is_file() else ""
    assert code == 130 and "interrupted" in err, err[-1500:] + log
    assert (out / "bag" / "metadata.yaml").is_file()  # written when the bag was closed
    places = sorted(p.name for p in (out / "places").iterdir())
    report = replay_bag(out / "bag", tmp_path / "replay").report
    assert len(places) >= 2 and report["places"] >= len(places)


def test_a_recording_killed_by_sigkill_is_recovered_and_replays_its_places(
    tmp_path: Path,
) -> None:
    """SIGKILL (or power lost) leaves no metadata.yaml and no MCAP footer; `recover-bag`
    rebuilds the bag, and its replay names the places it holds as the mission did."""
    import signal

    from mission.bags.recover import recover_bag

    out = tmp_path / "run"
    code, _ = _record_until_place(out, 2, signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert not (out / "bag" / "metadata.yaml").exists()
    result = recover_bag(out / "bag", tmp_path / "recovered")
    assert result.messages["/semantic_explorer/place"] >= 1 and not result.unknown_types
    replayed = replay_bag(tmp_path / "recovered", tmp_path / "replay").report
    assert replayed["places"] >= 1
    for k in range(replayed["places"]):
        ran = json.loads((out / "places" / f"{k:03d}" / "place.json").read_text())
        again = json.loads((tmp_path / "replay" / "places" / f"{k:03d}" / "place.json").read_text())
        assert again["label"] == ran["label"]


def test_record_with_resume_is_refused(recorded: Path) -> None:
    assert main(["run", "--resume", str(recorded), "--record"]) == 1
