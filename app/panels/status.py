"""The "Status" folder (rates, stage timings, the tracker's state, the OOI, the yaw plot) and the "Events" folder
(trial events by run, system messages apart). Both keep a fixed height, so the controls below never move."""

from __future__ import annotations

import html
import re
from typing import TYPE_CHECKING

import numpy as np
import viser.uplot as uplot

from hpt4m_app.state.events import scroll_box
from hpt4m_app.state.views import View

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost

STATUS_HEIGHT = 150  # px: eight lines of status text (the tracker's detail takes two or three)
LINE_PX = 17  # one event line


def md_to_html(line: str) -> str:
    """One markdown status line (**bold**, _italic_) as HTML, for the fixed-height status box."""
    text = html.escape(line)
    text = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", text)
    return re.sub(r"(?<![\w])_(.+?)_(?![\w])", r"<i>\1</i>", text)


class StatusPanel:
    def __init__(self, host: "PanelHost", gui) -> None:
        self.host = host
        self.session = session = host.session
        lines = session.live.config().server.events_shown
        with gui.add_folder("Status"):
            self.text = gui.add_html(self._box("starting…"))
            self.plot = gui.add_uplot(
                data=(np.array([-1.0, 0.0]), np.array([np.nan, np.nan]), np.array([np.nan, np.nan])),
                series=(uplot.Series(label="t (s)"),
                        uplot.Series(label="tracked", stroke="#e8590c", width=2),
                        uplot.Series(label="true", stroke="#1c7ed6", width=1, dash=[4, 4])),
                scales={"x": uplot.Scale(time=False)},  # y: uPlot's own range, the unwrapped yaw may pass +-180
                axes=(uplot.Axis(label="time to now (s)"), uplot.Axis(label="yaw (deg)")),  # unwrapped: may pass 180
                title="head yaw", aspect=2.0,
            )
        with gui.add_folder("Events"):
            self.trial = gui.add_html(scroll_box(session.events.as_html(), lines * LINE_PX, "events-trial"))
            gui.add_markdown("system messages")
            self.system = gui.add_html(scroll_box(session.events.as_html(system=True), 5 * LINE_PX, "events-system"))
        self._events_version = -1

    @staticmethod
    def _box(inner: str) -> str:
        return (f"<div id='status-text' style='height:{STATUS_HEIGHT}px;overflow:hidden;font-size:0.8em;"
                f"line-height:1.4'>{inner}</div>")

    def update(self, view: View, *, plot: bool = True) -> None:
        """plot: also the yaw plot (False while paused: its data have not changed)."""
        host, session = self.host, self.session
        track = ("<br>".join(md_to_html(line) for line in view.track.status_lines()) if view.track is not None
                 else "no pose: no engine result yet")
        stages = " · ".join(f"{k} {v:.1f}" for k, v in view.timings_ms.items()) or "—"
        if view.ooi_type:
            ooi = (f"OOI <b>{html.escape(view.ooi_type)}</b> · evidence {view.ooi_evidence:.2f} ({view.ooi_dwells} "
                   f"dwell{'' if view.ooi_dwells == 1 else 's'}) · {view.discovered_text or 'no instances yet'}")
        else:
            ooi = "OOI: <i>type not known yet</i>"
        if view.coverage_percent is not None:
            ooi += f" · gaze coverage {view.coverage_percent:.0f}%"
        if session.alert is not None:  # open until acknowledged, whatever playback did since
            ooi += "<br><b style='color:#c92a2a'>subject left with objects undiscovered</b>"
        engine = ""
        if session.disconnected is not None:
            engine += (f"<br><b style='color:#c92a2a'>camera disconnected:</b> {session.disconnected}<br>reconnecting "
                       f"every {session.live.config().server.reconnect_interval:g} s; the map and OOIs are kept")
        self.text.content = self._box(
            f"engine <b>{session.engine_fps:.1f}</b> fps · browser <b>{host.update_rate:.1f}</b> updates/s · "
            f"{host.scene.points_shown:,} points{engine}<br>stages (ms): {stages}<br>{track}<br>{ooi}")
        t, tracked, truth = host.yaw.arrays()
        if plot and len(t) >= 2:
            self.plot.data = (t, tracked, truth)
        self.update_events()

    def update_events(self) -> None:
        ev = self.session.events
        if ev.version == self._events_version:
            return
        self._events_version = ev.version
        lines = self.session.live.config().server.events_shown
        self.trial.content = scroll_box(ev.as_html(), lines * LINE_PX, "events-trial")
        self.system.content = scroll_box(ev.as_html(system=True), 5 * LINE_PX, "events-system")


def build(host: "PanelHost", gui) -> StatusPanel:
    return StatusPanel(host, gui)
