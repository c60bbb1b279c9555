"""RealSense input with no camera: the SDK's software device streams frames we push, its recorder writes .db3,
and the SDK's playback reads .db3 and (older SDKs') .bag back through our sources."""

from __future__ import annotations

import importlib.util
import re
import threading
import time

import numpy as np
import pytest

rs = pytest.importorskip("pyrealsense2")

from hpt4m_app.cli import main  # noqa: E402
from hpt4m.errors import SourceError  # noqa: E402
from hpt4m.sources import open_source  # noqa: E402
from hpt4m.sources.realsense import SoftwareCamera  # noqa: E402
from hpt4m.types import Intrinsics  # noqa: E402
from tests.helpers import REPO  # noqa: E402

BAG = REPO / "tests" / "data" / "realsense_sdk2.55.bag"
K = Intrinsics(64, 48, 55.0, 56.0, 31.3, 23.8)
FPS = 30


def scene(n: int, seed: int = 0):
    """n (colour, depth metres, timestamp s) frames: random colours, a tilted plane 0.8-2.3 m with one hole."""
    rng = np.random.default_rng(seed)
    v, u = np.mgrid[0:K.height, 0:K.width]
    out = []
    for i in range(n):
        depth = (0.8 + 0.012 * u + 0.01 * v + 0.05 * i).astype(np.float32)
        depth[5 + i, 7] = 0.0  # no return
        out.append((rng.integers(0, 256, (K.height, K.width, 3), dtype=np.uint8), depth, i / FPS))
    return out


def push_all(cam: SoftwareCamera, frames) -> threading.Thread:
    """Push the frames at the camera's rate from another thread, as a camera delivers them."""
    def run():
        assert cam.wait_until_opened()
        for color, depth, t in frames:
            cam.push(color, depth, t)
            time.sleep(1 / FPS)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


def same_camera(a: Intrinsics, b: Intrinsics) -> bool:
    """Equal up to float32 (the SDK keeps intrinsics as float32)."""
    return np.allclose([a.width, a.height, a.fx, a.fy, a.cx, a.cy], [b.width, b.height, b.fx, b.fy, b.cx, b.cy],
                       rtol=1e-6, atol=0)


def quantised(depth: np.ndarray, units: float = 0.001) -> np.ndarray:
    return (np.round(depth / units) * np.float32(units)).astype(np.float32)


@pytest.fixture
def camera(request):
    cam = SoftwareCamera(K, serial=f"SW-{request.node.name}"[:40])
    yield cam
    cam.close()


def test_live_software_camera_streams_every_frame(camera):
    frames = scene(8)
    with open_source(f"realsense:{camera.serial}") as src:
        assert src.is_live and src.registered and same_camera(src.intrinsics, K)
        th = push_all(camera, frames)
        got = [src.read() for _ in frames]
        th.join()
        info = src.info()
    assert [f.index for f in got] == list(range(len(frames)))
    for f, (color, depth, t) in zip(got, frames):
        assert np.array_equal(f.color, color)
        np.testing.assert_allclose(f.depth, quantised(depth), atol=1e-6)
        assert f.timestamp == pytest.approx(t, abs=1e-6)
    assert "HPT4M software camera" in info["device"] and camera.serial in info["device"]
    assert info["streams"] == "depth z16 64x48@30, color rgb8 64x48@30"
    assert info["depth_scale_m"] == pytest.approx(0.001)


def test_db3_recording_plays_back_every_frame(camera, tmp_path):
    path = tmp_path / "take.db3"
    frames = scene(10, seed=1)
    camera.record(path)
    with open_source(f"realsense:{camera.serial}") as src:
        th = push_all(camera, frames)
        live = [src.read() for _ in frames]
        th.join()
    camera.close()  # finishes the file
    assert len(live) == len(frames)

    with open_source(str(path)) as rec:
        assert rec.kind == "realsense-db3" and rec.frame_count == len(frames) and rec.seekable
        assert same_camera(rec.intrinsics, K) and rec.registered
        played = list(rec)
        for f, (color, depth, t) in zip(played, frames):
            assert np.array_equal(f.color, color)
            np.testing.assert_allclose(f.depth, quantised(depth), atol=1e-6)
            assert f.timestamp == pytest.approx(t, abs=1e-6)
            assert same_camera(f.intrinsics, K)
        assert [f.index for f in played] == list(range(len(frames)))
        # seeking, backwards and forwards
        for i in (6, 2, 9, 0):
            rec.seek(i)
            f = rec.read()
            assert f.index == i and np.array_equal(f.color, frames[i][0])
        assert rec.read() is not None  # frame 1 follows frame 0
        with pytest.raises(SourceError, match="out of range"):
            rec.seek(len(frames))


def test_bag_from_older_sdk_plays_with_its_depth_scale():
    spec = importlib.util.spec_from_file_location("make_realsense_bag", REPO / "scripts" / "make_realsense_bag.py")
    bag = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bag)
    with open_source(str(BAG)) as rec:
        assert rec.kind == "realsense-bag" and rec.frame_count == bag.FRAMES
        assert same_camera(rec.intrinsics, Intrinsics(bag.WIDTH, bag.HEIGHT, bag.FX, bag.FY, bag.CX, bag.CY))
        assert rec.depth_scale == pytest.approx(bag.DEPTH_UNITS)
        assert bag.SERIAL in rec.info()["device"]
        for f in rec:
            color, depth_units, t = bag.frame_pair(f.index)
            assert np.array_equal(f.color, color)
            np.testing.assert_allclose(f.depth, depth_units * np.float32(rec.depth_scale), atol=1e-7)
            assert f.depth[0, 0] == 0.0 and f.timestamp == pytest.approx(t, abs=1e-6)
        rec.seek(4)
        assert np.array_equal(rec.read().color, bag.frame_pair(4)[0])


def test_depth_of_another_camera_is_aligned_to_color():
    """Depth at half the colour resolution: the SDK's align brings it onto the colour pixels."""
    half = Intrinsics(32, 24, K.fx / 2, K.fy / 2, K.cx / 2, K.cy / 2)
    cam = SoftwareCamera(K, depth_intrinsics=half, serial="SW-ALIGN")
    try:
        with open_source("realsense:SW-ALIGN") as src:
            assert same_camera(src.intrinsics, K)
            color = np.full((K.height, K.width, 3), 90, np.uint8)
            frames = [(color, np.full((half.height, half.width), 1.5, np.float32), i / FPS) for i in range(5)]
            th = push_all(cam, frames)
            got = [src.read() for _ in range(4)]  # the very first pair may come unpaired (no frameset to align)
            th.join()
    finally:
        cam.close()
    for f in got:
        assert f.depth.shape == (K.height, K.width) and f.registered
        valid = f.depth > 0
        assert valid.mean() > 0.9  # align leaves a few holes between projected depth pixels
        np.testing.assert_allclose(f.depth[valid], 1.5, atol=1e-3)


def test_device_that_stops_mid_stream(camera):
    frames = scene(6, seed=2)
    with open_source(f"realsense:{camera.serial}", timeout=1.0) as src:
        th = push_all(camera, frames)
        got = [src.read() for _ in frames]
        th.join()
        with pytest.raises(SourceError, match=r"no frame in 1 s; the device stopped or was unplugged"):
            src.read()
    assert [np.array_equal(f.color, c) for f, (c, _, _) in zip(got, frames)] == [True] * len(frames)


@pytest.mark.parametrize("fmt", ["hpt4m", "rosbag2"])
def test_record_keeps_every_frame_written_before_the_fault(camera, tmp_path, capsys, fmt):
    """The camera stops after 7 frames: record ends with the device error and keeps every frame it recorded
    (a camera's frames that come while the writer opens its file may be dropped by the SDK's queue, as live)."""
    frames = scene(7, seed=3)
    out = tmp_path / ("rec" if fmt == "hpt4m" else "rec_bag")
    th = push_all(camera, frames)
    code = main(["record", f"realsense:{camera.serial}", "--out", str(out), "--format", fmt])
    th.join()
    err = capsys.readouterr().err
    assert code == 2 and "the device stopped or was unplugged" in err, err
    recorded = int(re.findall(r"recorded (\d+) frames", err)[-1])
    with open_source(str(out)) as rec:
        kept = list(rec)
    assert len(kept) == recorded >= 4, err
    pushed = [next(i for i, (c, _, _) in enumerate(frames) if np.array_equal(f.color, c)) for f in kept]
    assert pushed == sorted(set(pushed))  # each kept frame is one the camera sent, in order, once
    for f, i in zip(kept, pushed):
        np.testing.assert_allclose(f.depth, quantised(frames[i][1]), atol=1e-6)
        assert f.timestamp - kept[0].timestamp == pytest.approx(frames[i][2] - frames[pushed[0]][2], abs=1e-6)


def test_missing_device_is_a_clear_error():
    with pytest.raises(SourceError, match=r"realsense:NOPE-123: no RealSense device with serial NOPE-123"):
        open_source("realsense:NOPE-123")


def test_info_shows_device_and_streams(capsys):
    assert main(["info", str(BAG)]) == 0
    out = capsys.readouterr().out
    assert "SDK255-BAG" in out and "HPT4M software camera (SDK 2.55)" in out
    assert "depth z16 64x48@30, color rgb8 64x48@30" in out and "realsense-bag" in out
