"""`process --video OUT.mp4`: the camera view with the overlays burned in, at the source's frame rate.

H.264 (yuv420p, moov atom first) through PyAV's libx264, which browsers, slides and chat tools play; when PyAV or its
encoder is missing, OpenCV's writer with MPEG-4 Part 2 `mp4v` (the only codec its wheels encode; VLC and ffmpeg play
it, browsers do not), and the summary's `video.note` and the run's output say so.

Each frame: warm voxels splatted in the thermal palette, the ROI boxes, the head pose axes (x red = gaze,
y green, z blue, 15 cm), the gaze direction to the envelope's end, and every OOI instance's label in its state colour.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any, Optional

import numpy as np

from ..errors import HPT4MError
from ..geometry import invert_T, project, transform_points
from . import register_exporter
from .base import Exporter

AXIS_M = 0.15
H264_OPTIONS = {"crf": "23", "preset": "veryfast"}  # libx264: visually clean overlays, about 1 MB per 10 s at 640x480
MP4V_NOTE = ("PyAV's H.264 encoder (libx264) is not available ({why}): wrote MPEG-4 Part 2 (mp4v) with OpenCV, "
             "which browsers do not play; pip install av to get H.264")


class _H264Writer:
    """PyAV (FFmpeg) libx264 writer of (H, W, 3) uint8 RGB frames; an odd width or height is padded to even
    (yuv420p halves both)."""

    codec = "h264"

    def __init__(self, path, fps: float, w: int, h: int) -> None:
        import av  # late: a heavy optional encoder

        self._av = av
        self._pad = (h % 2, w % 2)
        self._box = av.open(str(path), "w", options={"movflags": "+faststart"})  # playable while it downloads
        try:
            self._stream = self._box.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
            self._stream.width, self._stream.height = w + self._pad[1], h + self._pad[0]
            self._stream.pix_fmt = "yuv420p"  # what browsers decode (libx264 would pick yuv444p for RGB input)
            self._stream.options = dict(H264_OPTIONS)
        except Exception:
            self._box.close()
            raise

    def write(self, rgb: np.ndarray) -> None:
        if any(self._pad):
            rgb = np.pad(rgb, ((0, self._pad[0]), (0, self._pad[1]), (0, 0)), mode="edge")
        frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        for packet in self._stream.encode(frame):
            self._box.mux(packet)

    def release(self) -> None:
        for packet in self._stream.encode():  # flush the encoder's delayed frames
            self._box.mux(packet)
        self._box.close()


class _Mp4vWriter:
    """OpenCV's writer, MPEG-4 Part 2 (the fallback)."""

    codec = "mpeg4"

    def __init__(self, path, fps: float, w: int, h: int) -> None:
        import cv2

        self._cv2 = cv2
        self._writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
        if not self._writer.isOpened():
            raise HPT4MError(f"{path}: OpenCV cannot open an mp4v video writer there")

    def write(self, rgb: np.ndarray) -> None:
        self._writer.write(self._cv2.cvtColor(rgb, self._cv2.COLOR_RGB2BGR))

    def release(self) -> None:
        self._writer.release()


def open_video_writer(path, fps: float, w: int, h: int, *, codec: str = "h264") -> tuple[Any, Optional[str]]:
    """(writer, note): H.264 through PyAV when it can (codec "h264"), else OpenCV's mp4v with a note saying why;
    codec "mp4v" asks for OpenCV's writer."""
    if codec == "mp4v":
        return _Mp4vWriter(path, fps, w, h), None
    try:
        return _H264Writer(path, fps, w, h), None
    except ImportError as e:
        why = f"{e.name or 'av'} is not installed"
    except Exception as e:  # an FFmpeg build without libx264: UnknownCodecError, or the encoder refused to open
        why = f"{type(e).__name__}: {e}"
    return _Mp4vWriter(path, fps, w, h), MP4V_NOTE.format(why=why)


def _project(T_camera_world: np.ndarray, intr, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) pixels and (N,) depth of (N, 3) world points."""
    p = transform_points(T_camera_world, pts)
    return project(p, intr, min_depth=1e-6), p[:, 2]


def _segment(img, a, b, za, zb, color, thickness=2) -> None:
    """A line between two projected points, drawn only when both lie in front of the camera."""
    import cv2

    if za > 0.05 and zb > 0.05:
        cv2.line(img, tuple(int(round(x)) for x in a), tuple(int(round(x)) for x in b), color, thickness, cv2.LINE_AA)


@register_exporter
class VideoExporter(Exporter):
    """Writes one video; options: path (default trial.mp4, relative to the run folder), fps (default: the source's,
    else 30), codec (h264, the default, falling back to mp4v; or mp4v)."""

    name = "video"

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        self.path = ctx.out_dir / ctx.file_name("trial.mp4")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(ctx.options.get("fps") or ctx.fps or 30.0)
        self.codec = str(ctx.options.get("codec") or "h264")
        if self.codec not in ("h264", "mp4v"):
            raise HPT4MError(f"video: codec {self.codec!r} is not one of h264, mp4v")
        self._writer: Any = None
        self._size: Optional[tuple[int, int]] = None
        self.note: Optional[str] = None  # why the video is not H.264 (the fallback), None when it is
        self.codec_written = ""  # what the file holds: h264, or mpeg4 (OpenCV's mp4v)
        self.frames = 0

    def _open(self, w: int, h: int) -> None:
        self._writer, self.note = open_video_writer(self.path, self.fps, w, h, codec=self.codec)
        self.codec_written = self._writer.codec
        self._size = (w, h)

    def render(self, result: Any) -> np.ndarray:
        """(H, W, 3) uint8 RGB: the frame with every overlay."""
        import cv2

        from ..ooi.instance_map import STATE_COLORS
        from ..thermal import thermal_overlay

        f, cfg = result.frame, self.ctx.config
        img = thermal_overlay(f.color, f.intrinsics, result.T_world_camera, result.voxel_centres, result.voxel_heat,
                              voxel_size=cfg.thermal.voxel_size, rois=result.rois)
        T_world_camera = np.asarray(result.T_world_camera, dtype=np.float64)
        T_camera_world = invert_T(T_world_camera)
        if result.pose is not None:
            T_world_head = T_world_camera @ np.asarray(result.pose.T_camera_head, dtype=np.float64)
            o = T_world_head[:3, 3]
            pts = np.stack([o, o + AXIS_M * T_world_head[:3, 0], o + AXIS_M * T_world_head[:3, 1],
                            o + AXIS_M * T_world_head[:3, 2],
                            o + float(result.envelope_range) * T_world_head[:3, 0]])
            uv, z = _project(T_camera_world, f.intrinsics, pts)
            _segment(img, uv[0], uv[4], z[0], z[4], (255, 170, 40), 1)  # gaze direction, thin, orange
            for k, col in ((1, (255, 40, 40)), (2, (40, 220, 40)), (3, (60, 120, 255))):
                _segment(img, uv[0], uv[k], z[0], z[k], col, 2)
        stage = getattr(self.ctx.engine, "ooi", None)
        insts = list(getattr(getattr(stage, "map", None), "instances_all", []))
        if insts:
            uv, z = _project(T_camera_world, f.intrinsics, np.stack([i.position_world for i in insts]))
            for inst, (u, v), zi in zip(insts, uv, z):
                if zi <= 0.05:
                    continue
                col = STATE_COLORS[inst.state]
                p = (int(round(u)), int(round(v)))
                cv2.circle(img, p, 4, col, -1, cv2.LINE_AA)
                cv2.putText(img, inst.name, (p[0] + 6, p[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, col, 1,
                            cv2.LINE_AA)
        return img

    def write(self, result: Any) -> None:
        import cv2

        h, w = result.frame.color.shape[:2]
        if self._writer is None:
            self._open(w, h)
        img = self.render(result)
        if (w, h) != self._size:  # a source that changes size mid-run: keep the first size
            img = cv2.resize(img, self._size)
        self._writer.write(img)
        self.frames += 1

    def abort(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def close(self, summary: dict) -> list[str]:
        if self._writer is None:
            return []
        self._writer.release()
        self._writer = None
        if summary:
            summary["video"] = {"path": str(self.path), "frames": self.frames, "fps": self.fps,
                                "size": list(self._size or (0, 0)), "codec": self.codec_written}
            if self.note:
                summary["video"]["note"] = self.note
        try:
            return [str(self.path.resolve().relative_to(self.ctx.out_dir.resolve()))]
        except ValueError:
            return [str(self.path)]
