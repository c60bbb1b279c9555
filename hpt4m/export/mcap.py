"""`process --mcap OUT.mcap`: the trial as an MCAP file with Foxglove's well-known schemas (foxglove-sdk).

Topics (log times are the source's timestamps):
- /camera/image (foxglove.CompressedImage, JPEG) and /camera/calibration (foxglove.CameraCalibration), every frame;
- /tf (foxglove.FrameTransform): world -> camera every frame, camera -> head on every frame with a pose;
- /gaze (foxglove.SceneUpdate): the gaze envelope as a cylinder along the head's +x, on frames with a pose;
- /ooi (foxglove.SceneUpdate): every OOI instance as a cube coloured by state with its label, at `scene_hz`;
- /thermal (foxglove.PointCloud): the warm voxels (x y z float32, rgba uint8, heat float32) at `cloud_hz`;
- /events (foxglove.Log): the OOI stage's events (type found, discoveries; the subject-lost alert as a warning).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ..errors import DependencyError
from ..geometry import R_to_quat
from . import register_exporter
from .base import Exporter

IMAGE_QUALITY = 85  # JPEG


def _foxglove():
    try:
        import foxglove
        from foxglove import messages as m
    except ModuleNotFoundError:
        raise DependencyError("--mcap needs foxglove-sdk: pip install foxglove-sdk") from None
    return foxglove, m


@register_exporter
class McapExporter(Exporter):
    """Writes one MCAP file; options: path (default trial.mcap, relative to the run folder), cloud_hz (2), scene_hz (5)."""

    name = "mcap"

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        fg, m = _foxglove()
        self.m = m
        self.path = ctx.out_dir / ctx.file_name("trial.mcap")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.cloud_period = 1.0 / float(ctx.options.get("cloud_hz", 2.0))
        self.scene_period = 1.0 / float(ctx.options.get("scene_hz", 5.0))
        self._fg_ctx = fg.Context()  # its own context: nothing else logged in this process lands in the file
        self._writer = fg.open_mcap(str(self.path), allow_overwrite=True, context=self._fg_ctx)
        ch = fg.channels
        c = dict(context=self._fg_ctx)
        self.image = ch.CompressedImageChannel("/camera/image", **c)
        self.calib = ch.CameraCalibrationChannel("/camera/calibration", **c)
        self.tf = ch.FrameTransformChannel("/tf", **c)
        self.gaze = ch.SceneUpdateChannel("/gaze", **c)
        self.ooi = ch.SceneUpdateChannel("/ooi", **c)
        self.cloud = ch.PointCloudChannel("/thermal", **c)
        self.log = ch.LogChannel("/events", **c)
        self._next_cloud = self._next_scene = -np.inf
        self.counts: dict[str, int] = {}
        self._closed = False

    def _send(self, channel, msg, t_ns: int) -> None:
        channel.log(msg, log_time=t_ns)
        self.counts[channel.topic()] = self.counts.get(channel.topic(), 0) + 1

    def _ts(self, t: float):
        sec = int(np.floor(t))
        return self.m.Timestamp(sec, int(round((t - sec) * 1e9)) % 1_000_000_000)

    def _pose(self, T: np.ndarray, offset=(0.0, 0.0, 0.0)):
        m = self.m
        q = R_to_quat(T[:3, :3])
        p = T[:3, :3] @ np.asarray(offset) + T[:3, 3]
        return m.Pose(position=m.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                      orientation=m.Quaternion(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3])))

    def _transform(self, parent: str, child: str, T: np.ndarray, t: float, t_ns: int) -> None:
        m = self.m
        q = R_to_quat(T[:3, :3])
        self._send(self.tf, m.FrameTransform(timestamp=self._ts(t), parent_frame_id=parent, child_frame_id=child,
                                             translation=m.Vector3(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
                                             rotation=m.Quaternion(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3]))),
                   t_ns)

    def write(self, result: Any) -> None:
        import cv2

        m, f = self.m, result.frame
        t = float(f.timestamp)
        t_ns = int(round(t * 1e9))
        ts = self._ts(t)
        ok, jpg = cv2.imencode(".jpg", cv2.cvtColor(f.color, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, IMAGE_QUALITY])
        self._send(self.image, m.CompressedImage(timestamp=ts, frame_id="camera", data=jpg.tobytes(), format="jpeg"), t_ns)
        k = f.intrinsics
        self._send(self.calib, m.CameraCalibration(
            timestamp=ts, frame_id="camera", width=k.width, height=k.height, distortion_model="plumb_bob",
            D=[0.0] * 5, K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0], R=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]), t_ns)
        self._transform("world", "camera", np.asarray(result.T_world_camera, dtype=np.float64), t, t_ns)
        if result.pose is not None:
            self._transform("camera", "head", np.asarray(result.pose.T_camera_head, dtype=np.float64), t, t_ns)
            self._send(self.gaze, m.SceneUpdate(entities=[self._gaze_entity(ts, result)]), t_ns)
        if t >= self._next_cloud:
            self._next_cloud = t + self.cloud_period
            self._send(self.cloud, self._point_cloud(result, ts), t_ns)
        stage = getattr(self.ctx.engine, "ooi", None)
        if t >= self._next_scene and hasattr(stage, "map"):
            self._next_scene = t + self.scene_period
            self._send(self.ooi, self._ooi_update(stage.map, ts), t_ns)
        for ev in getattr(result.ooi, "events", None) or []:
            self._event(ev, t_ns)

    def _gaze_entity(self, ts, result):
        m = self.m
        length, d = float(result.envelope_range), float(result.envelope_diameter)  # what the engine used
        # a cylinder's axis is its local z: turn head +x onto it, centre it half a length out
        R = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # columns: local x, y, z in head axes
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = [length / 2.0, 0.0, 0.0]
        return m.SceneEntity(timestamp=ts, frame_id="head", id="gaze", lifetime=m.Duration(0, 200_000_000),
                             cylinders=[m.CylinderPrimitive(pose=self._pose(T), size=m.Vector3(x=d, y=d, z=length),
                                                            bottom_scale=1.0, top_scale=1.0,
                                                            color=m.Color(r=1.0, g=0.6, b=0.1, a=0.25))])

    def _ooi_update(self, omap, ts):
        from ..ooi.instance_map import STATE_COLORS

        m = self.m
        size = 2.0 * float(self.ctx.config.ooi.current_radius)  # the region whose hot voxels count as the instance's
        ents = []
        for inst in omap.instances_all:
            T = np.eye(4)
            T[:3, 3] = inst.position_world
            r, g, b = (c / 255.0 for c in STATE_COLORS[inst.state])
            label = f"{inst.name} ({inst.state})"
            ents.append(m.SceneEntity(
                timestamp=ts, frame_id="world", id=f"ooi-{inst.id}",
                cubes=[m.CubePrimitive(pose=self._pose(T), size=m.Vector3(x=size, y=size, z=size),
                                       color=m.Color(r=r, g=g, b=b, a=0.35))],
                texts=[m.TextPrimitive(pose=self._pose(T, (0.0, 0.0, size)), billboard=True, font_size=14.0,
                                       scale_invariant=True, color=m.Color(r=1.0, g=1.0, b=1.0, a=1.0), text=label)]))
        return m.SceneUpdate(entities=ents)

    def _point_cloud(self, result, ts):
        m = self.m
        n = len(result.voxel_heat)
        rec = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "u1", 4), ("heat", "<f4")])
        if n:
            rec["x"], rec["y"], rec["z"] = (np.asarray(result.voxel_centres, dtype=np.float32)[:, i] for i in range(3))
            rec["rgba"][:, :3] = result.voxel_colors
            rec["rgba"][:, 3] = 255
            rec["heat"] = result.voxel_heat
        F = m.PackedElementFieldNumericType
        fields = [m.PackedElementField(name=k, offset=o, type=F.Float32) for k, o in (("x", 0), ("y", 4), ("z", 8))]
        fields += [m.PackedElementField(name=k, offset=12 + i, type=F.Uint8) for i, k in enumerate(("red", "green", "blue", "alpha"))]
        fields.append(m.PackedElementField(name="heat", offset=16, type=F.Float32))
        return m.PointCloud(timestamp=ts, frame_id="world", pose=self._pose(np.eye(4)), point_stride=rec.itemsize,
                            fields=fields, data=rec.tobytes())

    def _event(self, ev: Any, t_ns: int) -> None:
        d = ev.to_dict() if hasattr(ev, "to_dict") else dict(ev)
        L = self.m.LogLevel
        level = L.Warning if d.get("alert") else L.Info
        self._send(self.log, self.m.Log(timestamp=self._ts(float(d.get("t", t_ns / 1e9))), level=level,
                                        message=json.dumps(d, default=float), name=str(d.get("event", "event"))), t_ns)

    def abort(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.close()

    def close(self, summary: dict) -> list[str]:
        if self._closed:
            return []
        self._closed = True
        self._writer.close()
        if summary:
            summary["mcap"] = {"path": str(self.path), "messages": dict(self.counts)}
        try:
            return [str(self.path.resolve().relative_to(self.ctx.out_dir.resolve()))]
        except ValueError:
            return [str(self.path)]
