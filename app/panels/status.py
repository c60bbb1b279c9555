"""The "Status" folder: rates and per-stage timings, the tracker's state, the OOI, the events log, the yaw plot."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import viser.uplot as uplot

from app.state.views import View

if TYPE_CHECKING:
    from app.workbench import Workbench


class StatusPanel:
    def __init__(self, wb: "Workbench") -> None:
        self.wb = wb
        gui = wb.server.gui
        with gui.add_folder("Status"):
            self.text = gui.add_markdown("starting…")
            self.plot = gui.add_uplot(
                data=(np.array([-1.0, 0.0]), np.array([np.nan, np.nan]), np.array([np.nan, np.nan])),
                series=(uplot.Series(label="t (s)"),
                        uplot.Series(label="tracked yaw (deg)", stroke="#e8590c", width=2),
                        uplot.Series(label="true yaw (deg)", stroke="#1c7ed6", width=1, dash=[4, 4])),
                scales={"x": uplot.Scale(time=False), "y": uplot.Scale(range=(-180, 180))},
                title="head yaw", aspect=2.0,
            )
        with gui.add_folder("Events"):
            self.events = gui.add_markdown("_no events yet_")

    def update(self, view: View, *, plot: bool = True) -> None:
        """plot: also the yaw plot (False while paused: its data have not changed)."""
        wb = self.wb
        track = "  \n".join(view.track.status_lines()) if view.track is not None else "no pose: no engine result yet"
        stages = " · ".join(f"{k} {v:.1f}" for k, v in view.timings_ms.items()) or "—"
        if view.ooi_type:
            ooi = (f"OOI **{view.ooi_type}** · evidence {view.ooi_evidence:.2f} ({view.ooi_dwells} dwell{'' if view.ooi_dwells == 1 else 's'}) · "
                   f"{view.discovered_text or 'no instances yet'}")
        else:
            ooi = "OOI: _type not known yet_"
        if view.coverage_percent is not None:
            ooi += f" · gaze coverage {view.coverage_percent:.0f}%"
        if view.alert:
            ooi += "  \n⚠️ **subject left with objects undiscovered**"
        engine = "" if wb.engine is not None else " · _engine not loaded: raw cloud_"
        if wb.disconnected is not None:
            engine += (f"  \n**camera disconnected:** {wb.disconnected}  \nreconnecting every "
                       f"{wb.live.config().server.reconnect_interval:g} s; the map and OOIs are kept")
        self.text.content = (
            f"engine **{wb.engine_fps:.1f}** fps · browser **{wb.update_rate:.1f}** updates/s · "
            f"{wb.scene.points_shown:,} points{engine}  \n"
            f"stages (ms): {stages}  \n{track}  \n{ooi}"
        )
        t, tracked, truth = wb.yaw.arrays()
        if plot and len(t) >= 2:
            self.plot.data = (t, tracked, truth)
        self.events.content = wb.events.as_markdown()


def build(wb: "Workbench") -> StatusPanel:
    return StatusPanel(wb)
