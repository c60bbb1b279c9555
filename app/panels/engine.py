"""The "Engine" folder: the four thesis parameters as sliders, and the engine's modes."""

from __future__ import annotations

from typing import TYPE_CHECKING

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
    "thermal.mode": "Map mode",
    "thermal.occlusion": "Occlusion",
    "ooi.classifier": "Classifier",
    "tracker.kind": "Tracker",  # choices: the tracker registry (hpt4m.tracking.tracker_names)
}


def slider_label(path: str) -> str:
    """'Heat rate (1/s)': the label a slider shows (and the browser tests look for)."""
    spec = param_spec(path)
    return f"{SLIDERS[path][0]} ({spec.unit})" if spec.unit else SLIDERS[path][0]


def build(wb: "Workbench") -> None:
    gui = wb.server.gui
    handles = {}
    with gui.add_folder("Engine"):
        for path, (_, step) in SLIDERS.items():
            spec = param_spec(path)
            handles[path] = gui.add_slider(slider_label(path), min=spec.min, max=spec.max, step=step,
                                           initial_value=wb.live.get(path), hint=spec.doc)
        for path, label in DROPDOWNS.items():
            spec = param_spec(path)
            handles[path] = gui.add_dropdown(label, options=spec.choices, initial_value=wb.live.get(path), hint=spec.doc)
        handles["thermal.motion_weighting"] = gui.add_checkbox(
            "Head-motion weighting", initial_value=wb.live.get("thermal.motion_weighting"),
            hint=param_spec("thermal.motion_weighting").doc)

    for path, handle in handles.items():
        def on_update(event, path=path, handle=handle) -> None:
            if event.client is None:  # set from Python (another client's change echoed): do not loop back
                return
            wb.set_param(path, handle.value)

        handle.on_update(on_update)

    def show(path: str, value) -> None:  # every accepted change, whoever made it, shows in every client
        if path in handles:
            handles[path].value = value

    wb.live.on_change(show)
