"""Place leaves: segment the rooms (in the background), stitch the 8 views, classify the
place, annotate the semantic map, record."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Access, Status

from behaviours import keys
from behaviours.ports import ObservedPlace, PlaceClassifierPort
from behaviours.robot_behaviour import RecordingBehaviour, needs
from mapping.semantic import PlaceObservation
from mapping.semantic_map import SemanticMapParams, annotate_layout, segment_layout
from perception.errors import PerceptionError
from perception.stitching import stitch_views


class StitchPanorama(py_trees.behaviour.Behaviour):
    """Stitch PLACE_VIEWS into a panorama with ORB seams (yaws from the frames' poses).

    Blackboard: reads PLACE_VIEWS, PLACE_YAWS; writes PLACE_PANORAMA, PLACE_STITCH.
    SUCCESS; FAILURE with the stitcher's message on unusable views. Instant.
    """

    def __init__(self, name: str = "Stitch", mode: str = "orb") -> None:
        super().__init__(name)
        self.mode = mode
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PLACE_VIEWS, keys.PLACE_YAWS):
            self.bb.register_key(key=key, access=Access.READ)
        for key in (keys.PLACE_PANORAMA, keys.PLACE_STITCH):
            self.bb.register_key(key=key, access=Access.WRITE)

    def update(self) -> Status:
        frames = self.bb.get(keys.PLACE_VIEWS)
        yaws = self.bb.get(keys.PLACE_YAWS)
        try:
            pano = stitch_views([f.rgb for f in frames], frames[0].intrinsics, yaws, self.mode)  # type: ignore[arg-type]
        except PerceptionError as err:
            self.feedback_message = f"stitching failed: {err}"
            return Status.FAILURE
        self.bb.set(keys.PLACE_PANORAMA, pano.image)
        self.bb.set(keys.PLACE_STITCH, pano)
        self.feedback_message = (
            f"{len(pano.seams) - pano.n_fallback}/{len(pano.seams)} seams refined"
        )
        return Status.SUCCESS


class ClassifyPlace(py_trees.behaviour.Behaviour):
    """Classify the place from its views and panorama with the classifier from setup().

    Blackboard: reads PLACE_VIEWS, PLACE_PANORAMA; writes PLACE_CLASSIFICATION.
    SUCCESS; FAILURE with the classifier's message on unusable input. Instant.
    """

    def __init__(self, name: str = "Classify") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PLACE_VIEWS, keys.PLACE_PANORAMA):
            self.bb.register_key(key=key, access=Access.READ)
        self.bb.register_key(key=keys.PLACE_CLASSIFICATION, access=Access.WRITE)
        self.classifier: PlaceClassifierPort | None = None

    def setup(self, **kwargs: Any) -> None:
        self.classifier = needs(kwargs, "classifier", PlaceClassifierPort, self.name)

    def update(self) -> Status:
        if self.classifier is None:
            raise RuntimeError(f"behaviour {self.name!r} was ticked before setup(classifier=...)")
        views = [f.rgb for f in self.bb.get(keys.PLACE_VIEWS)]
        try:
            result = self.classifier.classify(
                views=views, panorama=self.bb.get(keys.PLACE_PANORAMA)
            )
        except PerceptionError as err:
            self.feedback_message = f"classification failed: {err}"
            return Status.FAILURE
        self.bb.set(keys.PLACE_CLASSIFICATION, result)
        p = float(np.max(result.probabilities))  # type: ignore[attr-defined]
        self.feedback_message = f"{result.label} (p = {p:.2f})"  # type: ignore[attr-defined]
        return Status.SUCCESS


class SegmentRooms(py_trees.behaviour.Behaviour):
    """Start segmenting the current occupancy grid into rooms on a background thread, so
    that it runs while the place is stitched and classified.

    Blackboard: reads MAP_OCCUPANCY; writes PLACE_ROOMS (a Future of the RoomLayout of a
    copy of the grid as it is now, segmented and later annotated with `params`). SUCCESS.
    Instant; the thread starts in setup().
    """

    def __init__(
        self, params: SemanticMapParams | None = None, name: str = "Segment rooms"
    ) -> None:
        super().__init__(name)
        self.params = params or SemanticMapParams()
        self.bb = self.attach_blackboard_client(name=name)
        self.bb.register_key(key=keys.MAP_OCCUPANCY, access=Access.READ)
        self.bb.register_key(key=keys.PLACE_ROOMS, access=Access.WRITE)
        self._worker: ThreadPoolExecutor | None = None

    def setup(self, **kwargs: Any) -> None:
        if self._worker is None:
            self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix=self.name)

    def update(self) -> Status:
        if self._worker is None:
            raise RuntimeError(f"behaviour {self.name!r} was ticked before setup()")
        grid = self.bb.get(keys.MAP_OCCUPANCY).copy()  # sensing goes on updating the original
        self.bb.set(keys.PLACE_ROOMS, self._worker.submit(segment_layout, grid, self.params))
        self.feedback_message = f"segmenting {grid.geometry.width}x{grid.geometry.height} cells"
        return Status.SUCCESS


class AnnotateMap(py_trees.behaviour.Behaviour):
    """Add the place to the semantic map: fuse its classification into the rooms that
    SegmentRooms found (waiting for them if they are not ready). A place with no room within
    1 m yet (its surroundings not mapped) is kept and joins a room in a later layout.

    Blackboard: reads PLACE_CLASSIFICATION, PLACE_POSE, PLACE_ROOMS, MAP_SEMANTIC;
    writes MAP_SEMANTIC (mapping.semantic_map.SemanticMap). SUCCESS. Within the tick: tens
    of ms (the doorway zones, and any room whose places disagree segmented again: 22–45 ms
    measured on Freiburg79's, office_a's and lab_a's final maps).
    """

    def __init__(self, name: str = "Annotate map") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        for key in (keys.PLACE_CLASSIFICATION, keys.PLACE_POSE, keys.PLACE_ROOMS):
            self.bb.register_key(key=key, access=Access.READ)
        self.bb.register_key(key=keys.MAP_SEMANTIC, access=Access.WRITE)

    def update(self) -> Status:
        result = self.bb.get(keys.PLACE_CLASSIFICATION)
        observation = PlaceObservation(self.bb.get(keys.PLACE_POSE), result.probabilities)
        before = (
            self.bb.get(keys.MAP_SEMANTIC).observations if self.bb.exists(keys.MAP_SEMANTIC) else ()
        )
        layout = self.bb.get(keys.PLACE_ROOMS).result()
        semantic = annotate_layout(layout, (*before, observation))
        self.bb.set(keys.MAP_SEMANTIC, semantic)
        waiting = len(semantic.observations) - sum(
            len(b.observations) for b in semantic.beliefs.values()
        )
        self.feedback_message = (
            f"{len(semantic.observations)} places in {len(semantic.beliefs)} of "
            f"{int(semantic.rooms.max(initial=0))} rooms"
            + (f", {waiting} in no room yet" if waiting else "")
        )
        return Status.SUCCESS


class RecordPlace(RecordingBehaviour):
    """Hand the finished place and a snapshot of the blackboard to the Recorder from setup(),
    and count it. Reads the PLACE_* keys; writes PLACE_COUNT. SUCCESS. Instant."""

    def __init__(self, name: str = "Record place") -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name)
        for key in (
            keys.PLACE_VIEWS,
            keys.PLACE_POSE,
            keys.PLACE_PANORAMA,
            keys.PLACE_STITCH,
            keys.PLACE_CLASSIFICATION,
        ):
            self.bb.register_key(key=key, access=Access.READ)
        self.bb.register_key(key=keys.PLACE_COUNT, access=Access.WRITE)

    def update(self) -> Status:
        index = self.bb.get(keys.PLACE_COUNT) if self.bb.exists(keys.PLACE_COUNT) else 0
        frames = tuple(self.bb.get(keys.PLACE_VIEWS))
        result = self.bb.get(keys.PLACE_CLASSIFICATION)
        place = ObservedPlace(
            index=index,
            pose=self.bb.get(keys.PLACE_POSE),
            views=frames,
            panorama=self.bb.get(keys.PLACE_PANORAMA),
            stitch=self.bb.get(keys.PLACE_STITCH),
            probabilities=np.asarray(result.probabilities),
            label=result.label,
            stamp_s=frames[-1].stamp_s,
        )
        self.bb.set(keys.PLACE_COUNT, index + 1)
        snapshot = dict(py_trees.blackboard.Blackboard.storage)
        self.recorder.place_observed(place, snapshot)
        self.feedback_message = f"place {index} recorded: {place.label}"
        return Status.SUCCESS
