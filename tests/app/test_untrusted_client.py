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
