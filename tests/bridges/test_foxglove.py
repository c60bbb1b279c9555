"""The live Foxglove bridge with a real foxglove-sdk server and real WebSocket clients speaking Foxglove's protocol
(tests/bridges/foxglove_client.py): the topics and schemas of process --mcap, decoded with the schemas the server
advertises; a stalled subscriber; parameters and the control token; a port in use."""

from __future__ import annotations

import contextlib
import copy
import socket

import cv2
import numpy as np
import pytest

from hpt4m.errors import HPT4MError
from hpt4m.export.foxglove_messages import TOPICS
from hpt4m.sources import open_source
from hpt4m_app.bridges.foxglove import BRIDGE_TOPIC, TOKEN_PARAM, FoxgloveBridge, parse_address
from hpt4m_app.session import Session
from hpt4m_app.settings import load_app_config
from tests.bridges.foxglove_client import FoxgloveClient
from tests.helpers import stop_serve

W, H = 320, 240
SCENE = "synthetic:two-balls"
# frames the stalled client reads nothing: with clouds at 30 Hz, more than its socket and a 16-message queue hold
# (60 frames lost 13 here)
STALL_FRAMES = 120


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def config(tmp_path):
    return load_app_config(overrides={
        "thermal": {"pose": "truth"}, "ooi": {"search_mode": "sync"},
        "server": {"tracker_process": False, "output_dir": str(tmp_path / "out"),
                   "recordings_dir": str(tmp_path / "rec")}})


@contextlib.contextmanager
def running(tmp_path, **bridge_options):
    session = Session(config(tmp_path), open_source(SCENE, width=W, height=H))
    bridge = FoxgloveBridge("127.0.0.1", free_port(), **bridge_options)
    session.start()
    try:
        bridge.start(session)
        yield session, bridge
    finally:
        bridge.close()
        session.stop()


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    with running(tmp_path_factory.mktemp("fox")) as sb:
        yield sb


def test_channels_are_the_mcap_topics_and_decode_with_the_advertised_schemas(live):
    session, bridge = live
    c = FoxgloveClient(bridge.url)
    try:
        assert c.wait_for(lambda: set(TOPICS) | {BRIDGE_TOPIC} <= set(c.channels))
        assert {t: c.channels[t]["schemaName"] for t in TOPICS} == {
            t: "foxglove." + cls.removesuffix("Channel") for t, cls in TOPICS.items()}
        assert all(c.channels[t]["encoding"] == "protobuf" for t in TOPICS)
        wanted = [t for t in TOPICS if t != "/events"] + [BRIDGE_TOPIC]
        c.subscribe(wanted)
        assert c.wait_for(lambda: {t for t, *_ in c.received} >= set(wanted), timeout=30.0), \
            f"got {sorted({t for t, *_ in c.received})}"
    finally:
        c.close()
    src_intr = session.source.intrinsics
    _, _, img = c.messages("/camera/image")[-1]
    assert img.format == "jpeg" and img.frame_id == "camera"
    assert cv2.imdecode(np.frombuffer(img.data, np.uint8), cv2.IMREAD_COLOR).shape == (H, W, 3)
    _, _, cal = c.messages("/camera/calibration")[-1]
    assert (cal.width, cal.height) == (W, H) and list(cal.K) == pytest.approx(
        [src_intr.fx, 0, src_intr.cx, 0, src_intr.fy, src_intr.cy, 0, 0, 1])
    _, _, tf = c.messages("/tf")[-1]
    T = np.asarray(session.latest.result.T_world_camera)  # the simulated camera stands still
    wc = next(t for t in tf.transforms if (t.parent_frame_id, t.child_frame_id) == ("world", "camera"))
    assert [wc.translation.x, wc.translation.y, wc.translation.z] == pytest.approx(T[:3, 3], abs=1e-6)
    assert {(t.parent_frame_id, t.child_frame_id) for t in tf.transforms} == {("world", "camera"), ("camera", "head")}
    _, _, grid = c.messages("/thermal")[-1]
    assert [f.name for f in grid.fields] == ["red", "green", "blue", "alpha", "heat"]
    assert grid.cell_size.x == pytest.approx(session.live.get("thermal.voxel_size"))
    _, _, cloud = c.messages("/cloud")[-1]
    assert cloud.frame_id == "world" and len(cloud.data) == cloud.point_stride * (len(cloud.data) // cloud.point_stride) > 0
    _, _, gaze = c.messages("/gaze")[-1]
    assert gaze.entities[0].id == "gaze" and gaze.entities[0].frame_id == "head"
    _, _, ooi = c.messages("/ooi")[-1]
    assert all(e.id.startswith("ooi-") and e.texts[0].text for e in ooi.entities)
    # header stamps are the engine's result times, the log times of their messages; /hpt4m/bridge counts frames
    lt, _, image = c.messages("/camera/image")[-1]
    assert image.timestamp.seconds * 10**9 + image.timestamp.nanos == lt
    seqs = [m["seq"] for _, _, m in c.messages(BRIDGE_TOPIC)]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)


def test_a_stalled_subscriber_loses_messages_and_can_count_them_the_others_lose_none(tmp_path):
    """A client that stops reading fills its socket and then its queue (backlog 16): foxglove-sdk drops its oldest
    messages. The engine goes on stepping every frame and a healthy client gets every frame the bridge sent; when the
    stalled one reads again, /hpt4m/bridge's seq tells it how many frames it lost."""
    with running(tmp_path, backlog=16, cloud_hz=30.0, thermal_hz=30.0) as (session, bridge):
        healthy, stalled = FoxgloveClient(bridge.url), FoxgloveClient(bridge.url, rcvbuf=4096)
        try:
            for c in (healthy, stalled):
                assert c.wait_for(lambda c=c: set(TOPICS) | {BRIDGE_TOPIC} <= set(c.channels))
                c.subscribe(["/camera/image", "/cloud", "/thermal", "/tf", BRIDGE_TOPIC])
            healthy.start_reading()
            start_frames, start_seen, start_sent = session.frames_processed, bridge.frames_seen, bridge.frames_sent
            # the stalled client reads nothing while the engine plays STALL_FRAMES frames
            while session.frames_processed < start_frames + STALL_FRAMES:
                session.wait(0.1)
            stepped, seen, sent = session.frames_processed - start_frames, bridge.frames_seen - start_seen, bridge.frames_sent
            # it reads again: what its socket and its queue at the server kept, up to a frame sent after the stall
            newest = lambda c: max((m["seq"] for _, _, m in c.messages(BRIDGE_TOPIC)), default=0)  # noqa: E731
            assert stalled.wait_for(lambda: newest(stalled) > sent, timeout=20)
            assert healthy.wait_for(lambda: newest(healthy) > sent, timeout=20)
        finally:
            healthy.close()
            stalled.close()
        got = [m["seq"] for _, _, m in stalled.messages(BRIDGE_TOPIC)]
        span = got[-1] - got[0] + 1
        lost = span - len(got)
        assert lost > 0, f"the stalled client lost nothing: {len(got)} of seq {got[0]}..{got[-1]}"
        healthy_seqs = [m["seq"] for _, _, m in healthy.messages(BRIDGE_TOPIC)]
        assert healthy_seqs == list(range(healthy_seqs[0], healthy_seqs[0] + len(healthy_seqs)))  # no gap at all
        assert healthy_seqs[-1] >= start_sent + STALL_FRAMES - bridge.skipped
        # every frame the engine stepped meanwhile was handed over at once (the counts are read one after the other
        # while the engine runs on: one frame apart at most)
        assert stepped >= STALL_FRAMES and abs(seen - stepped) <= 1


def test_parameters_read_by_all_set_only_with_the_token_and_logged_as_the_workbench_does(live):
    session, bridge = live
    before = session.live.get("thermal.heat_rate")
    c = FoxgloveClient(bridge.url)
    c.start_reading()
    try:
        c.get_parameters(request_id="all")
        assert c.wait_for(lambda: c.reply("all") is not None)
        values = {p["name"]: p["value"] for p in c.reply("all")["parameters"]}
        assert set(values) == {"thermal.heat_rate", "thermal.cool_rate", "thermal.envelope_diameter",
                               "thermal.slice_percent", "tracker.kind", TOKEN_PARAM}
        assert values[TOKEN_PARAM] == ""  # write-only
        assert all(values[p] == pytest.approx(session.live.get(p)) for p in values if p != TOKEN_PARAM)
        new = round(before + 0.11, 2)

        c.set_parameters({"thermal.heat_rate": new}, request_id="no-token")
        assert c.wait_for(lambda: c.reply("no-token") is not None)
        assert c.reply("no-token")["parameters"][0]["value"] == pytest.approx(before)
        assert session.live.get("thermal.heat_rate") == before
        assert c.wait_for(lambda: any("needs the control token" in s["message"] for s in c.statuses))
        who = f"foxglove client {bridge_client_id(session)}"
        assert any(e.text == f"{who}: Heat rate refused (no control token)" for e in session.events.newest_first(system=True))

        c.set_parameters({TOKEN_PARAM: "not-the-token"}, request_id="bad")
        assert c.wait_for(lambda: c.reply("bad") is not None)
        assert any(e.text == f"{who}: wrong control token" for e in session.events.newest_first(system=True))
        c.set_parameters({TOKEN_PARAM: bridge.roles.token}, request_id="token")
        assert c.wait_for(lambda: c.reply("token") is not None)
        assert c.reply("token")["parameters"][0]["value"] == ""  # never echoed
        c.set_parameters({"thermal.heat_rate": new}, request_id="ok")
        assert c.wait_for(lambda: c.reply("ok") is not None)
        assert c.reply("ok")["parameters"][0]["value"] == pytest.approx(new)
        assert session.live.get("thermal.heat_rate") == pytest.approx(new)
        assert any(e.text == f"{who}: Heat rate = {new}" and e.kind == "system" for e in session.events.newest_first(system=True))

        # out of range: refused with the schema's own message, the value sent back as it was
        from hpt4m.schema import set_path

        with pytest.raises(HPT4MError) as schema_says:
            set_path(copy.deepcopy(session.live.config()), "thermal.heat_rate", 99.0)
        c.set_parameters({"thermal.heat_rate": 99.0}, request_id="range")
        assert c.wait_for(lambda: c.reply("range") is not None)
        assert c.reply("range")["parameters"][0]["value"] == pytest.approx(new)
        assert c.wait_for(lambda: any(str(schema_says.value) in s["message"] for s in c.statuses))
        # a change made elsewhere (the workbench, Python) reaches a client subscribed to the parameter
        c.subscribe_parameters(["thermal.cool_rate"])
        cool = round(session.live.get("thermal.cool_rate") + 0.07, 2)
        assert session.set_param("thermal.cool_rate", cool, who="python") is None
        assert c.wait_for(lambda: any(p["name"] == "thermal.cool_rate" and p["value"] == pytest.approx(cool)
                                      for r in c.parameter_values if "id" not in r for p in r["parameters"]))
        c.set_parameters({"tracker.kind": "no-such-tracker"}, request_id="kind")
        assert c.wait_for(lambda: c.reply("kind") is not None)
        assert c.reply("kind")["parameters"][0]["value"] == session.live.get("tracker.kind") != "no-such-tracker"
    finally:
        c.close()
        session.set_param("thermal.heat_rate", before)
        session.set_param("thermal.cool_rate", param_default("thermal.cool_rate"))


def param_default(path: str):
    from hpt4m_app.state.params import param_spec

    return param_spec(path).default


def bridge_client_id(session) -> int:
    """The id foxglove-sdk gave the test's client, from the refusal the bridge logged."""
    import re

    for e in session.events.newest_first(system=True):
        m = re.match(r"foxglove client (\d+):", e.text)
        if m:
            return int(m.group(1))
    raise AssertionError("no foxglove client in the events")


def test_port_in_use_is_a_clear_error(tmp_path):
    session = Session(config(tmp_path), open_source(SCENE, width=W, height=H)).open()
    try:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            s.listen()
            port = s.getsockname()[1]
            with pytest.raises(HPT4MError, match=f"port {port} on 127.0.0.1 is already in use"):
                FoxgloveBridge("127.0.0.1", port).start(session)
    finally:
        session.stop()


def test_parse_address():
    assert parse_address("", "127.0.0.1", 8765) == ("127.0.0.1", 8765)
    assert parse_address("9000", "127.0.0.1", 8765) == ("127.0.0.1", 9000)
    assert parse_address("0.0.0.0:9001", "127.0.0.1", 8765) == ("0.0.0.0", 9001)
    assert parse_address("[::1]:9002", "127.0.0.1", 8765) == ("::1", 9002)
    for bad in ("host:", "70000", "x:y"):
        with pytest.raises(HPT4MError, match=r"expected \[HOST:\]PORT"):
            parse_address(bad, "127.0.0.1", 8765)


@pytest.mark.slow
def test_serve_foxglove_end_to_end_with_the_printed_token(tmp_path):
    """`hpt4m serve --foxglove PORT` as a user runs it: frames reach a Foxglove client, and the control token serve
    prints (the workbench's) lets that client set a slider; Ctrl-C stops both servers."""
    import re
    import signal
    import subprocess
    import sys
    import time

    web, fox = free_port(), free_port()
    proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "serve", SCENE, "--port", str(web),
                             "--foxglove", f"127.0.0.1:{fox}"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        while not any("control token" in ln for ln in lines):
            line = proc.stdout.readline()
            assert line, "serve ended early:\n" + "".join(lines)
            lines.append(line)
        assert any(f"foxglove ws://127.0.0.1:{fox}" in ln for ln in lines)
        token = re.search(r"control token (\S+)", "".join(lines)).group(1)
        c = FoxgloveClient(f"ws://127.0.0.1:{fox}")
        c.start_reading()
        try:
            assert c.wait_for(lambda: BRIDGE_TOPIC in c.channels)
            c.subscribe([BRIDGE_TOPIC])
            assert c.wait_for(lambda: len(c.messages(BRIDGE_TOPIC)) >= 5, timeout=60)
            c.set_parameters({TOKEN_PARAM: token}, request_id="t")
            c.set_parameters({"thermal.cool_rate": 0.5}, request_id="v")
            assert c.wait_for(lambda: c.reply("v") is not None)
            assert c.reply("v")["parameters"][0]["value"] == pytest.approx(0.5)
        finally:
            c.close()
    finally:
        out = stop_serve(proc)
    assert proc.returncode == 0 and "stopping" in out
    time.sleep(0.2)
    with socket.socket() as s:  # the Foxglove port is free again
        s.bind(("127.0.0.1", fox))
