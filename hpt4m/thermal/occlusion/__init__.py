"""Occlusion strategies: which of the gaze envelope's voxels the subject's head actually sees, and so may heat.

One module per option, looked up by name (`thermal.occlusion`) in the registry:

    visibility     visibility.py    back faces, first surface from the head, line of sight through the depth image
    nearest-blob   nearest_blob.py  the thesis: only the voxel blob nearest the head
    none           none.py          every envelope voxel (x-ray heat)

The contract (base.py). A strategy is an `OcclusionStrategy` built by `factory(thermal_cfg, camera_cfg)`; the map
keeps one per option name and calls, every frame:

    observe(sample)        always, after the frame is sampled: sample is the frame's `DepthSample` (the depth on
                           the strided grid, the valid pixels, the subject's body mask, the kept points in camera
                           and world frame, T_world_camera, the head in the camera frame);
    visible(sample, sight) when the head pose is known: sight is a `Sight` -- head and gaze (world), the K candidate
                           voxels of the envelope (slots, mean points; the first n_observed measured this frame, each
                           with a representative point of the sample), the envelope's raw point hits, the warm
                           voxels unseen this frame, the time and the voxel store. It returns a (K,) bool mask:
                           True = visible, heated this frame. It may update per-voxel state in the store (the
                           visibility option sums surface normals there).
    reset()                when the map forgets everything.

Add an option: write a module with an `OcclusionStrategy` subclass and call
`register_occlusion("my-name", MyStrategy)` (a built-in: a "module:attr" reference in registry.py; anything else
at run time); the config schema, `eval thermal --occlusion` and `bench --occlusion` accept it from then on.
"""

from .base import EnvelopeHits, OcclusionStrategy, Sight
from .nearest_blob import NearestBlobOcclusion, nearest_blob
from .none import NoOcclusion
from .registry import make_occlusion, occlusion_names, register_occlusion, unregister_occlusion
from .sightlines import first_surface, visible_from
from .visibility import VisibilityOcclusion, occlusion_depth

__all__ = ["OcclusionStrategy", "Sight", "EnvelopeHits", "register_occlusion", "unregister_occlusion", "occlusion_names",
           "make_occlusion", "VisibilityOcclusion", "NearestBlobOcclusion", "NoOcclusion", "visible_from", "first_surface",
           "nearest_blob", "occlusion_depth"]
