"""The nearest-blob option, the thesis's own heuristic (kept for comparison): of the envelope's 26-connected voxel
blobs, only the one nearest the head gets heat."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..sampling import DepthSample
from ..voxels import keys_to_coords, label_voxels
from .base import OcclusionStrategy, Sight

if TYPE_CHECKING:
    from ...config import CameraConfig, ThermalConfig


def nearest_blob(coords: NDArray, distances: NDArray) -> NDArray[np.bool_]:
    """The thesis heuristic: of the 26-connected voxel blobs (coords (N, 3) int), keep the one nearest the head.

    distances: (N,) distance of each voxel from the head. Returns (N,) keep mask.
    """
    n = len(coords)
    if n == 0:
        return np.zeros(0, dtype=bool)
    labels = label_voxels(coords)
    best = np.full(labels.max() + 1, np.inf)
    np.minimum.at(best, labels, distances)
    return labels == int(np.argmin(best))


class NearestBlobOcclusion(OcclusionStrategy):
    """Stateless: reads only the candidates' voxel keys and mean points."""

    def __init__(self, cfg: "ThermalConfig", camera: "CameraConfig") -> None:
        self.cfg = cfg

    def visible(self, sample: DepthSample, sight: Sight) -> NDArray[np.bool_]:
        if not len(sight.voxels):
            return np.zeros(0, dtype=bool)
        dist = np.linalg.norm(sight.points - sight.head, axis=1)
        return nearest_blob(keys_to_coords(sight.store.keys[sight.voxels]), dist)
