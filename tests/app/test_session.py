"""The session under every consumer, without viser: play() against the engine alone, the engine thread's clock,
seek with replay, parameter changes and what they rebuild, the listeners."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time

import numpy as np

from hpt4m.engine import Engine
from hpt4m.sources import open_source
from hpt4m_app.session import Latest, Session, SessionListener

from .conftest import make_config, wait_for

SCENE = "synthetic:two-balls"


@contextlib.contextmanager
def running(tmp_path, *listeners, loop: bool = True):
    """A started Session on SCENE at 160x120 with `listeners`, stopped afterwards."""
    session = Session(make_config(tmp_path), open_source(SCENE, width=160, height=120), loop=loop)
    session.listeners.extend(listeners)
    session.start()
    try:
        yield session
    finally:
        session.stop()


class Heard(SessionListener):
    def __init__(self) -> None:
        self.opened_n, self.frames, self.replays = 0, [], []

    def opened(self, session) -> None:
        self.opened_n += 1

    def stepped(self, frame, result) -> None:
        self.frames.append(frame.index)

    def replay(self, start, target, at) -> None:
        self.replays.append((start, target, at))


def test_play_steps_every_frame_as_the_engine_alone_does(tmp_path):
    """play(): the same heat, frame for frame, as an Engine stepped by hand on the same frames (the session adds
    read-ahead and track-ahead, which must change nothing)."""
    cfg = make_config(tmp_path)
    with open_source(SCENE, width=160, height=120) as src:
        expected = []
        with Engine(cfg) as engine:
            for frame in src:
                if len(expected) == 25:
                    break
                r = engine.step(frame)
                expected.append((frame.index, r.voxel_centres.copy(), r.voxel_heat.copy()))
    heard = Heard()
    session = Session(cfg, open_source(SCENE, width=160, height=120), loop=False)
    session.listeners.append(heard)
    with session:
        got = list(session.play(25))
    assert heard.opened_n == 1 and heard.frames == list(range(25))
    assert all(isinstance(g, Latest) for g in got) and [g.seq for g in got] == list(range(1, 26))
    assert session.finished.is_set() and session.frames_processed == 25
    for (index, centres, heat), latest in zip(expected, got):
        assert latest.frame.index == index
        np.testing.assert_array_equal(latest.result.voxel_centres, centres)
        np.testing.assert_array_equal(latest.result.voxel_heat, heat)


def test_the_engine_thread_plays_to_the_end_once_with_loop_off(tmp_path):
    session = Session(make_config(tmp_path), open_source(SCENE, width=160, height=120), loop=False)
    session.start()
    try:
        session.playback.set_speed(16.0)
        wait_for(session.finished.is_set, 120, "the end of the source")
        n = session.source.frame_count
        assert session.latest.frame.index == n - 1 and session.frames_processed == n
        assert session.thread is not None and session.thread.is_alive()
    finally:
        session.stop()
    assert session.thread is None and session.stopped


def test_seek_replays_the_map_up_to_the_frame(tmp_path):
    heard = Heard()
    with running(tmp_path, heard) as session:
        wait_for(lambda: session.latest is not None, 60, "the first frame")
        session.playback.pause()
        seq = wait_for(lambda: (s := session.latest.seq) == session.latest.seq and time.sleep(0.3) is None
                       and s == session.latest.seq and s, 10, "the frame in flight to finish")
        session.seek(40, who="tester")
        wait_for(lambda: session.latest.seq > seq and session.latest.frame.index == 40, 120,
                 lambda: f"the frame sought (at {session.latest.frame.index}, replays {heard.replays})")
        assert heard.replays[0][1] == 40 and heard.replays[-1] == (heard.replays[0][0], 40, None)
        assert any("tester: seek to frame 40" in e.text for e in session.events.newest_first(system=True))
        assert any("seek to frame 40: map rebuilt" in e.text for e in session.events.newest_first(system=True))
        assert len(session.latest.result.voxel_heat) > 0  # the heat of the frames before it was rebuilt


def test_a_parameter_change_is_applied_between_frames_logged_and_rebuilds_what_it_must(tmp_path):
    with running(tmp_path) as session:
        assert session.set_param("thermal.heat_rate", 2.5, who="tester", label="Heat rate") is None
        wait_for(lambda: session.applied.get("thermal.heat_rate") == 2.5, 30, "the engine thread to apply it")
        assert session.engine.get_param("thermal.heat_rate") == 2.5
        assert any(e.text == "tester: Heat rate = 2.5" for e in session.events.newest_first(system=True))
        assert "heat_rate" in session.set_param("thermal.heat_rate", -1.0)  # rejected, with the reason
        assert session.engine.get_param("thermal.heat_rate") == 2.5
        stage = session.engine.ooi
        assert session.set_param("ooi.search_every", 5) is None
        wait_for(lambda: any("OOI stage rebuilt" in e.text for e in session.events.newest_first(system=True)), 30,
                 "the OOI stage to be rebuilt")
        assert session.engine.ooi is not stage


def test_the_session_and_eval_live_start_no_web_server():
    """eval --live runs on a Session: viser is never imported."""
    code = ("import sys\n"
            "from hpt4m.config import load_config  # the engine's config: the server settings default\n"
            "from hpt4m.sources import open_source\n"
            "from hpt4m_app.live import live_search\n"
            "cfg = load_config(overrides={'thermal': {'pose': 'truth'}})\n"
            "with open_source('synthetic:two-balls', width=160, height=120) as src:\n"
            "    run = live_search(src, cfg, frames=20, timeout=120)\n"
            "assert run.frames == 20, run.frames\n"
            "assert 'viser' not in sys.modules, 'viser was imported'\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)


class Alerts(SessionListener):
    def __init__(self) -> None:
        self.raised, self.cleared = [], 0

    def alert(self, text) -> None:
        self.raised.append(text)

    def alert_cleared(self) -> None:
        self.cleared += 1


def test_the_alert_stays_open_through_loops_until_acknowledged(tmp_path):
    heard = Alerts()
    with running(tmp_path, heard) as session:
        session.raise_alert("subject lost for 3.0 s; green_bottle #1 undiscovered", (("green_bottle #1", (0.0, 1.0, 0.5)),))
        session.playback.set_speed(16.0)
        run = session.events.run
        wait_for(lambda: session.events.run >= run + 1, 120, "a loop to the start")  # a new run
        assert session.alert is not None and session.alert.flagged[0][0] == "green_bottle #1" and heard.cleared == 0
        session.acknowledge_alert(who="tester")
        assert session.alert is None and heard.cleared == 1 and len(heard.raised) == 1
        assert any(e.text == "tester acknowledged the alert" for e in session.events.newest_first(system=True))


def test_a_bare_headed_scene_gets_the_face_tracker_and_a_helmet_scene_the_helmet_back(tmp_path):
    """Every scene of the source picker plays with a tracked pose: the helmet tracker finds nothing on a bare head."""
    cfg = make_config(tmp_path, {"thermal": {"pose": "tracked"}})
    session = Session(cfg, open_source("synthetic:face-sweep", width=160, height=120)).open()
    try:
        assert session.engine.config.tracker.kind == "face"
        session._open(open_source(SCENE, width=160, height=120))  # as a source switch does, on the engine thread
        assert session.engine.config.tracker.kind == "helmet"
        texts = [e.text for e in session.events.newest_first()]
        assert "tracker face: the scene's subject wears no helmet" in texts
        assert "tracker helmet: the scene's subject wears the helmet" in texts
    finally:
        session.stop()
