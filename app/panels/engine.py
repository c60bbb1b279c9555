"""The "Engine" folder: the four thesis parameters as sliders, and the engine's modes."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.state.params import param_spec
from hpt4m.errors import HPT4MError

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
        models = wb.model_choices()
        model = gui.add_dropdown("Model", options=models, initial_value=models[0],
                                 hint="ONNX classifier: static/models, server.models_dir and server.output_dir "
                                      "(train-ooi --out); choosing one switches the classifier to it at once")
        refresh = gui.add_button("Refresh models", hint="look for models trained since the page opened")
        handles["thermal.motion_weighting"] = gui.add_checkbox(
            "Head-motion weighting", initial_value=wb.live.get("thermal.motion_weighting"),
            hint=param_spec("thermal.motion_weighting").doc)

    for path, handle in handles.items():
        def on_update(event, path=path, handle=handle) -> None:
            if event.client is None:  # set from Python (another client's change echoed): do not loop back
                return
            wb.set_param(path, handle.value)

        handle.on_update(on_update)

    @model.on_update
    def _(event) -> None:
        if event.client is None:
            return
        try:
            wb.use_model(model.value)
        except HPT4MError as e:
            if wb.message is not None:
                wb.message.content = f"**model rejected:** {e}"

    @refresh.on_click
    def _(_) -> None:
        current = model.value
        model.options = wb.model_choices()
        if current in model.options:
            model.value = current

    def show(path: str, value) -> None:  # every accepted change, whoever made it, shows in every client
        if path in handles:
            handles[path].value = value

    wb.live.on_change(show)
