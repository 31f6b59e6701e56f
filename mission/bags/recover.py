"""Rebuild a rosbag2 folder whose recording was cut (SIGKILL, a crash, power lost) from its .mcap.

A recorder that stops without closing its bag leaves .mcap files without their summary and
footer, and no metadata.yaml, so rosbag2 readers (and `replay`) refuse the folder. The records
before the cut are whole: `recover_bag` reads each .mcap in file order up to its first record
that is cut or damaged (a chunk whose CRC does not match, where the recorder wrote one), goes
on with the next .mcap of a split bag, and writes every whole message, its bytes as they were,
into a new bag, closed, with its metadata (each type's definition from the Humble typestore).
What could not be kept is said, never dropped in silence: the bytes after a cut (with this
project's recorder, the chunk being filled, up to 1 MiB and one message, and on a power loss
whatever the disk had not yet been given), and the topics of a type the typestore lacks.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Connection
from rosbags.rosbag2 import ReaderError, StoragePlugin, Writer, WriterError
from rosbags.rosbag2.metadata import parse_qos

from mission.backends.ros2 import conversions as conv
from mission.bags.errors import BagError
from mission.bags.writer import BAG_VERSION


@dataclass
class RecoveredBag:
    """What `recover_bag` kept and what it could not."""

    messages: Counter[str] = field(default_factory=Counter)
    """Messages written to the new bag, per topic."""
    unknown_types: dict[str, tuple[str, int]] = field(default_factory=dict)
    """Topic → (message type, messages left out) for types the typestore does not know."""
    files: list[tuple[str, int, int, str]] = field(default_factory=list)
    """Per .mcap read: (file name, bytes up to its last whole record, file size, why the
    reading stopped)."""
    no_qos: set[str] = field(default_factory=set)
    """Topics whose QoS profiles did not parse: recovered with none."""

    def lines(self) -> list[str]:
        """One line per file read and per topic left out."""
        out = [
            f"{name}: {used} of {size} bytes read ({why})" for name, used, size, why in self.files
        ]
        out += [
            f"{topic}: {n} messages of type {msgtype} left out (a type the typestore lacks)"
            for topic, (msgtype, n) in sorted(self.unknown_types.items())
        ]
        out += [f"{t}: its QoS profiles did not parse; kept without" for t in sorted(self.no_qos)]
        return out


def mcap_files(bag: Path) -> list[Path]:
    """The .mcap files of a bag folder in recording order (bag_0, bag_1, ..., bag_10)."""

    def order(p: Path) -> tuple[int, str]:
        number = re.search(r"_(\d+)\.mcap$", p.name)
        return (int(number.group(1)) if number else -1, p.name)

    return sorted(bag.glob("*.mcap"), key=order)


def recover_bag(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> RecoveredBag:
    """Write the whole messages of the bag folder `src` (its .mcap files, cut or not) into the
    new rosbag2 folder `dst`, in their order and with their log times, topics and QoS.

    Raises BagError when `src` has no .mcap, `dst` exists, or no whole message was found.
    """
    source, target = Path(src), Path(dst)
    files = mcap_files(source) if source.is_dir() else []
    if not files:
        raise BagError(f"{source}: no .mcap file in this folder to recover")
    if target.exists():
        raise BagError(f"{target}: the recovered bag's folder must not exist yet")
    if not target.parent.is_dir():
        raise BagError(f"{target.parent}: parent folder of the recovered bag does not exist")
    result = RecoveredBag()
    typestore = conv.typestore_for()
    writer = Writer(target, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    try:
        writer.open()
    except (WriterError, OSError) as err:
        raise BagError(f"{target}: cannot create the bag ({err})") from err
    connections: dict[tuple[str, str], Connection] = {}
    try:
        for path in files:
            _copy_whole_records(path, writer, connections, typestore, result)
        writer.close()
    except BaseException as err:  # disk full, a writer error, Ctrl-C: no half bag left behind
        with contextlib.suppress(Exception):
            writer.close()
        shutil.rmtree(target, ignore_errors=True)
        if isinstance(err, (WriterError, OSError)):
            raise BagError(f"{target}: cannot write the recovered bag ({err})") from err
        raise
    if not result.messages:
        shutil.rmtree(target)  # the empty bag just made, nothing of the source's
        raise BagError(f"{source}: no whole message of a known type to recover")
    return result


def _copy_whole_records(
    path: Path,
    writer: Writer,
    connections: dict[tuple[str, str], Connection],
    typestore: conv.Typestore,
    result: RecoveredBag,
) -> None:
    """Write the messages of the .mcap `path` up to its first cut or damaged record, and note
    in `result.files` how far it was read and why it stopped."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    size = path.stat().st_size
    with path.open("rb") as f:
        records = StreamReader(f, validate_crcs=True, record_size_limit=2**31).records
        why, used = "its end", 0
        while True:
            try:
                record = next(records)
            except StopIteration:
                used = f.tell()
                break
            except Exception as err:  # noqa: BLE001 - any record that does not read is damage
                why = (
                    "it ends without its summary and footer: the bag was not closed"
                    if isinstance(err, EndOfFile) and used == size
                    else f"a cut or damaged record: {type(err).__name__} {err}".strip()
                )
                break
            used = f.tell()  # the end of the record (or of its chunk) just read
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    why = f"a damaged record: a message of channel {record.channel_id}, undeclared"
                    break
                _write(record, channel, schemas, connections, writer, typestore, result)
    result.files.append((path.name, used, size, why))


def _write(
    message: Message,
    channel: Channel,
    schemas: dict[int, Schema],
    connections: dict[tuple[str, str], Connection],
    writer: Writer,
    typestore: conv.Typestore,
    result: RecoveredBag,
) -> None:
    """Store one message of `channel` in the new bag, adding its connection the first time."""
    schema = schemas.get(channel.schema_id)
    msgtype = schema.name if schema is not None else ""
    key = (channel.topic, msgtype)
    connection = connections.get(key)
    if connection is None:
        if msgtype not in typestore.fielddefs:
            _, n = result.unknown_types.get(channel.topic, (msgtype, 0))
            result.unknown_types[channel.topic] = (msgtype or "(no schema)", n + 1)
            return
        try:
            qos = parse_qos(channel.metadata.get("offered_qos_profiles", ""))
        except ReaderError:
            qos = []
            result.no_qos.add(channel.topic)
        connection = writer.add_connection(
            channel.topic,
            msgtype,
            typestore=typestore,
            serialization_format=channel.message_encoding,
            offered_qos_profiles=qos,
        )
        connections[key] = connection
    writer.write(connection, message.log_time, message.data)
    result.messages[channel.topic] += 1
