"""The "Engine" folder: the four thesis parameters as sliders, and the engine's modes."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.panels.common import BoundControl, bind_all
from app.state.params import param_spec

if TYPE_CHECKING:
    from app.workbench import Workbench

SLIDERS = {  # config path -> (label, step)
    "thermal.heat_rate": ("Heat rate", 0.01),
    "thermal.cool_rate": ("Cool rate", 0.01),
    "thermal.envelope_diameter": ("Envelope diameter", 0.01),
    "thermal.slice_percent": ("Gradient slice", 1.0),
}
DROPDOWNS = {
    "tracker.kind": "Tracker",
    "thermal.mode": "Map mode",
    "thermal.occlusion": "Occlusion",
    "ooi.classifier": "Classifier",
    "tracker.kind": "Tracker",  # choices: the tracker registry (hpt4m.tracking.tracker_names)
}


def slider_label(path: str) -> str:
    """'Heat rate (1/s)': the label a slider shows (and the browser tests look for)."""
    spec = param_spec(path)
    return f"{SLIDERS[path][0]} ({spec.unit})" if spec.unit else SLIDERS[path][0]


def build(wb: "Workbench") -> dict[str, BoundControl]:
    gui = wb.server.gui
    controls: dict[str, BoundControl] = {}
    with gui.add_folder("Engine"):
        for path, (_, step) in SLIDERS.items():
            spec = param_spec(path)
            h = gui.add_slider(slider_label(path), min=spec.min, max=spec.max, step=step,
                               initial_value=wb.live.get(path), hint=spec.doc)
            controls[path] = BoundControl(wb, path, h, SLIDERS[path][0], settle=True)
        for path, label in DROPDOWNS.items():
            spec = param_spec(path)
            h = gui.add_dropdown(label, options=spec.choices, initial_value=wb.live.get(path), hint=spec.doc)
            controls[path] = BoundControl(wb, path, h, label, settle=False)
        h = gui.add_checkbox("Head-motion weighting", initial_value=wb.live.get("thermal.motion_weighting"),
                             hint=param_spec("thermal.motion_weighting").doc)
        controls["thermal.motion_weighting"] = BoundControl(wb, "thermal.motion_weighting", h, "Head-motion weighting",
                                                            settle=False)
    bind_all(wb, controls)
    return controls
