"""Classifying a place's views while the robot still turns: each view CaptureViews takes is
classified at once on a background thread, so that ClassifyPlace finds the work done.

A `views`-input classifier classifies every view alone and fuses the views' log-probabilities
by their mean (perception.classifier.classifier), so starting each view early changes when
the work is done, not what it finds: with onnxruntime (the mission's runtime unless
`mission.runtime: torch`) a view alone gives the same log-probabilities, bit for bit, as in
the batch of eight; torch's convolutions differ by up to 1e-5 between the two (the shipped
model, 20 places of office_a). On the simulator it takes the classifier's 80–110 ms a place
off the tick that classifies, while the robot turns (office_a alone: 184 s → 169 s).
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from typing import Protocol

import numpy as np

from perception.classifier.classifier import Classification, fuse_views
from perception.classifier.preprocess import check_image


class _InputMode(Protocol):
    @property
    def input_mode(self) -> str:
        """One of "views", "views_pooled" and "panorama"."""
        ...


class ViewsClassifier(Protocol):
    """What EarlyViewClassifier needs of the classifier it wraps (perception's
    PlaceClassifier): the per-image log-probabilities, its own classify() and its input mode."""

    @property
    def model_info(self) -> _InputMode:
        """The checkpoint's description (perception.classifier.checkpoint.ModelInfo)."""
        ...

    def log_probabilities(self, images: list[np.ndarray], names: str = "view") -> np.ndarray:
        """(N, 8) log-probabilities of N RGB uint8 images."""
        ...

    def classify(
        self, views: list[np.ndarray] | None = None, panorama: np.ndarray | None = None
    ) -> Classification:
        """Classify one place."""
        ...


class EarlyViewClassifier:
    """A place classifier (behaviours.ports.PlaceClassifierPort) that is also CaptureViews'
    view listener (behaviours.ports.ViewListener).

    `views_started()` forgets what a place left unfinished (a capture pre-empted or failed);
    `view_captured(rgb)` starts classifying one view on the background thread; `classify(views=…)`
    fuses the log-probabilities of those views, waiting for any still running and classifying
    at once any it was not handed (compared by identity: the frames' own arrays). A model of
    another input mode (`views_pooled`, `panorama`) needs the whole place: the views are not
    started early and classify() is the wrapped classifier's. A classifier's error (one line,
    perception.errors) is raised by classify(), as the wrapped one would raise it; a bad view
    (shape, dtype, all black) is named by its place among the views, as there. `close()`
    stops the thread (use it with contextlib.closing).
    """

    def __init__(self, classifier: ViewsClassifier) -> None:
        self.classifier = classifier
        self.early = classifier.model_info.input_mode == "views"
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="classify views")
        self._pending: list[tuple[np.ndarray, Future[np.ndarray]]] = []

    def views_started(self) -> None:
        """A new place: drop the views handed in for an unfinished one."""
        for _, future in self._pending:
            future.cancel()
        self._pending = []

    def view_captured(self, rgb: np.ndarray) -> None:
        """Start classifying the view `rgb` ((H, W, 3) uint8) in the background."""
        if self.early:
            future = self._worker.submit(self.classifier.log_probabilities, [rgb])
            self._pending.append((rgb, future))

    def classify(
        self, views: list[np.ndarray] | None = None, panorama: np.ndarray | None = None
    ) -> Classification:
        """The place's classification, as the wrapped classifier gives it."""
        pending, self._pending = self._pending, []
        if not self.early or not views:
            return self.classifier.classify(views=views, panorama=panorama)
        for i, view in enumerate(views):  # a bad view named by its place among the views
            check_image(view, f"view {i}")
        started = {id(rgb): future for rgb, future in pending}
        rows = [
            started[id(view)].result()
            if id(view) in started
            else self.classifier.log_probabilities([view])
            for view in views
        ]
        return Classification.from_log_probabilities(fuse_views(np.concatenate(rows)))

    def close(self) -> None:
        """Stop the background thread (idempotent)."""
        self.views_started()
        self._worker.shutdown(wait=True)
