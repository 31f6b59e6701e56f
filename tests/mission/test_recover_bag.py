"""A bag whose recording was cut (no metadata.yaml, no MCAP footer) is rebuilt from its whole
records: the messages before the cut, in order and byte for byte, and what was lost is said."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from mission.bags import BagError, BagWriter
from mission.bags.recover import recover_bag
from mission.cli import main
from perception.sensors import CameraIntrinsics, CameraMount, RgbdFrame

Messages = list[tuple[str, int, bytes]]


def _messages(bag: Path) -> Messages:
    """(topic, log time [ns], CDR bytes) of every message of a closed bag, in bag order."""
    with Reader(bag) as reader:
        return [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]


@pytest.fixture(scope="module")
def closed_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A closed bag of 20 RGB-D frames (about 1.9 MB: two chunks of about 1 MiB)."""
    bag = tmp_path_factory.mktemp("closed") / "bag"
    rng = np.random.default_rng(0)
    intr = CameraIntrinsics.from_fov(160, 120, 58.0)
    with BagWriter(bag) as writer:
        for i in range(20):
            rgb = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
            depth = rng.uniform(0.5, 4.0, (120, 160)).astype(np.float32)
            writer.write_frame(RgbdFrame(rgb, depth, intr, CameraMount(), 0.1 * i))
    return bag


def _chunk_ends(mcap: Path) -> list[int]:
    """File offsets [bytes] where each chunk record ends."""
    ends = []
    with mcap.open("rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                ends.append(f.tell())
    return ends


def _cut(closed: Path, to: Path, size: int, tail: bytes = b"") -> Path:
    """A copy of `closed` as a killed recorder leaves it: the .mcap cut to `size` bytes (plus
    `tail`), no metadata.yaml."""
    to.mkdir()
    mcap = next(closed.glob("*.mcap"))
    (to / mcap.name).write_bytes(mcap.read_bytes()[:size] + tail)
    return to


def test_a_bag_cut_in_a_chunk_keeps_the_messages_of_the_chunks_before(
    closed_bag: Path, tmp_path: Path
) -> None:
    everything = _messages(closed_bag)
    ends = _chunk_ends(next(closed_bag.glob("*.mcap")))
    assert len(ends) == 2
    cut = _cut(closed_bag, tmp_path / "cut", ends[0] + 5000)  # in the second chunk
    result = recover_bag(cut, tmp_path / "new")
    kept = _messages(tmp_path / "new")
    assert 0 < len(kept) < len(everything) and kept == everything[: len(kept)]
    assert sum(result.messages.values()) == len(kept)
    ((name, used, size, why),) = result.files
    assert used < size == ends[0] + 5000 and "cut or damaged" in why
    assert any(f"{used} of {size} bytes" in line for line in result.lines())


def test_a_bag_without_its_summary_keeps_every_message(closed_bag: Path, tmp_path: Path) -> None:
    everything = _messages(closed_bag)
    mcap = next(closed_bag.glob("*.mcap"))
    with mcap.open("rb") as f:  # the data section ends after the last chunk's message indexes
        records = StreamReader(f, emit_chunks=True).records
        data_end = max(f.tell() for r in records if type(r).__name__ in ("Chunk", "MessageIndex"))
    cut = _cut(closed_bag, tmp_path / "cut", data_end)
    result = recover_bag(cut, tmp_path / "new")
    assert _messages(tmp_path / "new") == everything
    assert "not closed" in result.files[0][3]


def test_garbage_after_the_cut_is_not_read_as_messages(closed_bag: Path, tmp_path: Path) -> None:
    ends = _chunk_ends(next(closed_bag.glob("*.mcap")))
    garbage = np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    clean = recover_bag(_cut(closed_bag, tmp_path / "a", ends[1]), tmp_path / "a_new")
    dirty = recover_bag(_cut(closed_bag, tmp_path / "b", ends[1], garbage), tmp_path / "b_new")
    assert _messages(tmp_path / "b_new") == _messages(tmp_path / "a_new")
    assert dirty.messages == clean.messages and "cut or damaged" in dirty.files[0][3]


def test_a_topic_of_an_unknown_type_is_left_out_by_name(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        from mission.backends.ros2 import conversions as conv

        ts = conv.typestore_for()
        known = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
        odd = writer.add_connection(
            "/thing", "my_msgs/msg/Thing", msgdef="int32 x", rihs01="RIHS01_" + "0" * 64
        )
        msg = ts.types["std_msgs/msg/String"](data="hello")
        writer.write(known, 1, conv.to_cdr(msg, "std_msgs/msg/String"))
        writer.write(odd, 2, b"\x00\x01\x00\x00\x07\x00\x00\x00")
    (bag / "metadata.yaml").unlink()
    result = recover_bag(bag, tmp_path / "new")
    assert result.messages == {"/chatter": 1}
    assert result.unknown_types == {"/thing": ("my_msgs/msg/Thing", 1)}
    assert any("/thing: 1 messages of type my_msgs/msg/Thing left out" in x for x in result.lines())


def test_refusals_name_the_folder_and_leave_nothing_behind(
    closed_bag: Path, tmp_path: Path
) -> None:
    with pytest.raises(BagError, match="no .mcap file"):
        recover_bag(tmp_path, tmp_path / "new")
    with pytest.raises(BagError, match="must not exist"):
        recover_bag(closed_bag, tmp_path)
    ends = _chunk_ends(next(closed_bag.glob("*.mcap")))
    cut = _cut(closed_bag, tmp_path / "cut", ends[0] - 10)  # not one whole chunk
    with pytest.raises(BagError, match="no whole message"):
        recover_bag(cut, tmp_path / "new")
    assert not (tmp_path / "new").exists()


def test_replay_points_at_recover_bag_and_the_recovered_bag_reads(
    closed_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ends = _chunk_ends(next(closed_bag.glob("*.mcap")))
    cut = _cut(closed_bag, tmp_path / "cut", ends[1] + 99)
    assert main(["replay", str(cut), "--out", str(tmp_path / "replay")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "never closed" in err[0] and "recover-bag" in err[0]
    assert not (tmp_path / "replay").exists()
    assert main(["recover-bag", str(cut), "--out", str(tmp_path / "new")]) == 0
    out, err_text = capsys.readouterr()
    assert json.loads(out)["messages"] == len(_messages(tmp_path / "new")) > 0
    assert "bytes read" in err_text


def test_a_cut_mcap_beside_its_metadata_is_pointed_at_recover_bag(
    closed_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The .mcap cut (a copy of its first 3/4), metadata.yaml still there: the footer is gone."""
    cut = _cut(
        closed_bag, tmp_path / "cut", 3 * next(closed_bag.glob("*.mcap")).stat().st_size // 4
    )
    (cut / "metadata.yaml").write_bytes((closed_bag / "metadata.yaml").read_bytes())
    assert main(["replay", str(cut), "--out", str(tmp_path / "replay")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a readable rosbag2 folder" in err[0] and "recover-bag" in err[0]
    assert recover_bag(cut, tmp_path / "new").messages


def test_a_closed_bag_is_read_to_its_end(closed_bag: Path, tmp_path: Path) -> None:
    result = recover_bag(closed_bag, tmp_path / "new")
    ((_, used, size, why),) = result.files
    assert used == size and why == "its end"
    assert _messages(tmp_path / "new") == _messages(closed_bag)


def test_a_write_that_fails_part_way_leaves_no_bag(
    closed_bag: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Disk full at the 5th message: no half bag with a metadata.yaml that would replay."""
    real = Writer.write
    written = []

    def failing(self: Writer, connection: object, timestamp: int, data: bytes) -> None:
        written.append(timestamp)
        if len(written) == 5:
            raise OSError(28, "No space left on device")
        real(self, connection, timestamp, data)  # type: ignore[arg-type]

    monkeypatch.setattr(Writer, "write", failing)
    with pytest.raises(BagError, match="cannot write the recovered bag.*No space left"):
        recover_bag(closed_bag, tmp_path / "new")
    assert not (tmp_path / "new").exists()
