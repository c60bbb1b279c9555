"""The "Actions" folder: reset map, snapshot, record, save config, capture the ROI crop for training."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hpt4m.errors import HPT4MError
from hpt4m_app import actions

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost


def build(host: "PanelHost", gui, gated: list) -> None:
    session = host.session
    with gui.add_folder("Actions"):
        reset = gui.add_button("Reset map")
        snapshot = gui.add_button("Save snapshot")
        record = gui.add_button("Start recording")
        save_cfg = gui.add_button("Save parameters as config")
        cls_name = gui.add_text("Class name", initial_value="red_ball")
        capture = gui.add_button("Capture ROI crop")
        message = gui.add_markdown("")
    gated.extend((reset, snapshot, record, save_cfg, cls_name, capture))

    def run(what: str, fn, event, *, log: bool = False) -> None:
        """An action a client asked for: refused for a viewer; its outcome shown on that client's page (and, with
        log, in the system messages, naming the client: the actions that write files the session does not log)."""
        if not host.allowed(event, what):
            return
        try:
            out = fn()
        except HPT4MError as e:
            message.content = f"**{what} failed:** {e}"
            if log:
                session.refused(host.who(event.client.client_id), what, str(e))
            return
        message.content = f"{what}: `{out}`" if out else what
        if log:
            session.events.add(session.now(), "system", f"{host.who(event.client.client_id)}: {what}"
                               + (f": {out}" if out else ""))

    @reset.on_click
    def _(_e) -> None:
        run("map reset", session.reset_map, _e)

    @snapshot.on_click
    def _(_e) -> None:
        run("snapshot saved", lambda: actions.save_snapshot(session, host.render), _e, log=True)

    @record.on_click
    def _(_e) -> None:
        if session.recording_dir is None:
            run("recording to", session.start_recording, _e)
        else:
            run("recording saved", session.stop_recording, _e)
        record.label = "Stop recording" if session.recording_dir is not None else "Start recording"

    @save_cfg.on_click
    def _(_e) -> None:
        run("config saved (load with --config)", lambda: actions.save_config(session), _e, log=True)

    @capture.on_click
    def _(_e) -> None:
        run("crop saved", lambda: actions.capture_roi(session, cls_name.value), _e, log=True)
