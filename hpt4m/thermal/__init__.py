"""Temporal thermal map of attention: a world-frame voxel heat map, the gaze envelope, occlusion-aware
induction, gradient slicing and ROIs.

`ThermalMap(cfg.thermal, cfg.camera).update(frame, T_camera_head)` integrates one frame;
`rois_at(slice_percent)` cuts the map at any gradient level into ranked image ROIs.
"""

from .envelope import envelope_weights
from .map import ThermalMap, ThermalUpdate
from .occlusion import first_surface, nearest_blob, visible_from
from .overlay import thermal_overlay
from .palette import colorize, heat_to_rgb
from .slicing import ROI, SliceView, roi_crop, slice_threshold
from .voxels import VoxelStore, label_voxels, point_keys

__all__ = ["ThermalMap", "ThermalUpdate", "ROI", "SliceView", "roi_crop", "slice_threshold", "envelope_weights", "first_surface",
           "visible_from", "nearest_blob", "thermal_overlay", "colorize", "heat_to_rgb", "VoxelStore", "label_voxels", "point_keys"]
