"""ROS1 `.bag` and ROS2 bag (sqlite3 / MCAP) input through `rosbags`, and an MCAP ROS2 bag writer.

Reads `sensor_msgs/Image` colour (rgb8, bgr8, rgba8, bgra8, mono8) and depth (16UC1 in mm, 32FC1 in metres) topics,
`sensor_msgs/CameraInfo` for intrinsics; topics are auto-detected (or given: color_topic, depth_topic) and each
colour image is paired with the depth image nearest in time (within max_dt seconds).

Camera pose: when the bag carries `/tf` and `/tf_static` (tf2_msgs/TFMessage), or pose topics
(geometry_msgs/PoseStamped, PoseWithCovarianceStamped, nav_msgs/Odometry: see tf.pose_edge), every frame gets
T_world_camera = the transform world_frame <- camera_frame at the colour image's header stamp (sources/tf.py:
interpolated, composed along the tree). Defaults: camera_frame = the colour images' header.frame_id, world_frame =
the root of its tree (map, odom, world). A frame the tf tree cannot place at a stamp is skipped with the reason.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from ..config import Config, save_config
from ..errors import FrameError, HPT4MError, SourceError
from ..types import Frame, Intrinsics, check_frame_arrays
from .base import IndexedFrameSource
from .limits import check_pixels, check_record_bytes, current
from .tf import POSE_TYPES, TF_TYPES, TransformTree, add_tf_message, clean_frame, is_optical, optical_pose, pose_edge, \
    stamp_seconds

log = logging.getLogger(__name__)

COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/Image")
INFO_TYPES = ("sensor_msgs/msg/CameraInfo", "sensor_msgs/CameraInfo")


def image_to_array(msg: Any, limits: Any = None) -> tuple[np.ndarray, str]:
    """sensor_msgs/Image -> (array, 'color'|'depth'): (H, W, 3) uint8 RGB, or (H, W) float32 metres (0 = none).

    32FC1 depth comes as stored (NaN, inf, negative): the Frame made of it turns those into holes. limits: a SourceConfig (default the current limits);
    an image claiming more than source.max_image_pixels is refused before it is copied.
    """
    enc, h, w, step = msg.encoding, int(msg.height), int(msg.width), int(msg.step)
    check_pixels(w, h, limits if limits is not None else current(), f"{enc} image")
    data = np.asarray(msg.data, dtype=np.uint8)
    big = bool(msg.is_bigendian)
    chans = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "16UC1": 2, "mono16": 2, "32FC1": 4}
    if enc not in chans:
        raise FrameError(f"image encoding {enc!r} is not supported; use one of {', '.join(COLOR_ENCODINGS + DEPTH_ENCODINGS)}")
    bpp = chans[enc]
    if step < w * bpp or data.size < step * h:
        raise FrameError(f"{enc} image {w}x{h} needs {w * bpp * h} bytes (step {step}), message has {data.size}")
    rows = data[: step * h].reshape(h, step)[:, : w * bpp]
    if enc in ("16UC1", "mono16"):
        mm = rows.copy().view(">u2" if big else "<u2").reshape(h, w)
        return (mm.astype(np.float32) / np.float32(1000.0)), "depth"
    if enc == "32FC1":
        # NaN, inf and negative depth become holes when the Frame is made (counted in Frame.depth_invalid)
        return rows.copy().view(">f4" if big else "<f4").reshape(h, w).astype(np.float32), "depth"
    img = rows.reshape(h, w, bpp if bpp > 1 else 1)
    if enc == "mono8":
        img = np.repeat(img, 3, axis=2)
    elif enc in ("bgr8", "bgra8"):
        img = img[:, :, 2::-1]
    else:
        img = img[:, :, :3]
    return np.ascontiguousarray(img), "color"


def _is_bag(path: Path) -> bool:
    if path.is_file():
        return path.suffix == ".bag" or path.suffix in (".mcap", ".db3")
    return path.is_dir() and ((path / "metadata.yaml").is_file() or any(path.glob("*.mcap")) or any(path.glob("*.db3")))


class RosbagSource(IndexedFrameSource):
    """Colour + depth frames from a ROS bag; seekable, frame count known."""

    seekable = True

    def __init__(self, path: Path, *, color_topic: Optional[str] = None, depth_topic: Optional[str] = None,
                 max_dt: float = 0.02, realtime: bool = False, world_frame: Optional[str] = None,
                 camera_frame: Optional[str] = None) -> None:
        super().__init__()
        from rosbags.highlevel import AnyReader

        self.limits = current()
        from rosbags.typesys import Stores, get_typestore

        self.uri = str(path)
        self.realtime = realtime
        target = path.parent if path.is_file() and path.suffix in (".mcap", ".db3") else path
        try:
            self._reader = AnyReader([target], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
            self._reader.open()
        except Exception as e:  # rosbags raises its own family of errors for truncated/corrupt files
            raise SourceError(f"{path}: cannot open as a ROS bag ({type(e).__name__}: {e}); is the file truncated or corrupt?") from None
        self.kind = "rosbag1" if path.suffix == ".bag" else "rosbag2"
        try:
            self._setup(path, color_topic, depth_topic, max_dt)
            self._setup_pose(path, world_frame, camera_frame)
        except HPT4MError:
            self.close()
            raise
        except Exception as e:  # rosbags' own errors (a chunk's checksum, a cut record) and a message that decodes
            self.close()        # to nonsense surface while the index and tf are read
            raise SourceError(f"{path}: cannot read the bag ({type(e).__name__}: {e}); is the file truncated or "
                              "corrupt?") from None
        except BaseException:
            self.close()
            raise

    def _setup(self, path: Path, color_topic: Optional[str], depth_topic: Optional[str], max_dt: float) -> None:
        r = self._reader
        images = [c for c in r.connections if c.msgtype in IMAGE_TYPES]
        if not images:
            types = sorted({c.msgtype for c in r.connections})
            raise SourceError(f"{path}: the bag has no sensor_msgs/Image topics (it holds {', '.join(types) or 'nothing'}); "
                              "an RGB-D source needs a colour and a depth image topic")
        # classify each image topic by the encoding of its first message
        enc: dict[str, str] = {}
        for c in images:
            for conn, _t, raw in r.messages(connections=[c]):
                enc[c.topic] = r.deserialize(raw, conn.msgtype).encoding
                break
        colors = [t for t, e in enc.items() if e in COLOR_ENCODINGS]
        depths = [t for t, e in enc.items() if e in DEPTH_ENCODINGS]
        self.color_topic = color_topic or self._pick(colors, ("color", "rgb", "image"), "colour", enc, path)
        self.depth_topic = depth_topic or self._pick(depths, ("depth",), "depth", enc, path)
        for t in (self.color_topic, self.depth_topic):
            if t not in enc:
                raise SourceError(f"{path}: no image topic {t!r}; image topics are: {', '.join(sorted(enc))}")
        # timestamps (header stamps, falling back to bag time) and message handles
        self._msgs: dict[str, list[tuple[float, Any]]] = {}
        for topic in (self.color_topic, self.depth_topic):
            conns = [c for c in images if c.topic == topic]
            lst = []
            for conn, t, raw in r.messages(connections=conns):
                lst.append((t * 1e-9, (conn, raw)))
            self._msgs[topic] = lst
        self._pairs = self._associate(max_dt)
        if not self._pairs:
            raise SourceError(f"{path}: no colour/depth messages within {max_dt} s of each other on "
                              f"{self.color_topic} and {self.depth_topic}; raise max_dt if the clocks differ")
        self.frame_count = len(self._pairs)
        ts = np.array([p[0] for p in self._pairs])
        self.fps = float(1 / np.median(np.diff(ts))) if len(ts) > 1 and np.median(np.diff(ts)) > 0 else 30.0
        self._t0 = float(ts[0])
        first, msg = self._decode(self._pairs[0][1], "color")
        self.image_frame = clean_frame(msg.header.frame_id)
        h, w = first.shape[:2]
        self.intrinsics, self.note = self._camera_info(w, h)

    @staticmethod
    def _pick(cands: list[str], words: tuple, what: str, enc: dict, path: Path) -> str:
        if not cands:
            raise SourceError(f"{path}: no {what} image topic (image topics and encodings: "
                              f"{', '.join(f'{t} {e}' for t, e in sorted(enc.items()))}); give --{'color' if what == 'colour' else 'depth'}-topic")
        for w in words:
            for t in cands:
                if w in t.lower():
                    return t
        return sorted(cands)[0]

    def _associate(self, max_dt: float) -> list[tuple[float, Any, Any]]:
        d = self._msgs[self.depth_topic]
        if not d:
            return []
        dts = np.array([t for t, _ in d])
        used, out = set(), []
        for t, m in self._msgs[self.color_topic]:
            j = int(np.argmin(np.abs(dts - t)))
            if abs(dts[j] - t) <= max_dt and j not in used:
                used.add(j)
                out.append((t, m, d[j][1]))
        return out

    def _decode(self, handle: Any, want: str) -> tuple[np.ndarray, Any]:
        conn, raw = handle
        check_record_bytes(len(raw), self.limits, f"{conn.topic} message")
        try:
            msg = self._reader.deserialize(raw, conn.msgtype)
        except Exception as e:
            raise FrameError(f"{conn.topic}: corrupt message ({type(e).__name__}: {e})") from None
        try:
            arr, kind = image_to_array(msg, self.limits)
        except FrameError as e:
            raise FrameError(f"{conn.topic}: {e}") from None
        if kind != want:
            raise FrameError(f"{conn.topic}: expected a {want} image, got encoding {msg.encoding}")
        return arr, msg

    def _setup_pose(self, path: Path, world_frame: Optional[str], camera_frame: Optional[str]) -> None:
        """Read every tf and pose message into self.tf; pick (and check) the world and camera frames."""
        r = self._reader
        self.tf = TransformTree()
        conns = [c for c in r.connections if c.msgtype in TF_TYPES + POSE_TYPES]
        for conn, _t, raw in r.messages(connections=conns) if conns else ():  # no connections would read them all
            msg = r.deserialize(raw, conn.msgtype)
            if conn.msgtype in TF_TYPES:
                add_tf_message(self.tf, msg, static=conn.topic.rstrip("/").endswith("tf_static"))
            else:
                parent, child, ts, p, q = pose_edge(msg, conn.topic)
                self.tf.add(parent, child, ts, p, q)
        self.pose_topics = sorted({c.topic for c in conns})
        self.world_frame = self.camera_frame = None
        frames = self.tf.frames
        if not self.tf:
            if world_frame or camera_frame:
                raise SourceError(f"{path}: --world-frame/--camera-frame need /tf, /tf_static or a pose topic; "
                                  "the bag has none")
            return
        for given, what in ((camera_frame, "--camera-frame"), (world_frame, "--world-frame")):
            if given and clean_frame(given) not in frames:
                raise SourceError(f"{path}: {what} {given!r} is not in the bag's tf tree; frames: {', '.join(frames)}")
        cam = clean_frame(camera_frame) if camera_frame else (self.image_frame if self.image_frame in frames else None)
        if cam is None:
            self.note += (f"; the images' frame {self.image_frame!r} is not in the tf tree: no camera pose "
                          f"(give --camera-frame, one of {', '.join(frames)})")
            return
        world = clean_frame(world_frame) if world_frame else self.tf.root_of(cam)
        if self.tf.root_of(world) != self.tf.root_of(cam):
            raise SourceError(f"{path}: --world-frame {world!r} and camera frame {cam!r} are in different tf trees "
                              f"(roots {self.tf.root_of(world)!r}, {self.tf.root_of(cam)!r})")
        self.world_frame, self.camera_frame = world, cam

    def camera_pose(self, stamp: float) -> Optional[np.ndarray]:
        """T_world_camera (OpenCV axes) at a header stamp (seconds), None without tf; TransformError in a gap."""
        if self.camera_frame is None:
            return None
        return optical_pose(self.tf.lookup(self.world_frame, self.camera_frame, stamp), self.camera_frame)

    def _camera_info(self, w: int, h: int) -> tuple[Intrinsics, str]:
        r = self._reader
        infos = [c for c in r.connections if c.msgtype in INFO_TYPES]
        prefix = self.color_topic.rsplit("/", 1)[0]
        infos.sort(key=lambda c: (not c.topic.startswith(prefix), c.topic))
        for c in infos:
            for conn, _t, raw in r.messages(connections=[c]):
                m = r.deserialize(raw, conn.msgtype)
                K = np.asarray(getattr(m, "k", getattr(m, "K", None)), dtype=np.float64).reshape(3, 3)
                intr = Intrinsics(int(m.width), int(m.height), float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]))
                if (intr.width, intr.height) != (w, h) and intr.width > 0:
                    intr = intr.scaled(w, h)
                return intr, f"intrinsics from {c.topic}"
        return Intrinsics.from_fov(w, h, 58.0, 45.0), "no CameraInfo topic: assuming a 58x45 deg PrimeSense field of view"

    def load(self, i: int) -> Frame:
        t, c, d = self._pairs[i]
        (color, msg), (depth, _) = self._decode(c, "color"), self._decode(d, "depth")
        check_frame_arrays(color, depth)
        stamp = stamp_seconds(msg.header.stamp) or t  # header stamp; bag time when the stamp is unset
        return Frame(color=color, depth=depth, intrinsics=self.intrinsics, timestamp=t - self._t0, index=i,
                     T_world_camera=self.camera_pose(stamp))

    def info(self) -> dict:
        d = super().info()
        d["topics"] = f"color={self.color_topic} depth={self.depth_topic}"
        d["note"] = self.note
        if self.tf:
            d["tf_frames"] = ", ".join(self.tf.frames)
            d["tf_roots"] = ", ".join(self.tf.roots())
            d["pose_topics"] = ", ".join(self.pose_topics)
            d["world_frame"] = self.world_frame or "-"
            d["camera_frame"] = self.camera_frame or "-"
            if self.camera_frame is not None:
                axes = "an optical frame (OpenCV axes)" if is_optical(self.camera_frame) else \
                    "a body frame (x fwd, y left, z up: turned to optical axes)"
                moving = "static" if self.tf.is_static(self.camera_frame, self.world_frame) else "moving"
                d["camera_pose"] = f"from tf, {moving}; {self.camera_frame} is {axes}"
        return d

    def _close(self) -> None:
        if getattr(self, "_reader", None) is not None:
            self._reader.close()
            self._reader = None


def open_rosbag(path: Path, **options: Any) -> RosbagSource:
    options = dict(options)
    kw = {k: options.pop(k) for k in ("color_topic", "depth_topic", "max_dt", "realtime", "world_frame", "camera_frame")
          if k in options}
    if options:
        raise SourceError(f"{path}: unknown option(s) for a ROS bag: {', '.join(options)}")
    return RosbagSource(path, **kw)




# ---------------------------------------------------------------- writer


class Rosbag2Writer:
    """Write frames as an MCAP ROS2 bag (sensor_msgs/Image rgb8 + 16UC1 mm, sensor_msgs/CameraInfo).

    Same API as RecordingWriter: `with Rosbag2Writer(out_dir, intrinsics) as w: w.write(frame)`.
    Topics: /camera/color/image_raw, /camera/color/camera_info, /camera/depth/image_raw (registered to colour),
    and, for frames that carry T_world_camera, /tf (world_frame -> camera_link, every frame) and /tf_static
    (camera_link -> camera_color_optical_frame, the REP-103 body-to-optical turn, once): the layout of the
    RealSense ROS driver, read back by RosbagSource with its default frames.
    """

    COLOR, INFO, DEPTH = "/camera/color/image_raw", "/camera/color/camera_info", "/camera/depth/image_raw"
    TF, TF_STATIC = "/tf", "/tf_static"
    OPTICAL, LINK = "camera_color_optical_frame", "camera_link"

    def __init__(self, out_dir: Union[str, Path], intrinsics: Intrinsics, config: Optional[Config] = None, *,
                 depth_encoding: str = "16UC1", world_frame: str = "map", **_: Any) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        if depth_encoding not in ("16UC1", "32FC1"):
            raise SourceError(f"depth_encoding {depth_encoding!r}: use 16UC1 (mm) or 32FC1 (m)")
        self.out_dir = Path(out_dir)
        if self.out_dir.exists():
            raise SourceError(f"{self.out_dir}: already exists; a ROS2 bag needs a new folder")
        self.intrinsics, self.depth_encoding, self.count = intrinsics, depth_encoding, 0
        self._ts = get_typestore(Stores.ROS2_HUMBLE)
        self._w = Writer(self.out_dir, version=8, storage_plugin=StoragePlugin.MCAP)
        self._w.open()
        self._c = {t: self._w.add_connection(t, ty, typestore=self._ts) for t, ty in (
            (self.COLOR, "sensor_msgs/msg/Image"), (self.INFO, "sensor_msgs/msg/CameraInfo"), (self.DEPTH, "sensor_msgs/msg/Image"))}
        self._config = config if config is not None else Config()
        self.world_frame = world_frame

    def _header(self, t_ns: int, frame_id: str) -> Any:
        T = self._ts.types
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id=frame_id)

    def write(self, frame: Frame) -> None:
        T = self._ts.types
        t_ns = int(round(frame.timestamp * 1e9))
        h, w = frame.shape
        hdr = self._header(t_ns, self.OPTICAL)
        Image = T["sensor_msgs/msg/Image"]
        color = Image(header=hdr, height=h, width=w, encoding="rgb8", is_bigendian=0, step=w * 3,
                      data=np.ascontiguousarray(frame.color).reshape(-1))
        if self.depth_encoding == "16UC1":
            from .recording import depth_to_mm

            d = depth_to_mm(frame.depth).astype("<u2")
            step = w * 2
        else:
            d, step = frame.depth.astype("<f4"), w * 4
        depth = Image(header=hdr, height=h, width=w, encoding=self.depth_encoding, is_bigendian=0, step=step,
                      data=np.frombuffer(d.tobytes(), dtype=np.uint8))
        i = self.intrinsics
        info = T["sensor_msgs/msg/CameraInfo"](
            header=hdr, height=i.height, width=i.width, distortion_model="plumb_bob", d=np.zeros(5),
            k=i.K.reshape(-1), r=np.eye(3).reshape(-1),
            p=np.hstack([i.K, np.zeros((3, 1))]).reshape(-1), binning_x=0, binning_y=0,
            roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
        msgs = [(self.COLOR, color), (self.DEPTH, depth), (self.INFO, info)]
        if frame.T_world_camera is not None:
            msgs += self._tf_messages(t_ns, np.asarray(frame.T_world_camera, dtype=np.float64))
        for topic, msg in msgs:
            self._w.write(self._c[topic], t_ns, self._ts.serialize_cdr(msg, msg.__msgtype__))
        self.count += 1

    def _transform(self, t_ns: int, parent: str, child: str, T: np.ndarray) -> Any:
        from ..geometry import R_to_quat

        G = self._ts.types
        w, x, y, z = R_to_quat(T[:3, :3])
        tr = G["geometry_msgs/msg/Transform"](translation=G["geometry_msgs/msg/Vector3"](x=T[0, 3], y=T[1, 3], z=T[2, 3]),
                                              rotation=G["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))
        return G["geometry_msgs/msg/TransformStamped"](header=self._header(t_ns, parent), child_frame_id=child, transform=tr)

    def _tf_messages(self, t_ns: int, T_world_optical: np.ndarray) -> list[tuple[str, Any]]:
        """(/tf world -> camera_link at t) and, the first time, (/tf_static camera_link -> optical frame)."""
        from ..geometry import invert_T
        from .tf import T_BODY_OPTICAL

        TFMessage = self._ts.types["tf2_msgs/msg/TFMessage"]
        out = []
        if self.TF not in self._c:
            for topic in (self.TF, self.TF_STATIC):
                self._c[topic] = self._w.add_connection(topic, "tf2_msgs/msg/TFMessage", typestore=self._ts)
            out.append((self.TF_STATIC, TFMessage(transforms=[self._transform(t_ns, self.LINK, self.OPTICAL, T_BODY_OPTICAL)])))
        T_world_link = T_world_optical @ invert_T(T_BODY_OPTICAL)
        out.append((self.TF, TFMessage(transforms=[self._transform(t_ns, self.world_frame, self.LINK, T_world_link)])))
        return out

    def close(self) -> None:
        if self._w is not None:
            self._w.close()
            self._w = None
            save_config(self._config, self.out_dir / "config.yaml")

    def __enter__(self) -> "Rosbag2Writer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
