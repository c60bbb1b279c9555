"""The "Actions" folder: reset map, snapshot, record, save config, capture the ROI crop for training."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hpt4m.errors import HPT4MError

if TYPE_CHECKING:
    from hpt4m_app.workbench import Workbench


def build(wb: "Workbench") -> None:
    gui = wb.server.gui
    with gui.add_folder("Actions"):
        reset = gui.add_button("Reset map")
        snapshot = gui.add_button("Save snapshot")
        record = gui.add_button("Start recording")
        save_cfg = gui.add_button("Save parameters as config")
        cls_name = gui.add_text("Class name", initial_value="red_ball")
        capture = gui.add_button("Capture ROI crop")
        wb.message = gui.add_markdown("")
    wb.gate(reset, snapshot, record, save_cfg, cls_name, capture)

    def run(what: str, fn, event=None) -> None:
        if event is not None and event.client is not None and not wb.allowed(event, what):  # Python calls pass
            return
        try:
            out = fn()
        except HPT4MError as e:
            wb.message.content = f"**{what} failed:** {e}"
            return
        wb.message.content = f"{what}: `{out}`" if out else what

    @reset.on_click
    def _(_e) -> None:
        run("map reset", wb.reset_map, _e)

    @snapshot.on_click
    def _(_e) -> None:
        run("snapshot saved", wb.save_snapshot, _e)

    @record.on_click
    def _(_e) -> None:
        if wb.recording_dir is None:
            run("recording to", wb.start_recording, _e)
        else:
            run("recording saved", wb.stop_recording, _e)
        record.label = "Stop recording" if wb.recording_dir is not None else "Start recording"

    @save_cfg.on_click
    def _(_e) -> None:
        run("config saved (load with --config)", wb.save_config, _e)

    @capture.on_click
    def _(_e) -> None:
        run("crop saved", lambda: wb.capture_roi(cls_name.value), _e)
