"""A live RealSense device, found by serial number among the connected cameras and this process's SoftwareCameras."""

from __future__ import annotations

from typing import Optional

from ..errors import SourceError
from ..types import Frame
from .realsense_software import software_device, software_serials
from .realsense_stream import RealSenseBase


class RealSenseDevice(RealSenseBase):
    """A live RealSense device (or a SoftwareCamera of this process): depth z16 + colour, aligned to colour."""

    def __init__(self, serial: str = "", *, width: Optional[int] = None, height: Optional[int] = None,
                 fps: Optional[int] = None, timeout: float = 2.0) -> None:
        super().__init__()
        self._init_common(f"realsense:{serial}")
        self.kind, self.is_live = "realsense", True
        self._timeout_ms = int(timeout * 1000)
        self._open_streams(self._find(serial), width, height, fps)

    def _find(self, serial: str):
        rs = self._rs
        soft_device = software_device(serial)
        if soft_device is not None:
            return soft_device
        devices = list(rs.context().query_devices())
        serials = [d.get_info(rs.camera_info.serial_number) for d in devices if d.supports(rs.camera_info.serial_number)]
        if not serial and devices:
            return devices[0]
        for d, s in zip(devices, serials):
            if s == serial:
                return d
        soft = ", ".join(software_serials()) or "none"
        seen = ", ".join(serials) or "none"
        what = f"with serial {serial} (connected: {seen}" if serial else "connected (none found"
        raise SourceError(f"{self.uri}: no RealSense device {what}; software devices: {soft}); "
                          "is the camera plugged in (USB 3) and not held by another program?")

    def _read(self) -> Optional[Frame]:
        while self._sensors:
            pair = self._wait()
            if pair is None:
                raise SourceError(f"{self.uri}: no frame in {self._timeout_ms / 1000:g} s; the device stopped or was "
                                  "unplugged (frames read so far are kept)")
            f = self._frame(pair)
            if f is not None:
                return f
        return None

    def _close(self) -> None:
        self._close_streams()
