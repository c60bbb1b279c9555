"""The "Engine" folder: the four thesis parameters as sliders, and the engine's modes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hpt4m_app.panels.common import BoundControl, bind_all
from hpt4m_app.state.params import param_spec
from hpt4m.errors import HPT4MError

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost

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


def build(host: "PanelHost", gui, gated: list, unbind: list) -> Any:
    """The folder on one client's page; returns the markdown line that reports a rejected model."""
    session = host.session
    controls: dict[str, BoundControl] = {}
    with gui.add_folder("Engine"):
        for path, (_, step) in SLIDERS.items():
            spec = param_spec(path)
            h = gui.add_slider(slider_label(path), min=spec.min, max=spec.max, step=step,
                               initial_value=session.live.get(path), hint=spec.doc)
            controls[path] = BoundControl(host, gui, path, h, SLIDERS[path][0], settle=True, gated=gated)
        for path, label in DROPDOWNS.items():
            spec = param_spec(path)
            h = gui.add_dropdown(label, options=spec.choices, initial_value=session.live.get(path), hint=spec.doc)
            controls[path] = BoundControl(host, gui, path, h, label, settle=False, gated=gated)
        models = session.model_choices()
        model = gui.add_dropdown("Model", options=models, initial_value=models[0],
                                 hint="ONNX classifier: static/models, server.models_dir and server.output_dir "
                                      "(train-ooi --out); choosing one switches the classifier to it at once")
        refresh = gui.add_button("Refresh models", hint="look for models trained since the page opened")
        h = gui.add_checkbox("Head-motion weighting", initial_value=session.live.get("thermal.motion_weighting"),
                             hint=param_spec("thermal.motion_weighting").doc)
        controls["thermal.motion_weighting"] = BoundControl(host, gui, "thermal.motion_weighting", h,
                                                            "Head-motion weighting", settle=False, gated=gated)
        message = gui.add_markdown("")
    unbind.append(bind_all(host, controls))
    gated.append(model)

    @model.on_update
    def _(event) -> None:
        if not host.allowed(event, "Model"):
            return
        try:
            session.use_model(model.value)
            message.content = ""
        except HPT4MError as e:
            message.content = f"**model rejected:** {e}"

    @refresh.on_click
    def _(_) -> None:
        current = model.value
        model.options = session.model_choices()
        if current in model.options:
            model.value = current

    return message
