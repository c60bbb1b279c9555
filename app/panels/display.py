"""The "Display" folder: cloud colouring, point size, decimation, layer toggles."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.scene import LAYERS, LAYERS_OFF
from app.state.colouring import COLOR_MODES
from app.state.params import param_spec

if TYPE_CHECKING:
    from app.workbench import Workbench


def build(wb: "Workbench") -> None:
    gui = wb.server.gui
    with gui.add_folder("Display", expand_by_default=False):
        colouring = gui.add_dropdown("Colouring", options=COLOR_MODES, initial_value=wb.live.get("server.color_mode"))
        ps = param_spec("server.point_size")
        point_size = gui.add_slider("Point size (m)", min=ps.min, max=0.05, step=0.001,
                                    initial_value=wb.live.get("server.point_size"))
        dec = param_spec("server.decimation")
        decimation = gui.add_slider("Decimation (px, 0 = auto)", min=dec.min, max=dec.max, step=1,
                                    initial_value=wb.live.get("server.decimation"))
        with gui.add_folder("Layers"):
            layers = {name: gui.add_checkbox(name, initial_value=name not in LAYERS_OFF) for name in LAYERS}

    for path, handle in (("server.color_mode", colouring), ("server.point_size", point_size),
                         ("server.decimation", decimation)):
        def on_update(event, path=path, handle=handle) -> None:
            if event.client is not None:
                wb.set_param(path, handle.value)

        handle.on_update(on_update)

    for name, handle in layers.items():
        @handle.on_update
        def _(event, name=name, handle=handle) -> None:
            wb.set_layer(name, handle.value)

    handles = {"server.color_mode": colouring, "server.point_size": point_size, "server.decimation": decimation}

    def show(path: str, value) -> None:
        if path in handles:
            handles[path].value = value

    wb.live.on_change(show)
