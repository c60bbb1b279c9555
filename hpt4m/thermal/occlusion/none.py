"""The none option: no occlusion test, every envelope voxel gets heat (the point cloud's "x-ray" heat of thesis
5.2, kept as the reference the other options are measured against)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..sampling import DepthSample
from .base import OcclusionStrategy, Sight

if TYPE_CHECKING:
    from ...config import CameraConfig, ThermalConfig


class NoOcclusion(OcclusionStrategy):
    """Lets every candidate through."""

    def __init__(self, cfg: "ThermalConfig", camera: "CameraConfig") -> None:
        self.cfg = cfg

    def visible(self, sample: DepthSample, sight: Sight) -> NDArray[np.bool_]:
        return np.ones(len(sight.voxels), dtype=bool)
