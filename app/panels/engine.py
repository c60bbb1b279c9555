"""The "Engine" folder: the four thesis parameters as sliders in a form (applied on Apply or Enter, see
panels.common), and the engine's modes (applied at once)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hpt4m_app.panels.common import BoundControl, ParamForm, bind_all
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


MODEL_HELP = ("ONNX classifier: static/models, server.models_dir and server.output_dir (train-ooi --out); "
              "choosing one switches the classifier to it at once. Refresh models looks for models trained since "
              "the page opened.")


def help_text() -> str:
    """What each control of the folder does (the schema's docs), as text in a folder of its own.

    Not viser's hint= tooltips: each opens 15rem wide over the controls around it, and on a slow page it was
    seen staying up over them; text in a collapsed folder covers nothing."""
    lines = [f"- **{slider_label(p)}**: {param_spec(p).doc}" for p in SLIDERS]
    lines += [f"- **{label}**: {param_spec(p).doc}" for p, label in DROPDOWNS.items()]
    lines += [f"- **Model**: {MODEL_HELP}",
              f"- **Head-motion weighting**: {param_spec('thermal.motion_weighting').doc}",
              "- Typed or dragged parameters apply on **Apply** (or Enter in a box); until then they show as "
              "_typed, not applied_."]
    return "\n".join(lines)


def build(host: "PanelHost", gui, gated: list, unbind: list) -> Any:
    """The folder on one client's page; returns the markdown line that reports a rejected model."""
    session = host.session
    controls: dict[str, BoundControl] = {}
    with gui.add_folder("Engine"):
        with ParamForm(host, gui, "Thermal parameters", gated) as form:
            for path, (_, step) in SLIDERS.items():
                spec = param_spec(path)
                controls[path] = form.slider(path, SLIDERS[path][0], unit=spec.unit, shown_label=slider_label(path),
                                             min=spec.min, max=spec.max, step=step,
                                             initial_value=session.live.get(path))
        for path, label in DROPDOWNS.items():
            spec = param_spec(path)
            h = gui.add_dropdown(label, options=spec.choices, initial_value=session.live.get(path))
            controls[path] = BoundControl(host, gui, path, h, label, gated=gated)
        models = session.model_choices()
        model = gui.add_dropdown("Model", options=models, initial_value=models[0])
        refresh = gui.add_button("Refresh models")
        h = gui.add_checkbox("Head-motion weighting", initial_value=session.live.get("thermal.motion_weighting"))
        controls["thermal.motion_weighting"] = BoundControl(host, gui, "thermal.motion_weighting", h,
                                                            "Head-motion weighting", gated=gated)
        message = gui.add_markdown("")
        with gui.add_folder("About these controls", expand_by_default=False):
            gui.add_markdown(help_text())
    unbind.append(bind_all(host, controls))
    gated.append(model)

    @model.on_update
    def _(event) -> None:
        if not host.allowed(event, "Model"):
            return
        try:
            session.use_model(model.value, who=host.who(event.client.client_id))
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
