"""A viewer's changes, sent by a raw websocket client speaking viser's protocol (tests/faults/viser_wire.py), not by
a greyed browser control: the server refuses each (Workbench.allowed), tells that client, and applies nothing;
the controller's same change goes through."""

from __future__ import annotations

import time

from tests.app.conftest import running_workbench, wait_for
from tests.faults.viser_wire import RawViserClient


def refusals(client: RawViserClient) -> int:
    return sum(1 for m in client.messages
               if m.get("type") == "NotificationShowMessage" and m["props"].get("title") == "Read-only viewer")


def pump_until(clients, cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        for c in clients:
            c.pump(0.1)


def test_a_viewers_raw_changes_are_refused_and_nothing_is_applied(tmp_path):
    with running_workbench(tmp_path) as wb:
        port = wb.server.get_port()
        with RawViserClient(port) as controller, RawViserClient(port) as viewer:
            for c in (controller, viewer):
                c.wait_for_control("Map mode")
                c.wait_for_control("Start recording")
            wait_for(lambda: len(wb.server.get_clients()) == 2, 30, "both clients")
            live = wb.session.live
            mode, weighting = live.get("thermal.mode"), live.get("thermal.motion_weighting")
            assert mode == "thermal" and weighting is True
            viewer.send_update("Map mode", "accumulated")
            viewer.send_update("Head-motion weighting", False)
            viewer.send_update("Start recording", True)
            viewer.send_update("Reset map", True)
            pump_until([controller, viewer], lambda: refusals(viewer) >= 4, 30, "the viewer's four refusals")
            wb.session.wait(0.3)  # a frame or more later: an applied change would have reached the engine
            assert live.get("thermal.mode") == mode and live.get("thermal.motion_weighting") is weighting
            assert wb.session.recording_dir is None
            assert "thermal.mode" not in wb.session.applied and "thermal.motion_weighting" not in wb.session.applied
            assert not any(e.text.endswith("map reset") for e in wb.session.events.newest_first(system=True))
            assert refusals(controller) == 0
            # the controller's same change goes through (the refusal is the viewer's role, not a broken control)
            controller.send_update("Map mode", "accumulated")
            pump_until([controller, viewer], lambda: live.get("thermal.mode") == "accumulated", 30,
                       "the controller's change")
            wait_for(lambda: wb.session.applied.get("thermal.mode") == "accumulated", 30, "the engine to apply it")


def _apply_beside(client: RawViserClient, label: str) -> str:
    """The uuid of the Apply button in the same form as the control `label` (each form has its own Apply)."""
    form = client.controls[label]["container_uuid"]
    return next(m["uuid"] for m in client.messages if isinstance(m, dict) and m.get("type") == "GuiButtonMessage"
                and m["props"].get("label") == "Apply" and m.get("container_uuid") == form)


def test_values_the_ui_never_offered_are_refused_logged_and_write_nothing_outside(tmp_path):
    """The controller's own client, hand-made: a model path outside the listed folders, a class name that climbs
    out of the training folder, a source that was not offered, sliders out of range and NaN for numbers,
    a token that is not text. Each is refused and logged under the client's name; nothing is applied; nothing is
    written outside the configured folders; the page keeps working (a legal change goes through after)."""
    outside = tmp_path / "outside"
    outside.mkdir()
    with running_workbench(tmp_path) as wb:
        live, session = wb.session.live, wb.session
        with RawViserClient(wb.server.get_port()) as c:
            for label in ("Model", "Source", "Class name", "Heat rate (1/s)", "Speed (x)", "Control token"):
                c.wait_for_control(label)
            wait_for(lambda: len(wb.server.get_clients()) == 1, 30, "the client")
            model, source, heat = live.get("ooi.model"), session.source_uri, live.get("thermal.heat_rate")
            speed = session.playback.speed

            def refused(what: str) -> bool:
                c.pump(0.1)
                return any(what in e.text and "refused" in e.text for e in session.events.newest_first(system=True))

            c.send_update("Model", str(outside / "evil.onnx"))
            wait_for(lambda: refused("model"), 30, "the model refused")
            c.send_update("Source", "/etc")
            wait_for(lambda: refused("source"), 30, "the source refused")
            c.send_update("Heat rate (1/s)", 99.0)
            c.send_update(_apply_beside(c, "Heat rate (1/s)"), True)
            wait_for(lambda: refused("Heat rate = 99.0"), 30, "the heat rate refused")
            c.send_update("Heat rate (1/s)", float("nan"))
            c.send_update(_apply_beside(c, "Heat rate (1/s)"), True)
            wait_for(lambda: refused("Heat rate = nan"), 30, "NaN refused")
            c.send_update("Speed (x)", 99.0)
            wait_for(lambda: refused("Speed = 99.0"), 30, "the speed refused")
            # (Frame is not sent here: playback moves its slider on every browser update, so the callback may read
            # the frame shown instead of what was sent; a seek past the end is clamped to the last frame anyway.
            # Text for a number never reaches us: viser casts it to the slider's type and drops what does not cast.)
            c.send_update("Control token", {"not": "text"})
            c.send_update("Take control", True)
            c.send_update("Class name", "../../" + str(outside.name))
            c.send_update("Capture ROI crop", True)
            wait_for(lambda: refused("crop saved") or any(
                "crop saved" in e.text for e in session.events.newest_first(system=True)), 60, "the capture's outcome")
            session.wait(0.3)
            assert live.get("ooi.model") == model and session.source_uri == source
            assert live.get("thermal.heat_rate") == heat and session.playback.speed == speed
            assert "thermal.heat_rate" not in session.applied
            assert list(outside.iterdir()) == []  # nothing climbed out of the training folder
            written = [p for p in (tmp_path / "train").rglob("*") if p.is_file()]
            assert all(p.parent.name == "outside" for p in written)  # '../../outside' made a plain class folder
            assert wb.session.thread.is_alive()
            # the page still works: a legal value through the same form applies
            c.send_update("Heat rate (1/s)", 0.5)
            c.send_update(_apply_beside(c, "Heat rate (1/s)"), True)
            wait_for(lambda: (c.pump(0.1), live.get("thermal.heat_rate") == 0.5)[1], 30, "a legal change")
