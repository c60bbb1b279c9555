"""The "Display" folder: cloud colouring, point size, decimation, layer toggles, and the legend."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hpt4m_app.panels.common import BoundControl, ParamForm, bind_all
from hpt4m_app.scene import LAYERS, LAYERS_OFF
from hpt4m_app.state.coloring import ALERT_COLOR, COLOR_MODES, HEAT_COLOR_MODES, SLICE_COLOR, heat_palette
from hpt4m_app.state.params import param_spec
from hpt4m.ooi.instance_map import STATE_COLORS

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost
    from hpt4m_app.state.views import View


def _hex(rgb) -> str:
    return "#%02x%02x%02x" % tuple(int(c) for c in rgb)


def legend_html() -> str:
    """The palette as a gradient bar (cold to hot) and a swatch per box state, slice and alert."""
    stops = ", ".join(_hex(c) for c in heat_palette(np.linspace(0.0, 1.0, 9)))
    swatch = ("<span style='display:inline-block;width:0.9em;height:0.9em;border:2px solid {c};"
              "background:{bg};vertical-align:middle;margin-right:3px'></span>{t}")
    items = [swatch.format(c=_hex(STATE_COLORS[s]), bg="transparent", t=s) for s in ("current", "discovered", "undiscovered")
             if s in STATE_COLORS]
    items.append(swatch.format(c="#ffffff", bg="transparent", t="ROI").replace("#ffffff", "#adb5bd"))
    items.append(swatch.format(c=_hex(SLICE_COLOR), bg=_hex(SLICE_COLOR), t="gradient slice"))
    items.append(swatch.format(c=_hex(ALERT_COLOR), bg=_hex(ALERT_COLOR), t="left undiscovered"))
    return (f"<div id='legend' style='font-size:0.8em'><div>heat (attention)</div>"
            f"<div style='height:10px;border-radius:3px;background:linear-gradient(to right, {stops})'></div>"
            f"<div style='display:flex;justify-content:space-between;color:#868e96'><span>cold</span><span>hot</span></div>"
            f"<div style='line-height:1.7'>{' &nbsp;'.join(items)}</div></div>")


class HeatColorChoice:
    """The Display folder's "Heat colour" (server.heat_color): hidden until a frame has several people's heat
    layers, so that a one-person page stays as it was (the choice would do nothing there)."""

    def __init__(self, control: BoundControl) -> None:
        self.control = control

    def update(self, view: "View") -> None:
        if view.map_layers is not None and not self.control.handle.visible and not self.control.closed:
            self.control.handle.visible = True


def build(host: "PanelHost", gui, gated: list, unbind: list) -> tuple[dict, HeatColorChoice]:
    """The folders on one client's page; returns its layer checkboxes (name -> handle) and the heat colour choice."""
    live = host.session.live
    with gui.add_folder("Legend"):
        gui.add_html(legend_html())
    controls: dict[str, BoundControl] = {}
    with gui.add_folder("Display", expand_by_default=False):
        h = gui.add_dropdown("Colouring", options=COLOR_MODES, initial_value=live.get("server.color_mode"))
        controls["server.color_mode"] = BoundControl(host, gui, "server.color_mode", h, "Colouring", gated=gated)
        h = gui.add_dropdown("Heat colour", options=HEAT_COLOR_MODES, initial_value=live.get("server.heat_color"),
                             visible=False, hint="Several people: the heat palette, or each voxel in the colour of "
                             "the person whose heat is highest there (dimmer where cooler).")
        controls["server.heat_color"] = heat = BoundControl(host, gui, "server.heat_color", h, "Heat colour",
                                                            gated=gated)
        with ParamForm(host, gui, "Points", gated) as form:  # typed numbers: applied on Apply or Enter
            ps = param_spec("server.point_size")
            controls["server.point_size"] = form.slider(
                "server.point_size", "Point size", unit="m", shown_label="Point size (m)", min=ps.min, max=0.05,
                step=0.001, initial_value=live.get("server.point_size"))
            dec = param_spec("server.decimation")
            controls["server.decimation"] = form.slider(
                "server.decimation", "Decimation", unit="px", shown_label="Decimation (px, 0 = auto)", min=dec.min,
                max=dec.max, step=1, initial_value=live.get("server.decimation"))
        with gui.add_folder("Layers"):
            layers = {name: gui.add_checkbox(name, initial_value=host.scene.layers.get(name, name not in LAYERS_OFF))
                      for name in LAYERS}
    unbind.append(bind_all(host, controls))

    gated.extend(layers.values())  # one scene for every client: a layer toggled is toggled on every page
    for name, handle in layers.items():
        @handle.on_update
        def _(event, name=name, handle=handle) -> None:
            if not host.allowed(event, f"Layer {name}"):
                if event.client is not None:
                    handle.value = host.scene.layers[name]
                return
            host.set_layer(name, handle.value, client_id=event.client.client_id)
    return layers, HeatColorChoice(heat)
