"""EarlyViewClassifier: each view classified on a background thread as it is captured, the
place's classification the wrapped classifier's; views of an unfinished place dropped."""

from __future__ import annotations

import threading
from contextlib import closing
from dataclasses import dataclass

import numpy as np
import pytest
from fakes import FakeRobot
from py_trees.common import Status

from behaviours import keys
from behaviours.capture import CaptureViews
from behaviours.early_views import EarlyViewClassifier
from perception.classifier.classifier import Classification, fuse_views
from perception.errors import ClassifierError


@dataclass(frozen=True)
class _Info:
    input_mode: str


class RecordingClassifier:
    """Log-probabilities from each image's mean colour; remembers which thread ran each."""

    def __init__(self, input_mode: str = "views", fail_on: int | None = None) -> None:
        self.model_info = _Info(input_mode)
        self.fail_on = fail_on
        self.threads: list[str] = []
        self.place_calls = 0

    def log_probabilities(self, images: list[np.ndarray], names: str = "view") -> np.ndarray:
        rows = []
        for image in images:
            self.threads.append(threading.current_thread().name)
            value = int(image[0, 0, 0])
            if value == self.fail_on:
                raise ClassifierError(f"{names} is all black (max value {value})")
            logits = np.sin(np.arange(8) * (value + 1.0))
            rows.append(logits - np.log(np.exp(logits).sum()))
        return np.array(rows)

    def classify(self, views=None, panorama=None) -> Classification:  # type: ignore[no-untyped-def]
        self.place_calls += 1
        images = views if views is not None else [panorama]
        return Classification.from_log_probabilities(fuse_views(self.log_probabilities(images)))


def _views(n: int = 8) -> list[np.ndarray]:
    return [np.full((10, 12, 3), 10 * i + 20, np.uint8) for i in range(n)]


def test_views_handed_in_early_are_classified_in_the_background_with_the_same_result() -> None:
    inner, views = RecordingClassifier(), _views()
    with closing(EarlyViewClassifier(inner)) as early:
        early.views_started()
        for view in views:
            early.view_captured(view)
        result = early.classify(views=views)
    expected = inner.classify(views=views)
    assert result.label == expected.label
    np.testing.assert_array_equal(result.probabilities, expected.probabilities)
    assert inner.threads[:8] == ["classify views_0"] * 8  # none on the calling thread


def test_a_view_not_handed_in_is_classified_at_once_and_stale_views_are_dropped() -> None:
    inner, views, stale = RecordingClassifier(), _views(), _views(3)
    here = threading.current_thread().name
    with closing(EarlyViewClassifier(inner)) as early:
        for view in stale:  # a capture pre-empted after three views
            early.view_captured(view)
        early.views_started()
        early.classify(views=stale)
        assert inner.threads.count(here) == 3  # dropped: classified again, at once
        for view in views[:7]:
            early.view_captured(view)
        result = early.classify(views=views)
        assert inner.threads.count(here) == 4  # the eighth view, at once
        again = early.classify(views=views[:2])  # nothing pending: both at once
        assert inner.threads.count(here) == 6
    np.testing.assert_array_equal(result.probabilities, inner.classify(views=views).probabilities)
    assert again.label == inner.classify(views=views[:2]).label


def test_a_model_of_another_input_mode_gets_the_whole_place() -> None:
    inner, views = RecordingClassifier("views_pooled"), _views()
    with closing(EarlyViewClassifier(inner)) as early:
        for view in views:
            early.view_captured(view)
        early.classify(views=views)
    assert inner.place_calls == 1 and len(inner.threads) == 8
    assert set(inner.threads) == {threading.current_thread().name}


def test_an_error_in_the_background_is_raised_by_classify() -> None:
    inner, views = RecordingClassifier(fail_on=30), _views()
    with closing(EarlyViewClassifier(inner)) as early:
        for view in views:
            early.view_captured(view)
        with pytest.raises(ClassifierError, match="all black"):
            early.classify(views=views)


def test_a_bad_view_is_named_by_its_place_among_the_views() -> None:
    views = _views()
    views[3] = np.zeros_like(views[3])
    with closing(EarlyViewClassifier(RecordingClassifier())) as early:
        for view in views:
            early.view_captured(view)
        with pytest.raises(ClassifierError, match=r"^view 3 is all black \(max value 0\)$"):
            early.classify(views=views)


class ListeningCapture:
    def __init__(self) -> None:
        self.events: list[object] = []

    def views_started(self) -> None:
        self.events.append("started")

    def view_captured(self, rgb: np.ndarray) -> None:
        self.events.append(rgb)


def test_capture_views_hands_each_frame_to_its_listener_as_it_is_taken() -> None:
    robot, listener = FakeRobot(), ListeningCapture()
    leaf = CaptureViews()
    leaf.setup(robot=robot.ports(), view_listener=listener)
    for _ in range(2000):
        leaf.tick_once()
        assert len(listener.events) == 1 + robot.frames_taken  # told within the tick
        if leaf.status != Status.RUNNING:
            break
        robot.advance(0.05)
    assert leaf.status == Status.SUCCESS and listener.events[0] == "started"
    frames = leaf.bb.get(keys.PLACE_VIEWS)
    assert all(a is f.rgb for a, f in zip(listener.events[1:], frames, strict=True))


def test_capture_views_refuses_a_listener_that_is_not_one() -> None:
    with pytest.raises(TypeError, match="view_listener"):
        CaptureViews().setup(robot=FakeRobot().ports(), view_listener="classifier")
