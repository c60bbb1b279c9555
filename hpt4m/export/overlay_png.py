"""overlay_last.png: the last frame with the heat overlaid and the ROI boxes drawn."""

from __future__ import annotations

from ..thermal import thermal_overlay
from . import register_exporter
from .base import Exporter
from .images import write_png


@register_exporter
class OverlayLastExporter(Exporter):
    name = "overlay"

    _last = None

    def write(self, result) -> None:
        self._last = result

    def close(self, summary: dict) -> list[str]:
        r = self._last
        if r is None:
            return []
        img = thermal_overlay(r.frame.color, r.frame.intrinsics, r.T_world_camera, r.voxel_centres, r.voxel_heat,
                              voxel_size=self.ctx.config.thermal.voxel_size, rois=r.rois)
        rel = self.ctx.file_name("overlay_last.png")
        write_png(self.ctx.out_dir / rel, img)
        return [rel]
