"""The "Camera" folder: the colour frame with the thesis overlays, and the ROI crop with class scores per slice."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hpt4m_app.state.coloring import draw_overlays
from hpt4m_app.state.views import View

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost


class CameraPanel:
    def __init__(self, host: "PanelHost", gui) -> None:
        self.live = host.session.live
        with gui.add_folder("Camera"):
            self.color = gui.add_image(np.zeros((60, 80, 3), np.uint8), label="colour frame", format="jpeg",
                                       jpeg_quality=80)
            # always shown (grey until an ROI exists), so the table below does not jump
            self.crop = gui.add_image(np.full((32, 32, 3), 200, np.uint8), label="ROI crop", format="jpeg")
            self.scores = gui.add_markdown("_no ROI yet_")

    def update(self, view: View) -> None:
        boxes = [(i.box_px, i.state, i.label) for i in view.instances if i.box_px is not None]
        boxes += [(r.box_px, "roi", f"ROI {view.slice_percent:g}%") for r in view.rois if r.box_px is not None]
        color = view.frame.color if view.track is None else view.track.draw(view.frame.color.copy())  # the tracker's marks
        self.color.image = readable_overlays(color, boxes, view.discovered_text)
        roi = view.rois[0] if view.rois else None
        if roi is not None:
            self.crop.image = roi.crop
        classifier = self.live.get("ooi.classifier")
        model = Path(self.live.get("ooi.model")).name if classifier == "onnx" else None
        self.scores.content = slice_table(view, classifier, model)


READABLE_WIDTH = 640  # px: smaller frames are enlarged before the labels are drawn, so the text stays legible


def readable_overlays(color: np.ndarray, boxes: list, text: str) -> np.ndarray:
    """draw_overlays on the frame enlarged to READABLE_WIDTH (nearest pixels), the boxes scaled with it."""
    import cv2

    k = max(1, int(np.ceil(READABLE_WIDTH / color.shape[1])))
    if k > 1:
        color = cv2.resize(color, (color.shape[1] * k, color.shape[0] * k), interpolation=cv2.INTER_NEAREST)
        boxes = [(tuple(int(x) * k for x in b), state, label) for b, state, label in boxes]
    return draw_overlays(color, boxes, text)


def slice_table(view: View, classifier: str, model: str | None = None) -> str:
    """The gradient slice at the slider's level (its ROIs, voxels) and the newest slice search's class scores
    per level (it may lag the frame by its run time), the row nearest the slider's level marked; the header
    names the classifier, and the ONNX model's file (one trained from the workbench's crops is picked by file)."""
    level = view.slice_percent
    n_vox = 0 if view.slice_points is None else len(view.slice_points)
    head = (f"**slider slice {level:g}%**: {len(view.rois)} ROI{'' if len(view.rois) == 1 else 's'}, "
            f"{n_vox} voxels · classifier `{classifier}`" + (f" (`{model}`)" if model else ""))
    if not view.search_scores:
        return head + ("  \n_no slice search yet_" if view.rois else "  \n_no ROI yet_")
    levels = sorted(view.search_scores, key=lambda lv: -float(lv))
    nearest = min(levels, key=lambda lv: abs(float(lv) - level))
    lines = [head, "", "| slice | class scores |", "|---|---|"]
    for lv in levels:
        best = sorted(view.search_scores[lv].items(), key=lambda kv: -kv[1])[:3]
        mark = " **< slider**" if lv == nearest else ""
        lines.append(f"| {lv:g}%{mark} | " + ", ".join(f"{c} {s:.2f}" for c, s in best) + " |")
    return "\n".join(lines)


def build(host: "PanelHost", gui) -> CameraPanel:
    return CameraPanel(host, gui)
