"""Missions as rosbag2 folders with MCAP storage: the recorder, the reader and its problems."""

from __future__ import annotations

from mission.bags.errors import BagError
from mission.bags.reader import BagMessage, BagProblems, bag_topics, read_bag
from mission.bags.topics import BagFrames, BagTopics
from mission.bags.writer import BagWriter

__all__ = [
    "BagError",
    "BagFrames",
    "BagMessage",
    "BagProblems",
    "BagTopics",
    "BagWriter",
    "bag_topics",
    "read_bag",
]
