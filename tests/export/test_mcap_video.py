"""The MCAP and video exporters, driven with real FrameResults of the engine on a short synthetic scene, read back
with the `mcap` reader (messages decoded from the file's own protobuf schemas) and OpenCV's decoder."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hpt4m.config import load_config
from hpt4m.engine import Engine
from hpt4m.export.base import ExportContext
from hpt4m.export.mcap import McapExporter
from hpt4m.export.trace import TraceExporter
from hpt4m.export.video import VideoExporter
from hpt4m.sources import open_source

N = 36  # 1.2 s at 30 fps
W, H = 320, 240


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One engine run of two-balls with every exporter; returns (folder, frame timestamps, tracked flags, summary)."""
    out = tmp_path_factory.mktemp("export")
    cfg = load_config(overrides={"thermal": {"pose": "truth"}, "ooi": {"search_mode": "sync"}})
    engine = Engine(cfg)
    times, tracked, events = [], [], 0
    with open_source("synthetic:two-balls", width=W, height=H) as src:
        def ctx(**o):
            return ExportContext(out_dir=out, config=engine.config, source="synthetic:two-balls", fps=src.fps,
                                 engine=engine, options=o)
        exps = [TraceExporter(ctx()), McapExporter(ctx(path=str(out / "t.mcap"))), VideoExporter(ctx(path=str(out / "t.mp4")))]
        try:
            for f in src:
                if len(times) >= N:
                    break
                r = engine.step(f)
                for e in exps:
                    e.write(r)
                times.append(f.timestamp)
                tracked.append(r.pose is not None)
                events += len(r.ooi.events) if r.ooi is not None else 0
            summary = {"frames": len(times)}
            files = [p for e in exps for p in e.close(summary)]
        finally:
            engine.close()
    return out, np.array(times), np.array(tracked), summary, files, events


def _decoder(schema):
    """A protobuf message class for an MCAP schema (a serialized FileDescriptorSet, as foxglove-sdk writes it)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_mcap_schemas_topics_counts_and_times(run):
    from mcap.reader import make_reader

    out, times, tracked, summary, files, n_events = run
    assert "t.mcap" in files and summary["mcap"]["messages"]["/camera/image"] == N
    with open(out / "t.mcap", "rb") as fh:
        reader = make_reader(fh)
        msgs: dict[str, list] = {}
        schemas = {}
        for schema, channel, message in reader.iter_messages():
            schemas[channel.topic] = schema.name
            msgs.setdefault(channel.topic, []).append((schema, message))
    expected = {"/camera/image": "foxglove.CompressedImage", "/camera/calibration": "foxglove.CameraCalibration",
                "/tf": "foxglove.FrameTransforms", "/gaze": "foxglove.SceneUpdate", "/ooi": "foxglove.SceneUpdate",
                "/cloud": "foxglove.PointCloud", "/thermal": "foxglove.VoxelGrid"}
    if n_events:
        expected["/events"] = "foxglove.Log"
    assert schemas == expected
    t_ns = np.round(times * 1e9).astype(np.int64)
    assert [m.log_time for _, m in msgs["/camera/image"]] == list(t_ns)
    assert len(msgs["/camera/calibration"]) == N
    assert len(msgs["/tf"]) == N  # one FrameTransforms a frame: world -> camera, and camera -> head with a pose
    assert len(msgs["/gaze"]) == int(tracked.sum())
    duration = times[-1] - times[0]
    assert len(msgs["/thermal"]) == math.floor(duration / 0.5 + 1e-9) + 1  # 2 Hz from the first frame
    assert len(msgs["/cloud"]) == len(msgs["/thermal"])
    assert len(msgs["/ooi"]) == math.floor(duration / 0.2 + 1e-9) + 1  # 5 Hz
    assert len(msgs.get("/events", [])) == n_events
    for topic in msgs:
        lt = [m.log_time for _, m in msgs[topic]]
        assert lt == sorted(lt) and lt[0] >= t_ns[0] and lt[-1] <= t_ns[-1]

    schema, m = msgs["/camera/image"][5]
    img = _decoder(schema).FromString(m.data)
    assert img.format == "jpeg" and img.frame_id == "camera"
    assert img.timestamp.seconds * 10**9 + img.timestamp.nanos == t_ns[5]
    assert cv2.imdecode(np.frombuffer(img.data, np.uint8), cv2.IMREAD_COLOR).shape == (H, W, 3)
    schema, m = msgs["/camera/calibration"][0]
    cal = _decoder(schema).FromString(m.data)
    assert (cal.width, cal.height) == (W, H) and len(cal.K) == 9 and cal.K[8] == 1.0
    schema, m = msgs["/cloud"][-1]
    pc = _decoder(schema).FromString(m.data)
    assert pc.point_stride == 20 and [f.name for f in pc.fields] == ["x", "y", "z", "red", "green", "blue", "alpha", "heat"]
    pts = np.frombuffer(pc.data, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "u1", 4), ("heat", "<f4")])
    assert len(pts) > 0 and (pts["heat"] >= 0).all() and (pts["heat"] <= 1).all() and (pts["heat"] > 0).any()
    assert tracked.all()
    tfs = [t for s, m in msgs["/tf"] for t in _decoder(s).FromString(m.data).transforms]
    assert {(t.parent_frame_id, t.child_frame_id) for t in tfs} == {("world", "camera"), ("camera", "head")}


def test_mcap_thermal_voxel_grid_is_the_maps_warm_voxels(run):
    """/thermal's VoxelGrid holds, cell for cell, the warm voxels of the map at that frame: read its Z-Y-X cells
    back with the strides it states and compare them with a fresh engine run's voxels at the same frame."""
    from mcap.reader import make_reader

    out, *_ = run
    with open(out / "t.mcap", "rb") as fh:
        schema, _, m = list(make_reader(fh).iter_messages(topics=["/thermal"]))[-1]
    g = _decoder(schema).FromString(m.data)
    vs = g.cell_size.x
    assert [f.name for f in g.fields] == ["red", "green", "blue", "alpha", "heat"] and g.cell_stride == 8
    nx, ny = g.column_count, g.row_count
    assert g.row_stride == nx * 8 and g.slice_stride == nx * ny * 8 and len(g.data) % g.slice_stride == 0
    cells = np.frombuffer(g.data, dtype=[("rgba", "u1", 4), ("heat", "<f4")]).reshape(-1, ny, nx)
    k, j, i = np.nonzero(cells["rgba"][..., 3])
    origin = np.array([g.pose.position.x, g.pose.position.y, g.pose.position.z])
    warm_corners = origin + np.stack([i, j, k], axis=1) * vs
    assert (cells["heat"][k, j, i] > 0).all() and (cells["heat"][cells["rgba"][..., 3] == 0] == 0).all()
    # the same frame of the same scene, again: its warm voxels' cells are the grid's warm cells
    t_ns = m.log_time
    cfg = load_config(overrides={"thermal": {"pose": "truth"}, "ooi": {"search_mode": "sync"}})
    engine = Engine(cfg)
    try:
        with open_source("synthetic:two-balls", width=W, height=H) as src:
            for f in src:
                r = engine.step(f)
                if round(f.timestamp * 1e9) >= t_ns:
                    break
    finally:
        engine.close()
    expect = np.floor(np.asarray(r.voxel_centres, np.float64) / vs) * vs
    got = {tuple(np.round(c / vs).astype(int)) for c in warm_corners}
    assert got == {tuple(np.round(c / vs).astype(int)) for c in expect} and len(got) == len(r.voxel_heat)
    assert np.allclose(np.sort(cells["heat"][k, j, i]), np.sort(r.voxel_heat), atol=1e-6)


def test_alert_colour_is_the_workbenchs():
    from hpt4m.export.foxglove_messages import ALERT_RGB
    from hpt4m_app.state.coloring import ALERT_COLOR

    assert tuple(ALERT_RGB) == tuple(ALERT_COLOR)


def test_video_frame_count_size_and_overlays(run):
    out, times, tracked, summary, files, _ = run
    assert "t.mp4" in files and summary["video"]["frames"] == N
    cap = cv2.VideoCapture(str(out / "t.mp4"))
    assert cap.isOpened()
    assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(30.0)
    frames = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        frames.append(img)
    cap.release()
    assert len(frames) == N
    assert {f.shape for f in frames} == {(H, W, 3)}
    # the last frame carries the overlays: it differs from the plain camera image where they are drawn
    plain = cv2.imread(str(out / "camera_last.png"))
    diff = np.abs(frames[-1].astype(int) - plain.astype(int)).sum(axis=2)
    assert (diff > 60).mean() > 0.002


def test_video_is_browser_playable_h264(run):
    """What browsers play: H.264 in yuv420p, read back from the file's own stream header (not our summary)."""
    av = pytest.importorskip("av")
    out, *_ = run
    with av.open(str(out / "t.mp4")) as box:
        stream = box.streams.video[0]
        assert stream.codec_context.name == "h264" and stream.codec_context.pix_fmt == "yuv420p"
        assert (stream.width, stream.height) == (W, H) and stream.frames == N
        assert sum(1 for _ in box.decode(stream)) == N
    summary = run[3]
    assert summary["video"]["codec"] == "h264" and "note" not in summary["video"]


def test_video_odd_size_is_padded_and_mp4v_fallback_says_so(tmp_path, monkeypatch):
    """An odd frame size still encodes (yuv420p needs even sides), and without PyAV the writer falls back to OpenCV's
    mp4v with a note that names why."""
    import sys

    from hpt4m.export.video import open_video_writer

    pytest.importorskip("av")
    img = np.zeros((45, 61, 3), np.uint8)
    img[:, :30] = (200, 40, 40)
    w, note = open_video_writer(tmp_path / "odd.mp4", 30.0, 61, 45)
    for _ in range(5):
        w.write(img)
    w.release()
    assert note is None and w.codec == "h264"
    cap = cv2.VideoCapture(str(tmp_path / "odd.mp4"))
    ok, back = cap.read()
    cap.release()
    assert ok and back.shape[:2] in ((46, 62), (45, 61))
    monkeypatch.setitem(sys.modules, "av", None)  # import av now raises ImportError, as on a machine without it
    w, note = open_video_writer(tmp_path / "old.mp4", 30.0, 64, 48)
    w.write(np.zeros((48, 64, 3), np.uint8))
    w.release()
    assert w.codec == "mpeg4" and "mp4v" in note and "not installed" in note
    cap = cv2.VideoCapture(str(tmp_path / "old.mp4"))
    assert cap.read()[0]
    cap.release()
