"""A RealSense software camera (`rs.software_device`) whose frames you push, and the table of this process's ones.

`SoftwareCamera` streams like a camera: while it is open, `realsense:SERIAL` opens it (this process only), which is
how tests and demos run the live RealSense path without a camera. The device lookup (realsense_device.py) asks
`software_device(serial)` before the SDK's connected devices; the table behind it, `SOFTWARE_DEVICES`, is the one
piece of process-wide state: a SoftwareCamera adds itself when made and removes itself on close().
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..errors import FrameError, SourceError
from ..types import Intrinsics
from .realsense_stream import load_sdk


class SoftwareDevices:
    """The open SoftwareCameras of this process, by serial number (a second camera with a serial replaces the first)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._cameras: dict[str, "SoftwareCamera"] = {}

    def add(self, camera: "SoftwareCamera") -> None:
        with self._lock:
            self._cameras[camera.serial] = camera

    def remove(self, camera: "SoftwareCamera") -> None:
        """Forget `camera` (only if it is still the one under its serial)."""
        with self._lock:
            if self._cameras.get(camera.serial) is camera:
                del self._cameras[camera.serial]

    def find(self, serial: str) -> Optional["SoftwareCamera"]:
        with self._lock:
            return self._cameras.get(serial)

    def serials(self) -> list[str]:
        with self._lock:
            return list(self._cameras)


SOFTWARE_DEVICES = SoftwareDevices()


def software_device(serial: str) -> Optional[Any]:
    """The SDK device of this process's open SoftwareCamera with `serial`, or None."""
    camera = SOFTWARE_DEVICES.find(serial)
    return None if camera is None else camera.device


def software_serials() -> list[str]:
    """Serial numbers of this process's open SoftwareCameras."""
    return SOFTWARE_DEVICES.serials()


class SoftwareCamera:
    """An SDK `software_device` with a depth (z16) and a colour (rgb8) sensor whose frames you push.

    While it exists, `realsense:SERIAL` (this process only) opens it like a camera; `record(path)` makes the SDK's
    recorder write what it streams to a .db3. For tests and demos without a camera.
    """

    def __init__(self, intrinsics: Intrinsics, *, depth_intrinsics: Optional[Intrinsics] = None,
                 serial: str = "HPT4M-SW-0", name: str = "HPT4M software camera", fps: int = 30,
                 depth_units: float = 0.001) -> None:
        """intrinsics: the colour camera's; depth_intrinsics: the depth camera's (default: the same, so depth is
        registered already; another size or focal length makes sources align it). The two share one origin."""
        rs = self._rs = load_sdk()
        self.intrinsics, self.serial, self.fps, self.depth_units = intrinsics, serial, fps, depth_units
        self.depth_intrinsics = depth_intrinsics or intrinsics
        self.device = rs.software_device()
        self.device.register_info(rs.camera_info.name, name)
        self.device.register_info(rs.camera_info.serial_number, serial)
        self._depth = self.device.add_sensor("Stereo Module")
        self._color = self.device.add_sensor("RGB Camera")
        self._profiles = {}
        for uid, (sensor, stream, fmt, bpp, k) in enumerate((
                (self._depth, rs.stream.depth, rs.format.z16, 2, self.depth_intrinsics),
                (self._color, rs.stream.color, rs.format.rgb8, 3, intrinsics))):
            ri = rs.intrinsics()
            ri.width, ri.height, ri.fx, ri.fy, ri.ppx, ri.ppy = k.width, k.height, k.fx, k.fy, k.cx, k.cy
            ri.model, ri.coeffs = rs.distortion.none, [0.0] * 5
            vs = rs.video_stream()
            vs.type, vs.index, vs.uid, vs.width, vs.height = stream, 0, uid, k.width, k.height
            vs.fps, vs.bpp, vs.fmt, vs.intrinsics = fps, bpp, fmt, ri
            self._profiles[stream] = sensor.add_video_stream(vs, True).as_video_stream_profile()
        self._depth.add_read_only_option(rs.option.depth_units, depth_units)
        identity = rs.extrinsics()
        identity.rotation, identity.translation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [0.0, 0.0, 0.0]
        self._profiles[rs.stream.depth].register_extrinsics_to(self._profiles[rs.stream.color], identity)
        self._recorder = None
        self._number = 0
        SOFTWARE_DEVICES.add(self)

    def record(self, path: Path) -> None:
        """Record what the device streams from now on into `path` (.db3) with the SDK's recorder."""
        try:
            self._recorder = self._rs.recorder(str(path), self.device)
        except RuntimeError as e:
            raise SourceError(f"{path}: the RealSense recorder cannot write here ({e})") from None

    def wait_until_opened(self, timeout: float = 10.0) -> bool:
        """Wait until a source has opened both sensors (frames pushed before are lost, as a camera's are when
        nobody streams); our sources start them right after opening. False on timeout."""
        import time

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self._depth.get_active_streams() and self._color.get_active_streams():
                time.sleep(0.05)  # the start follows the open
                return True
            time.sleep(0.01)
        return False

    def push(self, color: NDArray[np.uint8], depth_m: NDArray[np.float32], timestamp: float) -> int:
        """Send one colour (H, W, 3) uint8 RGB + depth (h, w) metres frame pair (sizes of the two intrinsics) at
        `timestamp` s on the device clock; returns its frame number. Depth is quantised to the depth units.
        The clock must start near 0, as a camera's does: the SDK's syncer stalls on a software device whose
        first timestamp lies far from 0 (seen with SDK 2.59)."""
        rs = self._rs
        for arr, k, what in ((color, self.intrinsics, "colour"), (depth_m, self.depth_intrinsics, "depth")):
            if np.shape(arr)[:2] != (k.height, k.width):
                raise FrameError(f"{what} image is {np.shape(arr)}, the software camera streams {k.width}x{k.height}")
        depth = np.round(np.asarray(depth_m, np.float64) / self.depth_units).clip(0, 65535).astype(np.uint16)
        n = self._number
        for sensor, stream, px, bpp in ((self._depth, rs.stream.depth, depth, 2),
                                        (self._color, rs.stream.color, np.ascontiguousarray(color, np.uint8), 3)):
            f = rs.software_video_frame()
            f.pixels, f.bpp, f.stride = px, bpp, px.shape[1] * bpp
            f.timestamp, f.domain, f.frame_number = timestamp * 1e3, rs.timestamp_domain.hardware_clock, n
            f.profile = self._profiles[stream]
            sensor.on_video_frame(f)
        self._number += 1
        return n

    def close(self) -> None:
        """Finish the recording (the file is complete once this returns) and forget the device."""
        self._recorder = None
        SOFTWARE_DEVICES.remove(self)
