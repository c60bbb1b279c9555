"""Temporal thermal map of attention: a world-frame voxel heat map, the gaze envelope, occlusion-aware
induction, gradient slicing and ROIs.

`ThermalMap(cfg.thermal, cfg.camera).update(frame, T_camera_head)` integrates one frame;
`rois_at(slice_percent)` cuts the map at any gradient level into ranked image ROIs. Occlusion options are
strategies registered by name in `hpt4m.thermal.occlusion` (`register_occlusion`, `occlusion_names`).

The names below load their modules on first use: the config's check of `thermal.occlusion` reads the occlusion
registry without loading the map (and OpenCV, which the subject silhouette uses).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..lazy import lazy_attributes

if TYPE_CHECKING:
    from .envelope import envelope_weights
    from .map import ThermalMap, ThermalUpdate
    from .occlusion import (OcclusionStrategy, first_surface, make_occlusion, nearest_blob, occlusion_names,
                            register_occlusion, visible_from)
    from .overlay import thermal_overlay
    from .palette import colorize, heat_to_rgb
    from .slicing import ROI, SliceView, roi_crop, slice_threshold
    from .voxels import VoxelStore, label_voxels, point_keys

_WHERE = {"envelope_weights": "envelope", "ThermalMap": "map", "ThermalUpdate": "map", "thermal_overlay": "overlay",
          "colorize": "palette", "heat_to_rgb": "palette", "ROI": "slicing", "SliceView": "slicing", "roi_crop": "slicing",
          "slice_threshold": "slicing", "VoxelStore": "voxels", "label_voxels": "voxels", "point_keys": "voxels",
          **{n: "occlusion" for n in ("OcclusionStrategy", "first_surface", "make_occlusion", "nearest_blob",
                                      "occlusion_names", "register_occlusion", "visible_from")}}

__all__ = ["ThermalMap", "ThermalUpdate", "ROI", "SliceView", "roi_crop", "slice_threshold", "envelope_weights", "first_surface",
           "visible_from", "nearest_blob", "OcclusionStrategy", "register_occlusion", "occlusion_names", "make_occlusion", "thermal_overlay", "colorize", "heat_to_rgb", "VoxelStore", "label_voxels", "point_keys"]


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())
