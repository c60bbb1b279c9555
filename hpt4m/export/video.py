"""`process --video OUT.mp4`: the camera view with the overlays burned in, at the source's frame rate (OpenCV's
writer, MPEG-4 Part 2 `mp4v`: the codec OpenCV's wheels can encode without extra libraries).

Each frame: warm voxels splatted in the thermal palette, the ROI boxes, the head pose axes (x red = gaze,
y green, z blue, 15 cm), the gaze direction to the envelope's end, and every OOI instance's label in its state colour.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ..errors import HPT4MError
from ..geometry import invert_T, transform_points
from . import register_exporter
from .base import Exporter

AXIS_M = 0.15


def _project(T_cw: np.ndarray, intr, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) pixels and (N,) depth of (N, 3) world points."""
    p = transform_points(T_cw, pts)
    z = p[:, 2]
    zs = np.where(z > 1e-6, z, 1e-6)
    return np.stack([p[:, 0] / zs * intr.fx + intr.cx, p[:, 1] / zs * intr.fy + intr.cy], axis=1), z


def _segment(img, a, b, za, zb, color, thickness=2) -> None:
    """A line between two projected points, drawn only when both lie in front of the camera."""
    import cv2

    if za > 0.05 and zb > 0.05:
        cv2.line(img, tuple(int(round(x)) for x in a), tuple(int(round(x)) for x in b), color, thickness, cv2.LINE_AA)


@register_exporter
class VideoExporter(Exporter):
    """Writes one video; options: path (default trial.mp4, relative to the run folder), fps (default: the source's,
    else 30)."""

    name = "video"

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        self.path = ctx.out_dir / ctx.file_name("trial.mp4")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(ctx.options.get("fps") or ctx.fps or 30.0)
        self._writer: Any = None
        self._size: Optional[tuple[int, int]] = None
        self.frames = 0

    def _open(self, w: int, h: int) -> None:
        import cv2

        self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
        if not self._writer.isOpened():
            raise HPT4MError(f"{self.path}: OpenCV cannot open an mp4v video writer there")
        self._size = (w, h)

    def render(self, result: Any) -> np.ndarray:
        """(H, W, 3) uint8 RGB: the frame with every overlay."""
        import cv2

        from ..ooi.ooi_map import STATE_COLORS
        from ..thermal import thermal_overlay

        f, cfg = result.frame, self.ctx.config
        img = thermal_overlay(f.color, f.intrinsics, result.T_world_camera, result.voxel_centres, result.voxel_heat,
                              voxel_size=cfg.thermal.voxel_size, rois=result.rois)
        T_wc = np.asarray(result.T_world_camera, dtype=np.float64)
        T_cw = invert_T(T_wc)
        if result.pose is not None:
            T_wh = T_wc @ np.asarray(result.pose.T_camera_head, dtype=np.float64)
            o = T_wh[:3, 3]
            pts = np.stack([o, o + AXIS_M * T_wh[:3, 0], o + AXIS_M * T_wh[:3, 1], o + AXIS_M * T_wh[:3, 2],
                            o + float(result.envelope_range) * T_wh[:3, 0]])
            uv, z = _project(T_cw, f.intrinsics, pts)
            _segment(img, uv[0], uv[4], z[0], z[4], (255, 170, 40), 1)  # gaze direction, thin, orange
            for k, col in ((1, (255, 40, 40)), (2, (40, 220, 40)), (3, (60, 120, 255))):
                _segment(img, uv[0], uv[k], z[0], z[k], col, 2)
        stage = getattr(self.ctx.engine, "ooi", None)
        insts = list(getattr(getattr(stage, "map", None), "instances_all", []))
        if insts:
            uv, z = _project(T_cw, f.intrinsics, np.stack([i.position_world for i in insts]))
            for inst, (u, v), zi in zip(insts, uv, z):
                if zi <= 0.05:
                    continue
                col = STATE_COLORS[inst.state]
                p = (int(round(u)), int(round(v)))
                cv2.circle(img, p, 4, col, -1, cv2.LINE_AA)
                cv2.putText(img, f"#{inst.id} {inst.cls}", (p[0] + 6, p[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, col, 1,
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
        self._writer.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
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
                                "size": list(self._size or (0, 0))}
        try:
            return [str(self.path.resolve().relative_to(self.ctx.out_dir.resolve()))]
        except ValueError:
            return [str(self.path)]
