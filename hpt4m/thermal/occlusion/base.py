"""What an occlusion strategy is given and what it answers (see the package docstring for the contract)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..sampling import DepthSample
from ..voxels import VoxelStore


@dataclass
class EnvelopeHits:
    """This frame's measured points inside the envelope grown by half a voxel diagonal, before weighting."""

    points: NDArray[np.intp]  # (P,) indices into the sample's kept points
    voxels: NDArray[np.intp]  # (U,) their distinct voxel slots, sorted
    inverse: NDArray[np.intp]  # (P,) each point's index into `voxels`
    perp2: NDArray[np.float32]  # (M,) squared distance of EVERY kept point from the gaze line (index it by `points`)


@dataclass
class Sight:
    """The question put to the strategy: of these candidate voxels in the gaze envelope, which does the head see?"""

    head: NDArray[np.float32]  # (3,) head centre, world frame
    gaze: NDArray[np.float32]  # (3,) gaze direction (head +x), world frame, as the tracker gave it
    gaze_unit: NDArray[np.float32]  # (3,) the same, unit length
    voxels: NDArray[np.intp]  # (K,) candidate slots in `store`: the first n_observed measured this frame, then warm
    #                           voxels not measured now but seen within live_time
    points: NDArray[np.float32]  # (K, 3) their mean observed points, world frame
    n_observed: int
    rep: NDArray[np.intp]  # (n_observed,) index into the sample's kept points of a measured point in each voxel
    hits: EnvelopeHits
    unseen: NDArray[np.intp]  # slots of every warm voxel this frame did not measure (occluders remembered by the map)
    t: float  # seconds, this frame
    store: VoxelStore  # the map (heat, last_seen, normals, points by slot)


class OcclusionStrategy:
    """Base class and the contract: `visible` must be overridden; the other hooks default to doing nothing.

    A strategy is built by its factory from the map's config sections, `factory(thermal_cfg, camera_cfg)`, once per
    map and option name; a reset of the map calls `reset` rather than building it again. It reads its options
    from the config at every call, so that parameters set at run time apply at once.
    """

    def reset(self) -> None:
        """Forget any state kept between frames (the map was reset)."""

    def observe(self, sample: DepthSample) -> None:
        """Called once per frame, with or without a head pose, after the frame has been sampled."""

    def visible(self, sample: DepthSample, sight: Sight) -> NDArray[np.bool_]:
        """(K,) True where the head sees candidate voxel sight.voxels[k]: only those get heat this frame.

        Called every frame the head pose is known, also when there are no candidates (K = 0).
        """
        raise NotImplementedError(f"{type(self).__name__} must implement visible(sample, sight)")
