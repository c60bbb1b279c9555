"""rois/: the colour crops of the ROIs (frameNNNNNN_roiR.png) every Nth frame and at the last frame."""

from __future__ import annotations

from pathlib import Path

from ..thermal import roi_crop
from . import register_exporter
from .base import ExportContext, Exporter
from .images import write_png


def write_roi_crops(folder: Path, frame, rois) -> None:
    for roi in rois:
        write_png(folder / f"frame{frame.index:06d}_roi{roi.rank}.png", roi_crop(frame.color, roi))


@register_exporter
class RoiCropsExporter(Exporter):
    """Options: every (frames between crop sets, by frame index; 0 = the last frame only; default 30), path."""

    name = "rois"

    def __init__(self, ctx: ExportContext) -> None:
        super().__init__(ctx)
        self.rel = ctx.file_name("rois").rstrip("/")
        self.every = int(ctx.options.get("every", 30))
        self.folder = ctx.out_dir / self.rel
        self.folder.mkdir(parents=True, exist_ok=True)
        self._last = None

    def write(self, result) -> None:
        if self.every and result.frame.index % self.every == 0:
            write_roi_crops(self.folder, result.frame, result.rois)
        self._last = result

    def close(self, summary: dict) -> list[str]:
        if self._last is not None:
            write_roi_crops(self.folder, self._last.frame, self._last.rois)
        return [self.rel + "/"]
