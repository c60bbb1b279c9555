"""HPT4M recordings (incl. crash cuts), ROS1/ROS2 bags written with rosbags, and the record verb."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from hpt4m_app.cli import main
from hpt4m.errors import SourceError
from hpt4m.sources import open_source
from hpt4m.sources.recording import RecordingWriter
from hpt4m.sources.rosbag import Rosbag2Writer
from hpt4m.types import Frame, Intrinsics

from tests.helpers import REPO, H, W, make_frame_arrays, wait_for_lines, write_tum

INTR = Intrinsics(W, H, 50.0, 51.0, 31.5, 23.5)


def frames(n):
    for i in range(n):
        c, d = make_frame_arrays(i)
        yield Frame(color=c, depth=d, intrinsics=INTR, timestamp=0.5 + i / 30, index=i)


def test_recording_round_trip_and_truncated_index(tmp_path, capsys):
    out = tmp_path / "rec"
    with RecordingWriter(out, INTR) as w:
        for f in frames(5):
            w.write(f)
    assert (out / "config.yaml").exists()
    src = open_source(out)
    assert src.kind == "recording" and src.frame_count == 5 and src.seekable
    src.seek(3)
    f = src.read()
    c, d = make_frame_arrays(3)
    assert f.index == 3 and np.array_equal(f.color, c) and np.abs(f.depth - d).max() <= 0.0005
    assert f.timestamp == pytest.approx(0.6)
    # cut the last index line in half, as a crash mid-write would
    idx = out / "index.jsonl"
    text = idx.read_text()
    idx.write_text(text[: len(text) - 20])
    assert open_source(out).frame_count == 4
    assert main(["info", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 4


def test_record_subprocess_killed_mid_way_still_opens(tmp_path, tum_dir):
    # a long TUM folder so the recorder is still writing when it is killed
    big = write_tum(tmp_path / "big", n=300)
    out = tmp_path / "cut"
    p = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "record", str(big), "--out", str(out)],
                         cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_lines(out / "index.jsonl", 5)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    n_lines = (out / "index.jsonl").read_text().count("\n")
    assert 5 <= n_lines < 300
    src = open_source(out)
    assert src.frame_count >= 5
    got = list(src)
    assert len(got) == src.frame_count and not src.skipped
    assert np.array_equal(got[-1].color, make_frame_arrays(got[-1].index)[0])


def test_record_progress_through_a_pipe_is_plain_lines(tmp_path):
    # a log or CI reads stderr through a pipe: a carriage-return progress bar there joined every frame's update
    # into one line (600 frames, 30 kB); each line must stand alone, and the last one gives the final count
    src = write_tum(tmp_path / "tum", n=200)
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "record", str(src), "--out", str(tmp_path / "rec")],
                       cwd=REPO, capture_output=True, timeout=120)
    err = r.stderr.decode()  # bytes: text mode would turn each carriage return into a newline
    assert r.returncode == 0, err
    assert "\r" not in err
    lines = err.split("\n")
    assert all(len(line) < 300 for line in lines), max(lines, key=len)[:300]
    assert "recorded 200/200 frames" in err and lines[-2].startswith("wrote 200 frames to")


def _write_bag(path, version, storage=None, depth_enc="16UC1", n=3, color_enc="bgr8", info=True):
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    T = ts.types
    if version == 1:
        from rosbags.rosbag1 import Writer

        w = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        w = Writer(path, version=8, storage_plugin=getattr(StoragePlugin, storage))
    w.open()
    img, cinfo = "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo"
    cc = w.add_connection("/cam/rgb/image", img, typestore=ts)
    dc = w.add_connection("/cam/depth/image", img, typestore=ts)
    ic = w.add_connection("/cam/rgb/camera_info", cinfo, typestore=ts) if info else None
    for i in range(n):
        t = 10**9 + i * 33_333_333
        hdr_kw = dict(stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9), frame_id="cam")
        if version == 1:
            hdr_kw["seq"] = i
        hdr = T["std_msgs/msg/Header"](**hdr_kw)
        c, d = make_frame_arrays(i)
        cdata = c[:, :, ::-1] if color_enc == "bgr8" else c
        draw = np.rint(d * 1000).astype("<u2") if depth_enc == "16UC1" else d.astype("<f4")
        msgs = [(cc, T[img](header=hdr, height=H, width=W, encoding=color_enc, is_bigendian=0, step=W * 3,
                            data=np.ascontiguousarray(cdata).reshape(-1))),
                (dc, T[img](header=hdr, height=H, width=W, encoding=depth_enc, is_bigendian=0, step=W * draw.itemsize,
                            data=np.frombuffer(draw.tobytes(), np.uint8)))]
        if ic is not None:
            K = INTR.K.reshape(-1)
            kw = dict(header=hdr, height=H, width=W, distortion_model="plumb_bob", binning_x=0, binning_y=0,
                      roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
            if version == 1:
                kw.update(D=np.zeros(5), K=K, R=np.eye(3).reshape(-1), P=np.zeros(12))
            else:
                kw.update(d=np.zeros(5), k=K, r=np.eye(3).reshape(-1), p=np.zeros(12))
            msgs.append((ic, T[cinfo](**kw)))
        for conn, m in msgs:
            data = ts.serialize_ros1(m, m.__msgtype__) if version == 1 else ts.serialize_cdr(m, m.__msgtype__)
            w.write(conn, t, data)
    w.close()
    return path


@pytest.mark.parametrize("version, storage, depth_enc, name", [
    (1, None, "16UC1", "a.bag"), (2, "SQLITE3", "32FC1", "sq"), (2, "MCAP", "16UC1", "mc")])
def test_bags_written_with_rosbags_read_back(tmp_path, capsys, version, storage, depth_enc, name):
    bag = _write_bag(tmp_path / name, version, storage, depth_enc)
    with open_source(bag) as src:
        assert src.kind == ("rosbag1" if version == 1 else "rosbag2")
        assert src.frame_count == 3 and src.intrinsics == INTR
        got = list(src)
    for i, f in enumerate(got):
        c, d = make_frame_arrays(i)
        assert np.array_equal(f.color, c)
        np.testing.assert_allclose(f.depth, d, atol=6e-4)
    assert got[1].timestamp == pytest.approx(1 / 30, abs=1e-6)
    assert main(["info", str(bag), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 3


def test_bag_topic_option_and_bad_topic(tmp_path):
    bag = _write_bag(tmp_path / "b.bag", 1, color_enc="rgb8", info=False)
    with open_source(bag, color_topic="/cam/rgb/image", depth_topic="/cam/depth/image") as src:
        assert "PrimeSense" in src.info()["note"]
    with pytest.raises(SourceError, match="no image topic '/nope'"):
        open_source(bag, color_topic="/nope")


def test_truncated_bag_refused(tmp_path):
    bag = _write_bag(tmp_path / "t.bag", 1)
    cut = tmp_path / "cut.bag"
    cut.write_bytes(bag.read_bytes()[:3000])
    with pytest.raises(SourceError, match="truncated or corrupt"):
        open_source(cut)


def test_real_lidar_bag_refused(real):
    with pytest.raises(SourceError, match="no sensor_msgs/Image topics"):
        open_source(real / "ros_bags_real" / "embag_test.bag")


def test_record_cli_rosbag2_round_trip(tmp_path, tum_dir):
    out = tmp_path / "bag2"
    assert main(["record", str(tum_dir), "--out", str(out), "--format", "rosbag2", "--frames", "3"]) == 0
    assert list(out.glob("*.mcap")) and (out / "config.yaml").exists()
    with open_source(out) as src, open_source(tum_dir) as orig:
        assert src.frame_count == 3 and src.intrinsics == orig.intrinsics
        f = src.read()
    assert np.array_equal(f.color, make_frame_arrays(0)[0])


def test_record_synthetic_keeps_truth(tmp_path):
    out = tmp_path / "syn"
    assert main(["record", "synthetic:yaw-sweep", "--out", str(out), "--frames", "2"]) == 0
    orig = open_source("synthetic:yaw-sweep")
    want = [orig.read() for _ in range(2)]
    src = open_source(out)
    assert src.has_truth and src.frame_count == 2
    got = list(src)
    assert len(got) == 2
    for w, g in zip(want, got, strict=True):
        np.testing.assert_allclose(g.truth.T_camera_head, w.truth.T_camera_head)
        assert [o.name for o in g.truth.objects] == [o.name for o in w.truth.objects]
        assert np.abs(g.depth - w.depth).max() <= 0.0005
