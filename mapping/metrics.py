"""Map quality metrics against ground truth.

Coverage: the explored fraction of the reachable free space (Explore-Bench's explored ratio).
"""

from __future__ import annotations

import numpy as np

from mapping.errors import GridError
from mapping.geometry import GridGeometry
from mapping.map_files import MapFile
from mapping.occupancy import OccupancyGrid
from perception.categories import CATEGORIES


class ExploredFraction:
    """`explored_fraction` against one ground truth, for grid after grid: where each truth
    cell falls in the map is worked out once per map geometry (a growing grid keeps its
    geometry between growths), so a measurement costs one lookup per truth cell.

    truth_free_mask: (H, W) bool on `truth_geometry` (row 0 at the smallest y), True where
    the space is free and reachable.
    """

    def __init__(self, truth_free_mask: np.ndarray, truth_geometry: GridGeometry) -> None:
        truth = np.asarray(truth_free_mask)
        if truth.dtype != np.bool_ or truth.shape != truth_geometry.shape:
            raise GridError(
                f"truth mask must be bool of shape {truth_geometry.shape}, "
                f"got {truth.dtype} {truth.shape}"
            )
        rows, cols = np.nonzero(truth)
        if rows.size == 0:
            raise GridError("ground truth has no free cells: the explored fraction is undefined")
        self._centres = truth_geometry.cell_to_world(rows, cols)
        self._geometry: GridGeometry | None = None
        self._flat = np.zeros(0, dtype=np.int64)

    def __call__(self, grid: OccupancyGrid | MapFile) -> float:
        """Fraction in [0, 1] of the truth's free cells that `grid` knows as free."""
        g = grid.geometry
        if g != self._geometry:
            cells = g.world_to_cell(self._centres[:, 0], self._centres[:, 1])
            inside = g.contains(cells[:, 0], cells[:, 1])
            self._flat = cells[inside, 0] * g.width + cells[inside, 1]
            self._geometry = g
        free = grid.free_mask().ravel()
        return float(np.count_nonzero(free[self._flat]) / self._centres.shape[0])


def explored_fraction(
    grid: OccupancyGrid | MapFile, truth_free_mask: np.ndarray, truth_geometry: GridGeometry
) -> float:
    """Fraction in [0, 1] of the ground truth's reachable free cells that the map knows as free.

    truth_free_mask: (H, W) bool on `truth_geometry` (row 0 at the smallest y), True where
    the space is free and reachable. Each truth cell counts as explored when the map cell
    containing its centre is in `grid.free_mask()`; truth cells outside the map's extent count
    as unexplored, so the two grids may differ in extent and resolution.
    """
    return ExploredFraction(truth_free_mask, truth_geometry)(grid)


def semantic_accuracy(
    categories: np.ndarray,
    explored_free: np.ndarray,
    geometry: GridGeometry,
    truth_categories: np.ndarray,
    truth_geometry: GridGeometry,
) -> float:
    """Fraction in [0, 1] of explored free cells whose painted category equals the truth.

    categories: (H, W) int, category index per map cell (−1 none; see
    mapping.semantic.category_image); explored_free: (H, W) bool, the map's free cells; both on
    `geometry`. truth_categories: (Ht, Wt) int on `truth_geometry`, −1 where the truth has no
    category (walls, outside). A truth cell with a category counts when the map cell holding
    its centre is explored free; it is correct when that cell's category equals the truth (an
    unpainted cell is wrong).
    """
    return confusion_accuracy(
        semantic_confusion(categories, explored_free, geometry, truth_categories, truth_geometry)
    )


def confusion_accuracy(counts: np.ndarray) -> float:
    """Fraction in [0, 1] of the cells of a `semantic_confusion` matrix painted their true
    category (its diagonal over its sum)."""
    return float(np.trace(counts) / counts.sum())


def semantic_confusion(
    categories: np.ndarray,
    explored_free: np.ndarray,
    geometry: GridGeometry,
    truth_categories: np.ndarray,
    truth_geometry: GridGeometry,
) -> np.ndarray:
    """(C, C + 1) int64 counts of the truth cells that `semantic_accuracy` scores: row = true
    category index, column = painted category index, the last column = left unpainted (−1).
    C is len(CATEGORIES). Arguments as in `semantic_accuracy`; GridError when no explored free
    cell has a ground-truth category."""
    cats = np.asarray(categories)
    free = np.asarray(explored_free)
    truth = np.asarray(truth_categories)
    if cats.shape != geometry.shape or free.shape != geometry.shape or free.dtype != np.bool_:
        raise GridError(
            f"categories {cats.shape} and bool explored mask {free.shape} {free.dtype} must "
            f"match the grid {geometry.shape}"
        )
    if truth.shape != truth_geometry.shape:
        raise GridError(f"truth categories {truth.shape} do not match {truth_geometry.shape}")
    n = len(CATEGORIES)
    for name, values in (("painted", cats), ("truth", truth)):
        if values.size and (values.min() < -1 or values.max() >= n):
            raise GridError(
                f"{name} category indices span {values.min()}..{values.max()}: expected −1..{n - 1}"
            )
    rows, cols = np.nonzero(truth >= 0)
    centres = truth_geometry.cell_to_world(rows, cols)
    cells = geometry.world_to_cell(centres[:, 0], centres[:, 1])
    inside = geometry.contains(cells[:, 0], cells[:, 1])
    r, c = cells[inside, 0], cells[inside, 1]
    seen = free[r, c]
    if not seen.any():
        raise GridError("no explored free cell has a ground-truth category: accuracy undefined")
    painted = cats[r, c][seen].astype(np.int64)
    true = truth[rows[inside], cols[inside]][seen].astype(np.int64)
    painted[painted < 0] = n  # the "unpainted" column
    return np.bincount(true * (n + 1) + painted, minlength=n * (n + 1)).reshape(n, n + 1)


def segmentation_precision_recall(
    segments: np.ndarray, truth_free: np.ndarray
) -> dict[str, float | int]:
    """ipa_room_segmentation's precision and recall (micro and macro, ipa's naming) of a room
    label image (H, W) int against a ground-truth image's free mask (H, W) bool, in which every
    8-connected free region is one room. See mapping.rooms.SegmentationScore."""
    from mapping.rooms import ground_truth_rooms, score_segmentation

    return score_segmentation(segments, ground_truth_rooms(truth_free)).as_dict()
