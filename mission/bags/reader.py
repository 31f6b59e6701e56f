"""Read a rosbag2 folder back as (topic, stamp, decoded message, our value), in bag order.

Bad input never stops the reading: a missing topic, an image in an unknown encoding, a
message older than its topic's last one, bytes that do not decode, a gap in a TF stream, a
bag cut short, each is counted in `BagProblems` with one line per problem, and the reading
goes on with the next message.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader, ReaderError

from mission.backends.ros2 import conversions as conv
from mission.backends.ros2.errors import ConversionError, EncodingError
from mission.bags.errors import BagError
from mission.bags.topics import BagTopics

MISSING_TOPIC = "missing_topic"
UNKNOWN_ENCODING = "unknown_encoding"
OUT_OF_ORDER = "out_of_order"
UNDECODABLE = "undecodable"
INVALID = "invalid"
TF_GAP = "tf_gap"
TRUNCATED = "truncated"
NO_POSE = "no_pose"
INCOMPLETE_PLACE = "incomplete_place"
PROBLEM_KINDS = (
    MISSING_TOPIC,
    UNKNOWN_ENCODING,
    OUT_OF_ORDER,
    UNDECODABLE,
    INVALID,
    TF_GAP,
    TRUNCATED,
    NO_POSE,
    INCOMPLETE_PLACE,
)
"""What can go wrong. Counts are skipped messages, except: missing_topic counts topics,
tf_gap counts gaps (their messages are kept), truncated counts bags that ended early,
incomplete_place counts places. no_pose and incomplete_place are found by the replay (a
scan with no pose near its stamp, a place whose views are not all in the bag)."""

_DESCRIPTIONS = {
    MISSING_TOPIC: "topic not in the bag",
    UNKNOWN_ENCODING: "messages with an unknown encoding skipped",
    OUT_OF_ORDER: "messages older than the topic's previous one skipped",
    UNDECODABLE: "messages that do not decode skipped",
    INVALID: "messages with invalid content skipped",
    TF_GAP: "gaps in the transform stream (messages kept)",
    TRUNCATED: "bag ended early",
    NO_POSE: "messages without a pose near their stamp skipped",
    INCOMPLETE_PLACE: "places skipped",
}


@dataclass
class BagProblems:
    """Problems met while reading a bag; filled as the message iterator advances."""

    counts: Counter[str] = field(default_factory=Counter)
    """Per kind (PROBLEM_KINDS), how many."""
    details: Counter[tuple[str, str, str]] = field(default_factory=Counter)
    """Per (kind, topic, detail), how many."""

    def add(self, kind: str, topic: str, detail: str) -> None:
        """Count one occurrence of a problem."""
        self.counts[kind] += 1
        self.details[(kind, topic, detail)] += 1

    @property
    def skipped(self) -> int:
        """Messages skipped in all."""
        return sum(
            self.counts[k] for k in (UNKNOWN_ENCODING, OUT_OF_ORDER, UNDECODABLE, INVALID, NO_POSE)
        )

    def lines(self) -> list[str]:
        """One line per distinct problem: 'topic: N × what (detail)', in a stable order."""
        ordered = sorted(
            self.details.items(), key=lambda kv: (PROBLEM_KINDS.index(kv[0][0]), kv[0][1:])
        )
        return [
            f"{topic}: {n} × {_DESCRIPTIONS[kind]} ({detail})"
            for (kind, topic, detail), n in ordered
        ]

    def __bool__(self) -> bool:
        return bool(self.counts)


@dataclass(frozen=True, eq=False)
class BagMessage:
    """One message read from a bag.

    stamp_s: the header stamp [s] (for /tf the latest transform's; the bag's log time for
    messages without a header); log_time_s: when the bag stored it [s]. msg: the rosbags
    message; value: ours where a conversion exists — Image → (H, W, 3) uint8 RGB or (H, W)
    float32 depth [m]; CameraInfo → CameraIntrinsics; Odometry → mapping Odometry;
    TFMessage → list[Transform2D]; LaserScan → LaserScan; OccupancyGrid → (GridGeometry,
    (H, W) int8); String → dict (JSON); any other type → the message itself.
    """

    topic: str
    msgtype: str
    stamp_s: float
    log_time_s: float
    msg: Any
    value: Any


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Topic → message type of every connection in a bag; BagError if it cannot be opened."""
    src = Path(path)
    if src.is_dir() and not (src / "metadata.yaml").exists() and any(src.glob("*.mcap")):
        raise BagError(
            f"{src}: no metadata.yaml, so the recording was never closed (killed?): "
            f"`semantic-explorer recover-bag {src} --out NEW` rebuilds a bag from its .mcap"
        )
    try:
        with Reader(src) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except (ReaderError, OSError, UnicodeDecodeError) as err:  # bad bytes in metadata.yaml
        hint = (
            f"; if its recording was cut, `semantic-explorer recover-bag {src} --out NEW` "
            "rebuilds it from its whole records"
            if src.is_dir() and any(src.glob("*.mcap"))
            else ""
        )
        raise BagError(f"{src}: not a readable rosbag2 folder ({err}){hint}") from err


def read_bag(
    path: str | os.PathLike[str],
    topics: Sequence[str] | BagTopics | None = None,
    *,
    typestore: conv.Typestore | None = None,
    tf_gap_s: float = 1.0,
    ignore_distortion: bool = False,
) -> tuple[Iterator[BagMessage], BagProblems]:
    """Messages of `topics` (all of the bag's when None) in bag order, and their problems.

    Missing topics are in `problems` at once; the rest fill in as the iterator runs. A gap of
    more than `tf_gap_s` [s] between transforms to one child frame is a tf_gap problem.
    Raises BagError only when the folder is not a readable bag at all.
    """
    if not (math.isfinite(tf_gap_s) and tf_gap_s > 0.0):
        raise BagError(f"tf_gap_s {tf_gap_s} must be > 0")
    src = Path(path)
    available = bag_topics(src)
    wanted = (
        list(available)
        if topics is None
        else (list(topics.all()) if isinstance(topics, BagTopics) else list(topics))
    )
    problems = BagProblems()
    for topic in wanted:
        if topic not in available:
            problems.add(
                MISSING_TOPIC, topic, f"the bag has {', '.join(sorted(available)) or 'none'}"
            )
    present = {t for t in wanted if t in available}
    ts = conv.typestore_for() if typestore is None else typestore
    iterator = _messages(src, present, ts, problems, tf_gap_s, ignore_distortion)
    return iterator, problems


def _messages(
    src: Path,
    topics: set[str],
    ts: conv.Typestore,
    problems: BagProblems,
    tf_gap_s: float,
    ignore_distortion: bool,
) -> Iterator[BagMessage]:
    latest: dict[str, float] = {}
    latest_tf: dict[str, float] = {}
    with Reader(src) as reader:
        connections = [c for c in reader.connections if c.topic in topics]
        stream = reader.messages(connections=connections)
        while True:
            try:
                connection, log_ns, data = next(stream)
            except StopIteration:
                return
            except Exception as err:  # a damaged .mcap: keep what was read, say where it ended
                problems.add(TRUNCATED, str(src), f"{type(err).__name__}: {err}")
                return
            topic, msgtype = connection.topic, connection.msgtype
            log_s = log_ns * 1e-9
            try:
                msg = conv.from_cdr(data, msgtype, ts)
            except ConversionError as err:
                cause = type(err.__cause__).__name__ if err.__cause__ else "error"
                problems.add(UNDECODABLE, topic, f"{msgtype}: {cause}")
                continue
            try:
                value = _convert(msgtype, msg, ignore_distortion)
                stamp = _stamp(msgtype, msg, value, log_s)
            except EncodingError:
                problems.add(UNKNOWN_ENCODING, topic, f"encoding {msg.encoding!r}")
                continue
            except ConversionError as err:
                problems.add(INVALID, topic, str(err))
                continue
            if stamp < latest.get(topic, -math.inf):
                problems.add(OUT_OF_ORDER, topic, "stamp older than the previous message's")
                continue
            if msgtype == conv.TF_MESSAGE:
                stale = [t for t in value if t.stamp_s < latest_tf.get(t.child_frame, -math.inf)]
                if stale:
                    problems.add(OUT_OF_ORDER, topic, f"transform to {stale[0].child_frame}")
                    continue
                for t in value:
                    last = latest_tf.get(t.child_frame)
                    if last is not None and t.stamp_s - last > tf_gap_s:
                        problems.add(TF_GAP, topic, f"to {t.child_frame} longer than {tf_gap_s} s")
                    latest_tf[t.child_frame] = t.stamp_s
            latest[topic] = max(stamp, latest.get(topic, -math.inf))
            yield BagMessage(topic, msgtype, stamp, log_s, msg, value)


def _convert(msgtype: str, msg: Any, ignore_distortion: bool) -> Any:
    if msgtype == conv.IMAGE:
        if msg.encoding in conv.COLOUR_ENCODINGS:
            return conv.rgb_from_image(msg)
        return conv.depth_from_image(msg)
    if msgtype == conv.CAMERA_INFO:
        return conv.intrinsics_from_camera_info(msg, ignore_distortion=ignore_distortion)
    if msgtype == conv.ODOMETRY:
        return conv.odometry_from_msg(msg)
    if msgtype == conv.TF_MESSAGE:
        return conv.transforms_from_tf(msg)
    if msgtype == conv.LASER_SCAN:
        return conv.laser_scan_from_msg(msg)
    if msgtype == conv.OCCUPANCY_GRID:
        return conv.occupancy_values_from_msg(msg)
    if msgtype == conv.STRING:
        return conv.json_from_string_msg(msg)
    return msg


def _stamp(msgtype: str, msg: Any, value: Any, log_s: float) -> float:
    if msgtype == conv.TF_MESSAGE:
        return max((t.stamp_s for t in value), default=log_s)
    header = getattr(msg, "header", None)
    return conv.seconds_from_time(header.stamp) if header is not None else log_s
