"""Temporal thermal map of attention: a world-frame voxel heat map, the gaze envelope, occlusion-aware
induction, gradient slicing and ROIs.

`ThermalMap(cfg.thermal, cfg.camera).update(frame, T_camera_head)` integrates one frame;
`rois_at(slice_percent)` cuts the map at any gradient level into ranked image ROIs. Occlusion options are
strategies registered by name in `hpt4m.thermal.occlusion` (`register_occlusion`, `occlusion_names`).
"""

from .envelope import envelope_weights
from .map import ThermalMap, ThermalUpdate
from .occlusion import (OcclusionStrategy, first_surface, make_occlusion, nearest_blob, occlusion_names, register_occlusion,
                        visible_from)
from .overlay import thermal_overlay
from .palette import colorize, heat_to_rgb
from .slicing import ROI, SliceView, roi_crop, slice_threshold
from .voxels import VoxelStore, label_voxels, point_keys

__all__ = ["ThermalMap", "ThermalUpdate", "ROI", "SliceView", "roi_crop", "slice_threshold", "envelope_weights", "first_surface",
           "visible_from", "nearest_blob", "OcclusionStrategy", "register_occlusion", "occlusion_names", "make_occlusion", "thermal_overlay", "colorize", "heat_to_rgb", "VoxelStore", "label_voxels", "point_keys"]
