"""The workbench's new state pieces without a browser: roles, settle-then-apply, the event log's runs and
streams, the unwrapped yaw, where the gaze ends, the snapshot's background."""

from __future__ import annotations

import threading

import numpy as np

from hpt4m_app.state.decimation import gaze_length
from hpt4m_app.state.events import EventLog
from hpt4m_app.state.history import unwrap_deg
from hpt4m_app.state.roles import Roles
from hpt4m_app.state.settle import Settle
from hpt4m_app.actions import over_background


def test_roles_first_controls_token_takes_over_and_control_passes_on():
    r = Roles(token="secret")
    assert r.connect(1) and not r.connect(2)
    assert r.may_control(1) and not r.may_control(2) and r.may_control(None)
    assert not r.claim(2, "wrong") and r.controller == 1
    assert r.claim(2, " secret ") and r.controller == 2
    assert r.disconnect(2) == 1  # the longest-connected one left takes over


def test_settle_applies_only_the_last_value():
    applied, done = [], threading.Event()
    s = Settle(lambda v, cid: (applied.append((v, cid)), done.set()), delay_s=0.2)
    for v in (0.0, 0.5):  # "0" then "0.5", typed in one go
        s.push(v, 7)
    assert s.editing
    assert done.wait(5.0)
    assert applied == [(0.5, 7)]


def test_event_log_runs_and_system_messages_apart():
    log = EventLog()
    log.new_run("source x")
    log.add(1.0, "discovery", "discovered a #1 (1/2)")
    log.add(1.5, "system", "client 3: Heat rate = 0.5")
    log.new_run("looped to the start")
    trial = log.newest_first()
    assert [e.kind for e in trial] == ["run", "discovery", "run"]
    assert [e.run for e in trial] == [2, 1, 1]
    assert [e.text for e in log.newest_first(system=True)] == ["client 3: Heat rate = 0.5"]
    html = log.as_html()
    assert html.index("run 2: looped") < html.index("discovered a #1") < html.index("run 1: source x")


def test_unwrap_keeps_the_yaw_continuous_across_180():
    deg = np.array([170.0, 179.0, -179.0, np.nan, -170.0])
    out = unwrap_deg(deg)
    assert np.allclose(out[[0, 1, 2, 4]], [170.0, 179.0, 181.0, 190.0]) and np.isnan(out[3])


def test_gaze_ends_at_the_first_surface_on_its_ray():
    T = np.eye(4)  # head at the origin, gaze along +x
    wall = np.array([[2.0, 0.0, 0.0], [3.0, 0.01, 0.0], [1.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    assert abs(gaze_length(T, wall, 4.0) - 2.0) < 1e-9
    # nothing ahead on the ray: it stops where it leaves the box of what the camera sees (x = 1), not in the void
    assert gaze_length(T, wall[2:], 4.0) == 1.0
    assert gaze_length(T, None, 3.0) == 3.0


def test_snapshot_render_over_the_background_not_black():
    rgba = np.zeros((2, 2, 4), np.uint8)  # transparent where nothing was drawn
    rgba[0, 0] = (10, 20, 30, 255)
    out = over_background(rgba)
    assert out.shape == (2, 2, 3) and tuple(out[0, 0]) == (10, 20, 30) and tuple(out[1, 1]) == (255, 255, 255)
