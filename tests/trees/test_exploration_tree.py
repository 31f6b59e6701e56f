"""The mission skeleton with scripted children, and the real tree's shape and rendering."""

from __future__ import annotations

import py_trees
from py_trees.behaviours import StatusQueue, Success
from py_trees.common import Status

from behaviours.place import SegmentRooms
from mapping.semantic_map import SemanticMapParams
from trees.exploration import TreeParams, compose_mission, create_exploration_tree

R, S, F = Status.RUNNING, Status.SUCCESS, Status.FAILURE


def _queue(name: str, statuses: list[Status], eventually: Status) -> StatusQueue:
    return StatusQueue(name=name, queue=statuses, eventually=eventually)


def _tick(root: py_trees.behaviour.Behaviour, n: int) -> list[Status]:
    out = []
    for _ in range(n):
        root.tick_once()
        out.append(root.status)
    return out


def test_a_finished_place_does_not_end_the_mission_but_finish_does() -> None:
    explore = _queue("explore", [R, S, R, S], F)
    finish = _queue("finish", [F, F, F, F], S)
    root = compose_mission(
        Success("sense"), _queue("recover", [], F), _queue("start", [S], S), explore, finish
    )
    statuses = _tick(root, 9)
    # Places finish on ticks 2 and 4 and the mission goes on; from tick 5 explore fails and
    # finish is tried, failing four times; the mission ends when finish succeeds (tick 9).
    assert statuses[:8] == [R] * 8
    assert statuses[8] == S and finish.status == S


def test_the_start_place_is_observed_once() -> None:
    start = _queue("start", [R, S], F)
    explore = _queue("explore", [], R)
    root = compose_mission(
        Success("sense"), _queue("recover", [], F), start, explore, _queue("finish", [], F)
    )
    _tick(root, 5)
    assert start.status == S  # never ticked again after it completed
    assert explore.status == R


def test_recovery_pre_empts_exploring() -> None:
    recover = _queue("recover", [F, F, R, S], F)
    explore = _queue("explore", [], R)
    root = compose_mission(
        Success("sense"), recover, _queue("start", [], F), explore, _queue("finish", [], F)
    )
    _tick(root, 2)
    assert explore.status == R
    _tick(root, 1)  # recovery starts: the running drive is cancelled
    assert recover.status == R and explore.status == Status.INVALID
    _tick(root, 2)
    assert explore.status == R  # recovered, exploring again
    assert root.status == R


def test_the_real_tree_has_the_design_cards_leaves_in_order_and_renders() -> None:
    root = create_exploration_tree()
    names = [b.name for b in root.iterate()]
    order = [
        "Select frontier",
        "Plan A* path",
        "Drive",
        "Capture 8 views",
        "Segment rooms",
        "Stitch",
        "Classify",
        "Annotate map",
        "Record place",
    ]
    explore = [n for n in names if n in order]
    # iterate() is post-order: the explore branch's leaves appear in this order once
    positions = [names.index(n, names.index("Select frontier")) for n in order]
    assert positions == sorted(positions) and set(order) <= set(explore)
    text = py_trees.display.unicode_tree(root)
    assert "Explore one place" in text and "Recover" in text and "Finish" in text
    dot = py_trees.display.dot_tree(root)
    assert "Select frontier" in dot.to_string()


def test_the_tree_segments_rooms_with_its_semantic_map_params() -> None:
    params = SemanticMapParams(doorway_radius_m=0.4)
    root = create_exploration_tree(TreeParams(semantic_map=params))
    segmenters = [b for b in root.iterate() if isinstance(b, SegmentRooms)]
    assert segmenters and all(b.params is params for b in segmenters)
