"""The "Playback" folder: source picker, play/pause, step, speed, frame slider, loop; LIVE for live sources."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from app.workbench import Workbench


class PlaybackPanel:
    def __init__(self, wb: "Workbench") -> None:
        self.wb = wb
        gui = wb.server.gui
        with gui.add_folder("Playback"):
            choices = wb.source_choices()
            self.source = gui.add_dropdown("Source", options=choices, initial_value=wb.source_uri)
            self.position = gui.add_markdown("")
            self.play = gui.add_button("Pause", icon=None)
            self.step = gui.add_button("Step")
            self.speed = gui.add_slider("Speed (x)", min=0.25, max=4.0, step=0.25, initial_value=1.0)
            self.frame = gui.add_slider("Frame", min=0, max=1, step=1, initial_value=0)
            self.loop = gui.add_checkbox("Loop", initial_value=True)
        self._configure()

        @self.source.on_update
        def _(event) -> None:
            if event.client is not None and self.source.value != wb.source_uri:
                wb.switch_source(self.source.value)

        @self.play.on_click
        def _(_) -> None:
            pb = wb.playback
            pb.pause() if pb.playing else pb.play()

        @self.step.on_click
        def _(_) -> None:
            wb.playback.step()

        @self.speed.on_update
        def _(event) -> None:
            if event.client is not None:
                wb.playback.set_speed(self.speed.value)

        @self.frame.on_update
        def _(event) -> None:
            if event.client is not None:  # the slider following playback must not seek
                wb.playback.seek(int(self.frame.value))

        @self.loop.on_update
        def _(event) -> None:
            wb.playback.loop = bool(self.loop.value)

    def _configure(self) -> None:
        """Fit the controls to the current source (after a switch)."""
        pb = self.wb.playback
        finite = not pb.is_live
        for h in (self.play, self.step, self.speed, self.loop):
            h.visible = finite
        self.frame.visible = finite and pb.seekable
        if finite:
            self.frame.max = max(1, (pb.frame_count or 1) - 1)
        self._shown_source = self.wb.source_uri
        if self.source.value != self.wb.source_uri:
            self.source.value = self.wb.source_uri

    def update(self, frame_index: int) -> None:
        pb = self.wb.playback
        if self._shown_source != self.wb.source_uri:
            self._configure()
        if pb.is_live:
            self.position.content = f"**LIVE** · frame {frame_index}"
            return
        self.position.content = f"frame **{frame_index + 1}** / {pb.frame_count}" + ("" if pb.playing else " · paused")
        self.play.label = "Pause" if pb.playing else "Play"
        if self.frame.visible and self.frame.value != frame_index:
            self.frame.value = frame_index


def build(wb: "Workbench") -> PlaybackPanel:
    return PlaybackPanel(wb)
