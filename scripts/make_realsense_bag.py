"""Write a RealSense ROS1 `.bag` as older RealSense Viewers and SDKs recorded, for tests/sources/test_realsense.py.

The current SDK (pyrealsense2 2.59) records `.db3` only ("Output file must have .db3 extension"), so the test
file tests/data/realsense_sdk2.55.bag was made once with pyrealsense2 2.55.1, whose recorder still writes `.bag`,
from a software device whose frames are `frame_pair(i)`:

    python -m venv /tmp/rs255 && /tmp/rs255/bin/pip install pyrealsense2==2.55.1.6486 numpy
    /tmp/rs255/bin/python scripts/make_realsense_bag.py tests/data/realsense_sdk2.55.bag

Only numpy and pyrealsense2 are imported here (that venv has nothing else); the test imports frame_pair().
"""

from __future__ import annotations

import sys

import numpy as np

WIDTH, HEIGHT, FX, FY, CX, CY = 64, 48, 52.0, 53.0, 31.2, 24.6
FPS, FRAMES = 30, 6
DEPTH_UNITS = 0.0001  # 0.1 mm, as the D405 and L515 use: the reader must take the scale from the file
SERIAL, NAME = "SDK255-BAG", "HPT4M software camera (SDK 2.55)"


def frame_pair(i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Frame i: colour (H, W, 3) uint8 RGB, depth (H, W) uint16 in DEPTH_UNITS, timestamp in seconds."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH]
    color = np.stack([(u * 4 + i * 20) % 256, (v * 5 + i * 7) % 256, (u + v + 60 * i) % 256], axis=2).astype(np.uint8)
    depth = (8000 + 40 * u + 25 * v + 500 * i).astype(np.uint16)  # 0.8 m .. 1.4 m
    depth[0, 0] = 0  # one pixel with no return
    return color, depth, i / FPS


def main(path: str) -> None:
    import pyrealsense2 as rs

    dev = rs.software_device()
    dev.register_info(rs.camera_info.name, NAME)
    dev.register_info(rs.camera_info.serial_number, SERIAL)
    k = rs.intrinsics()
    k.width, k.height, k.fx, k.fy, k.ppx, k.ppy = WIDTH, HEIGHT, FX, FY, CX, CY
    k.model, k.coeffs = rs.distortion.none, [0.0] * 5
    sensors, profiles = [], []
    for uid, (name, stream, fmt, bpp) in enumerate((("Stereo Module", rs.stream.depth, rs.format.z16, 2),
                                                    ("RGB Camera", rs.stream.color, rs.format.rgb8, 3))):
        s = dev.add_sensor(name)
        vs = rs.video_stream()
        vs.type, vs.index, vs.uid, vs.width, vs.height, vs.fps, vs.bpp, vs.fmt, vs.intrinsics = (
            stream, 0, uid, WIDTH, HEIGHT, FPS, bpp, fmt, k)
        sensors.append(s)
        profiles.append(s.add_video_stream(vs, True).as_video_stream_profile())
    sensors[0].add_read_only_option(rs.option.depth_units, DEPTH_UNITS)
    ident = rs.extrinsics()
    ident.rotation, ident.translation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [0.0, 0.0, 0.0]
    profiles[0].register_extrinsics_to(profiles[1], ident)
    recorder = rs.recorder(path, dev)
    sync = rs.syncer()
    for s, p in zip(sensors, profiles):
        s.open(p)
    for s in sensors:
        s.start(sync)
    for i in range(FRAMES):
        color, depth, t = frame_pair(i)
        for s, p, px, bpp in ((sensors[0], profiles[0], depth, 2), (sensors[1], profiles[1], color, 3)):
            f = rs.software_video_frame()
            f.pixels, f.bpp, f.stride, f.timestamp = px, bpp, WIDTH * bpp, t * 1e3
            f.domain, f.frame_number, f.profile = rs.timestamp_domain.hardware_clock, i, p
            s.on_video_frame(f)
        sync.try_wait_for_frames(200)
    for s in sensors:
        s.stop()
        s.close()
    del recorder  # closes the file


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/data/realsense_sdk2.55.bag")
