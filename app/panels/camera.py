"""The "Camera" folder: the colour frame with the thesis overlays, and the ROI crop with class scores per slice."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from app.state.colouring import draw_overlays
from app.state.views import View

if TYPE_CHECKING:
    from app.workbench import Workbench


class CameraPanel:
    def __init__(self, wb: "Workbench") -> None:
        gui = wb.server.gui
        with gui.add_folder("Camera"):
            self.color = gui.add_image(np.zeros((60, 80, 3), np.uint8), label="colour frame", format="jpeg",
                                       jpeg_quality=80)
            self.crop = gui.add_image(np.zeros((32, 32, 3), np.uint8), label="ROI crop", format="jpeg", visible=False)
            self.scores = gui.add_markdown("_no ROI yet_")

    def update(self, view: View) -> None:
        boxes = [(i.box_px, i.state, i.label) for i in view.instances if i.box_px is not None]
        boxes += [(r.box_px, "roi", "ROI") for r in view.rois if r.box_px is not None]
        image = draw_overlays(view.frame.color, boxes, view.discovered_text)
        self.color.image = view.track.draw(image) if view.track is not None else image  # the tracker's own marks
        roi = view.rois[0] if view.rois else None
        self.crop.visible = roi is not None
        if roi is not None:
            self.crop.image = roi.crop
        if view.search_scores:  # the newest slice search (it may lag the frame by its run time)
            lines = ["| slice | class scores |", "|---|---|"]
            for level, scores in sorted(view.search_scores.items(), key=lambda kv: -float(kv[0])):
                best = sorted(scores.items(), key=lambda kv: -kv[1])[:3]
                lines.append(f"| {level:g}% | " + ", ".join(f"{c} {s:.2f}" for c, s in best) + " |")
            self.scores.content = "\n".join(lines)
        elif roi is None:
            self.scores.content = "_no ROI yet_"


def build(wb: "Workbench") -> CameraPanel:
    return CameraPanel(wb)
