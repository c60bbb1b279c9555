"""Search frontiers: the parts of the scene the camera sees that the subject's gaze has never reached.

A coarse world grid (`cell` metres) remembers every cell the thermal map ever warmed (the gaze reached
it, even if it has cooled since), and every cell the camera has seen in at least `min_seen` updates: a
moving camera does not forget the part of the room it has driven past. The seen cells (those remembered
and the current frame's cloud), minus the reached cells, grouped into 26-connected clusters, give the
frontiers: where to search next. Coverage is the share of the seen cells that the gaze has reached.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..thermal.voxels import keys_to_centres, keys_to_coords, label_voxels, point_keys


@dataclass
class Frontier:
    """One cluster of seen-but-never-reached cells."""

    centroid_world: NDArray[np.float64]  # (3,) metres
    extent: NDArray[np.float64]  # (3,) axis-aligned size, metres
    n_cells: int
    percent_of_view: float  # % of the seen cells (remembered and current) this frontier holds


@dataclass
class FrontierResult:
    coverage_percent: float  # % of the seen cells the gaze has reached
    frontiers: list[Frontier] = field(default_factory=list)  # largest first
    n_seen: int = 0  # seen cells
    n_reached: int = 0  # seen cells reached


class FrontierMap:
    """Remembers reached cells; `frontiers(points)` compares them with what the camera sees now."""

    def __init__(self, cell: float = 0.2, min_cells: int = 3, min_seen: int = 2) -> None:
        self.cell = float(cell)
        self.min_cells = int(min_cells)
        self.min_seen = int(min_seen)  # updates a cell must be seen in to be remembered (depth noise is seen once)
        self.reset()

    def reset(self) -> None:
        self.reached = np.zeros(0, dtype=np.int64)  # sorted unique cell keys
        self.seen_keys = np.zeros(0, dtype=np.int64)  # sorted unique keys of every cell seen so far
        self.seen_count = np.zeros(0, dtype=np.int64)  # updates each was seen in

    def _remember(self, keys: NDArray) -> NDArray:
        """Count this update's seen cells (sorted unique keys); returns every cell seen: remembered or now."""
        allk, inv = np.unique(np.concatenate([self.seen_keys, keys]), return_inverse=True)
        cnt = np.bincount(inv, weights=np.concatenate([self.seen_count, np.ones(len(keys))]), minlength=len(allk))
        self.seen_keys, self.seen_count = allk, cnt.astype(np.int64)
        return np.union1d(allk[self.seen_count >= self.min_seen], keys)

    def add_reached(self, warm_centres: Optional[NDArray]) -> None:
        """Add the cells of warm voxel centres (N, 3) world (heat > 0: the gaze got there)."""
        if warm_centres is None or len(warm_centres) == 0:
            return
        keys = np.unique(point_keys(warm_centres, self.cell))
        self.reached = np.union1d(self.reached, keys)

    def frontiers(self, points_world: Optional[NDArray]) -> FrontierResult:
        """Frontier clusters and coverage of what the camera has seen, with its current cloud (M, 3) world."""
        if points_world is None or len(points_world) == 0:
            return FrontierResult(0.0)
        seen = self._remember(np.unique(point_keys(points_world, self.cell)))
        reached = np.isin(seen, self.reached, assume_unique=True)
        res = FrontierResult(100.0 * float(reached.mean()), n_seen=len(seen), n_reached=int(reached.sum()))
        open_keys = seen[~reached]
        if len(open_keys) == 0:
            return res
        labels = label_voxels(keys_to_coords(open_keys))
        cen = keys_to_centres(open_keys, self.cell)
        for lab in np.argsort(-np.bincount(labels)):
            m = labels == lab
            n = int(m.sum())
            if n < self.min_cells:
                break
            c = cen[m]
            res.frontiers.append(Frontier(c.mean(0), c.max(0) - c.min(0) + self.cell, n, 100.0 * n / len(seen)))
        return res
