"""The "Playback" folder: source picker, play/pause, step, speed, frame slider, loop; LIVE for live sources.

The frame slider seeks once it settles (a drag or typed number applies when it stops, not at every step),
and playback does not move it while someone is using it. Frames are numbered from 1 in the slider and the
position line alike (frame 755 of 1200 is the one the slider shows as 755)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from hpt4m.errors import HPT4MError
from hpt4m_app.panels.common import ReadOnlyTwin
from hpt4m_app.state.settle import Settle

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost


class PlaybackPanel:
    def __init__(self, host: "PanelHost", gui, gated: list) -> None:
        self.session = session = host.session
        self.host = host
        with gui.add_folder("Playback"):
            choices = session.source_choices()
            self.source = gui.add_dropdown("Source", options=choices, initial_value=session.source_uri)
            self.position = gui.add_html("")
            self.play = gui.add_button("Pause", icon=None)
            self.step = gui.add_button("Step")
            self.speed = gui.add_slider("Speed (x)", min=0.25, max=4.0, step=0.25, initial_value=1.0)
            self.speed_twin = ReadOnlyTwin(gui, self.speed, "Speed", "x")
            self.frame = gui.add_slider("Frame", min=1, max=2, step=1, initial_value=1)
            self.frame_twin = ReadOnlyTwin(gui, self.frame, "Frame")
            self.loop = gui.add_checkbox("Loop", initial_value=session.playback.loop)
        gated.extend((self.source, self.play, self.step, self.speed, self.speed_twin, self.frame, self.frame_twin,
                      self.loop))
        self._seek = Settle(lambda value, cid: session.seek(int(value) - 1, who=host.who(cid)), delay_s=0.35)
        self._speed = Settle(lambda value, cid: session.playback.set_speed(value))
        self._configure()

        @self.source.on_update
        def _(event) -> None:
            if self.source.value == session.source_uri or not host.allowed(event, "Source"):
                self.source.value = session.source_uri
                return
            try:
                session.switch_source(self.source.value, who=host.who(event.client.client_id))
            except HPT4MError as e:  # a value the dropdown never offered (a hand-made client): refused and logged
                self.source.value = session.source_uri
                event.client.add_notification("Source refused", str(e), color="red", auto_close_seconds=8.0)

        @self.play.on_click
        def _(event) -> None:
            if host.allowed(event, "Play/Pause"):
                pb = session.playback
                pb.pause() if pb.playing else pb.play()
                self.play.label = "Pause" if pb.playing else "Play"

        @self.step.on_click
        def _(event) -> None:
            if host.allowed(event, "Step"):
                session.playback.step()

        @self.speed.on_update
        def _(event) -> None:
            if event.client is None:
                return
            if host.allowed(event, "Speed") and self._in_range(event, self.speed, "Speed"):
                self._speed.push(self.speed.value, event.client.client_id)
            else:
                self.speed.value = session.playback.speed

        @self.frame.on_update
        def _(event) -> None:
            if event.client is None:  # the slider following playback must not seek
                return
            if host.allowed(event, "Frame") and self._in_range(event, self.frame, "Frame"):
                self._seek.push(self.frame.value, event.client.client_id)

        @self.loop.on_update
        def _(event) -> None:
            if host.allowed(event, "Loop"):
                session.playback.loop = bool(self.loop.value)
            elif event.client is not None:
                self.loop.value = session.playback.loop

    def _in_range(self, event, slider, label: str) -> bool:
        """A slider's value from a client inside the slider's own range: viser passes on whatever a client sends
        (a hand-made one may send 99, NaN or a string), so a value the slider cannot show is refused and logged."""
        value = slider.value
        ok = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
              and slider.min <= value <= slider.max)
        if not ok:
            why = f"outside {slider.min:g}..{slider.max:g}" if isinstance(value, (int, float)) else "not a number"
            self.session.refused(self.host.who(event.client.client_id), f"{label} = {value!r}", why)
            event.client.add_notification(f"{label} refused", f"{value!r}: {why}", color="red",
                                          auto_close_seconds=8.0)
        return ok

    def _configure(self) -> None:
        """Fit the controls to the current source (after a switch)."""
        pb = self.session.playback
        finite = not pb.is_live
        for h in (self.play, self.step, self.loop):
            h.visible = finite
        self.speed_twin.set_applicable(finite)  # the slider, or a viewer's text in its place
        self.frame_twin.set_applicable(finite and pb.seekable)
        if finite:
            self.frame.max = max(2, pb.frame_count or 1)
        self._shown_source = self.session.source_uri
        if self.source.value != self.session.source_uri:
            self.source.value = self.session.source_uri

    def update(self, frame_index: int) -> None:
        pb = self.session.playback
        if self._shown_source != self.session.source_uri:
            self._configure()
        if pb.is_live:
            self.position.content = f"<b>LIVE</b> · frame {frame_index}"
            return
        self.position.content = (f"frame <b>{frame_index + 1}</b> / {pb.frame_count}"
                                 + (self._rate_text() if pb.playing else " · paused"))
        label = "Pause" if pb.playing else "Play"
        if self.play.label != label:
            self.play.label = label
        if self.speed.value != pb.speed and not self._speed.editing:  # another page's change shows here too
            self.speed.value = pb.speed
        if self.frame_twin.applicable and self.frame.value != frame_index + 1 and not self._seek.editing:
            self.frame.value = frame_index + 1


    def _rate_text(self) -> str:
        """' · 0.4x real time (12 of 30 fps)' when the engine plays slower than the Speed asks (a slow simulator
        render, say): Speed 1x is then not real time, and the page says so."""
        pb, fps = self.session.playback, self.session.engine_fps
        wanted = pb.fps * pb.speed
        if fps <= 0 or fps >= 0.9 * wanted:
            return ""
        return (f" · <b style='color:#e8590c'>{fps / pb.fps:.2g}x real time</b> ({fps:.0f} of {wanted:.0f} fps"
                f"{'' if pb.speed == 1 else f' at {pb.speed:g}x'})")


def build(host: "PanelHost", gui, gated: list) -> PlaybackPanel:
    return PlaybackPanel(host, gui, gated)
