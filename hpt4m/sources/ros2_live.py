"""Live ROS 2 camera topics over DDS (Cyclone DDS, no ROS installation): `ros2:` (the domain ROS_DOMAIN_ID) or
`ros2:DOMAIN`.

Subscribes to sensor_msgs/Image colour (rgb8, bgr8, rgba8, bgra8, mono8) and depth (16UC1 in mm, 32FC1 in metres,
registered to colour) topics, the colour camera's sensor_msgs/CameraInfo and /tf + /tf_static, as a
realsense2_camera node publishes them (defaults: /camera/color/image_raw, /camera/aligned_depth_to_color/image_raw,
/camera/color/camera_info; the bag reader's options color_topic, depth_topic, world_frame, camera_frame). Each colour
image is paired with the depth image nearest in stamp (within max_dt s). The camera pose comes from tf as in the bag
reader (sources/tf.py): world_frame <- camera_frame (default: the images' frame_id) at the image's stamp.

An image in an encoding it does not read is skipped with an error naming the encoding (once per topic and
encoding), and the source keeps waiting; no colour/depth pair for `timeout` s ends the stream with "no frames from
TOPIC for N s", which the session shows as a disconnected camera and retries.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from typing import Any, Optional

import numpy as np

from ..errors import FrameError, SourceError
from ..types import Frame, Intrinsics, check_frame_arrays
from .base import FrameSource
from .rosbag import COLOR_ENCODINGS, DEPTH_ENCODINGS, image_to_array
from .tf import TransformError, TransformTree, add_tf_message, clean_frame, optical_pose

log = logging.getLogger(__name__)

COLOR_TOPIC = "/camera/color/image_raw"
DEPTH_TOPIC = "/camera/aligned_depth_to_color/image_raw"  # realsense2_camera with align_depth.enable:=true
IMAGE_DEPTH = 4  # images a reader keeps: a consumer that falls behind gets the newest
TF_WAIT_S = 0.25  # how long a frame waits for the tf that places it (tf often comes a little after the image)
TF_KEEP = 600  # transforms per moving edge kept (20 s at 30 Hz); the tree is rebuilt from them
# silence that ends the stream ("no frames from TOPIC for N s"): under source.stall_after (5 s), so that the session
# shows this line, which names the topic, rather than its own stall line, which names only the URI
TIMEOUT_S = 3.0


class Ros2LiveSource(FrameSource):
    """Colour + depth frames from live ROS 2 topics. Live: no frame count, no seek."""

    kind = "ros2"
    is_live = True
    seekable = False

    def __init__(self, domain: str = "", *, color_topic: Optional[str] = None, depth_topic: Optional[str] = None,
                 info_topic: Optional[str] = None, world_frame: Optional[str] = None,
                 camera_frame: Optional[str] = None, max_dt: float = 0.02, timeout: float = TIMEOUT_S,
                 dds_config: str = "", interface: str = "") -> None:
        super().__init__()
        from ..ros2 import msgs as M
        from ..ros2.dds import Participant

        try:
            domain_id = int(domain) if domain.strip() else -1
        except ValueError:
            raise SourceError(f"ros2:{domain}: the part after ros2: is a DDS domain id (ROS_DOMAIN_ID), e.g. ros2:0; "
                              "or give ros2: for ROS_DOMAIN_ID") from None
        self.color_topic = color_topic or COLOR_TOPIC
        self.depth_topic = depth_topic or DEPTH_TOPIC
        self.info_topic = info_topic or self.color_topic.rsplit("/", 1)[0] + "/camera_info"
        self.max_dt, self.timeout = float(max_dt), float(timeout)
        self._want_world = clean_frame(world_frame) if world_frame else None
        self._want_camera = clean_frame(camera_frame) if camera_frame else None
        self.node = Participant(domain_id, config=dds_config, interface=interface)
        self.uri = f"ros2:{domain}"
        self._M = M
        n = self.node
        self._color = n.reader(self.color_topic, M.Image, depth=IMAGE_DEPTH, best_effort=True)
        self._depth = n.reader(self.depth_topic, M.Image, depth=IMAGE_DEPTH, best_effort=True)
        self._info = n.reader(self.info_topic, M.CameraInfo, depth=1, best_effort=True)
        self._tf = n.reader("/tf", M.TFMessage, depth=100)
        self._tf_static = n.reader("/tf_static", M.TFMessage, depth=100, transient_local=True)
        self._colors: deque = deque(maxlen=2 * IMAGE_DEPTH)  # (stamp s, Image)
        self._depths: deque = deque(maxlen=2 * IMAGE_DEPTH)
        self._static: list = []
        self._moving: deque = deque(maxlen=TF_KEEP * 8)
        self.tf = TransformTree()
        self._tf_dirty = False
        self._bad: set[tuple[str, str]] = set()  # (topic, encoding) already reported
        self.bad_images = 0
        self._index = 0
        self._closing = False
        self.stamp_origin: Optional[float] = None  # the first frame's stamp (s): Frame.timestamp counts from it
        self._last_t = -np.inf  # the stamp of the newest frame handed on
        self.world_frame: Optional[str] = None
        self.camera_frame: Optional[str] = None
        self.note = ""
        self._frame_note = False  # said that tf lacks the camera frame
        self._camera_info: Optional[Any] = None  # the newest CameraInfo
        try:
            self._first = self._wait_pair(self.timeout)
            if self._first is None:
                raise SourceError(self._silence(self.timeout))
            self._setup(self._first)
        except BaseException:
            self._close()
            raise

    # ------------------------------------------------------------ receiving

    def _silence(self, seconds: float) -> str:
        got = {t: bool(q) for t, q in ((self.color_topic, self._colors), (self.depth_topic, self._depths))}
        missing = [t for t, ok in got.items() if not ok] or [self.color_topic]
        return (f"no frames from {' and '.join(missing)} for {seconds:g} s (DDS domain {self.node.domain_id}); is the "
                f"camera node running on this ROS_DOMAIN_ID, and are the topics right (--color-topic, --depth-topic)?")

    def _poll(self) -> None:
        """Take what arrived on every reader."""
        M = self._M
        for reader, queue in ((self._color, self._colors), (self._depth, self._depths)):
            for msg in reader.take(IMAGE_DEPTH):
                if isinstance(msg, M.Image):
                    queue.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg))
        for msg in self._info.take(1):
            if isinstance(msg, M.CameraInfo):
                self._camera_info = msg
        for reader, static in ((self._tf_static, True), (self._tf, False)):
            for msg in reader.take(100):
                if isinstance(msg, M.TFMessage):
                    (self._static if static else self._moving).append(msg)
                    self._tf_dirty = True

    def _tree(self) -> TransformTree:
        """The tf tree of the transforms kept (rebuilt when new ones came: TransformTree keeps every sample)."""
        if self._tf_dirty:
            tree = TransformTree()
            try:
                for msg in self._static:
                    add_tf_message(tree, msg, static=True)
                for msg in self._moving:
                    add_tf_message(tree, msg, static=False)
            except SourceError as e:
                log.warning("%s: tf: %s", self.uri, e)
            self.tf, self._tf_dirty = tree, False
        return self.tf

    def _match(self) -> Optional[tuple[float, Any, Any]]:
        """The oldest colour image with a depth image within max_dt (older unmatched colour images are dropped)."""
        while self._colors and self._depths:
            t, c = self._colors[0]
            if self.stamp_origin is not None and t <= self._last_t:  # a repeat or an out-of-order image
                self._colors.popleft()
                continue
            dts = np.array([abs(td - t) for td, _ in self._depths])
            j = int(np.argmin(dts))
            if dts[j] <= self.max_dt:
                _td, d = self._depths[j]
                self._colors.popleft()
                for _ in range(j + 1):
                    self._depths.popleft()
                return t, c, d
            if self._depths[-1][0] > t + self.max_dt:  # its depth will not come any more
                self._colors.popleft()
            else:
                return None
        return None

    def _wait_pair(self, seconds: float) -> Optional[tuple[float, Any, Any]]:
        deadline = time.monotonic() + seconds
        while not self._closing:
            self._poll()
            pair = self._match()
            if pair is not None:
                return pair
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.002)  # ~2 ms: cheaper than a WaitSet per reader for five readers, and close enough
        return None

    # ------------------------------------------------------------ frames

    def _setup(self, pair: tuple[float, Any, Any]) -> None:
        t, c, _d = pair
        self.stamp_origin = t
        self.image_frame = clean_frame(c.header.frame_id)
        w, h = int(c.width), int(c.height)
        info = self._camera_info
        deadline = time.monotonic() + min(1.0, self.timeout)
        while info is None and time.monotonic() < deadline:  # CameraInfo comes beside the first images
            time.sleep(0.01)
            self._poll()
            info = self._camera_info
        if info is not None:
            K = np.asarray(info.k, dtype=np.float64).reshape(3, 3)
            intr = Intrinsics(int(info.width), int(info.height), float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]))
            self.intrinsics = intr.scaled(w, h) if (intr.width, intr.height) != (w, h) and intr.width > 0 else intr
            self.note = f"intrinsics from {self.info_topic}"
        else:
            self.intrinsics = Intrinsics.from_fov(w, h, 58.0, 45.0)
            self.note = f"no CameraInfo on {self.info_topic}: assuming a 58x45 deg PrimeSense field of view"
        self.fps = 30.0

    def _frames(self, tree: TransformTree) -> tuple[Optional[str], Optional[str]]:
        """(world, camera) frames of the pose, once tf knows the camera frame."""
        if self.camera_frame is None:
            cam = self._want_camera or self.image_frame
            if cam in tree.frames:
                self.camera_frame = cam
                self.world_frame = self._want_world or tree.root_of(cam)
        return self.world_frame, self.camera_frame

    def _pose(self, t: float) -> Optional[np.ndarray]:
        """T_world_camera at stamp t from tf (None while tf does not hold the camera frame); waits up to TF_WAIT_S
        for a transform that has not come yet (tf often comes a little after the image), never for a frame that
        tf lacks (each frame would wait)."""
        deadline = time.monotonic() + TF_WAIT_S
        while True:
            tree = self._tree()
            world, cam = self._frames(tree)
            if cam is None:
                if tree and not self._frame_note:
                    self._frame_note = True
                    self.note += (f"; the camera frame {self._want_camera or self.image_frame!r} is not in tf "
                                  f"(frames: {', '.join(tree.frames)}): no camera pose; give --camera-frame")
                    log.warning("%s: %s", self.uri, self.note)
                return None
            if world not in tree.frames:
                raise TransformError(f"tf has no frame {world!r} (--world-frame); frames: {', '.join(tree.frames)}")
            try:
                return optical_pose(tree.lookup(world, cam, t), cam)
            except TransformError:
                if time.monotonic() >= deadline:
                    raise
            time.sleep(0.005)
            self._poll()

    def _decode(self, topic: str, msg: Any, want: str) -> np.ndarray:
        msg.data = np.frombuffer(bytes(msg.data), dtype=np.uint8)  # a list of ints off the wire
        arr, kind = image_to_array(msg)
        if kind != want:
            raise FrameError(f"expected a {want} image, got encoding {msg.encoding} (read as {want}: "
                             f"{', '.join(COLOR_ENCODINGS if want == 'color' else DEPTH_ENCODINGS)})")
        return arr

    def _read(self) -> Optional[Frame]:
        while not self._closing:
            pair, self._first = (self._first, None) if self._first is not None else (self._wait_pair(self.timeout), None)
            if pair is None:
                if self._closing:
                    return None
                raise SourceError(self._silence(self.timeout))
            t, c, d = pair
            self._last_t = t
            index = self._index
            self._index += 1
            try:
                color = self._decode(self.color_topic, c, "color")
                depth = self._decode(self.depth_topic, d, "depth")
                check_frame_arrays(color, depth)
                T = self._pose(t)
            except (FrameError, SourceError) as e:
                self.bad_images += 1
                key = (self.color_topic, c.encoding, self.depth_topic, d.encoding, type(e).__name__)
                if key not in self._bad:  # once per kind of fault: a stream of them would flood the events
                    self._bad.add(key)
                    self.report_skip(index, f"{self.uri} {self.color_topic} / {self.depth_topic}: {e}; waiting for "
                                            "readable frames")
                continue
            return Frame(color=color, depth=depth, intrinsics=self.intrinsics, timestamp=t - self.stamp_origin,
                         index=index, T_world_camera=T)
        return None

    def info(self) -> dict:
        d = super().info()
        d["topics"] = f"color={self.color_topic} depth={self.depth_topic} info={self.info_topic}"
        d["domain"] = self.node.domain_id if self.node is not None else "-"
        d["note"] = self.note
        d["world_frame"] = self.world_frame or "-"
        d["camera_frame"] = self.camera_frame or "-"
        return d

    def close(self) -> None:
        self._closing = True  # first: the read-ahead worker may be waiting in _read
        super().close()

    def _close(self) -> None:
        self._closing = True
        if getattr(self, "node", None) is not None:
            self.node.close()
            self.node = None


def open_ros2(rest: str, **options: Any) -> Ros2LiveSource:
    options = dict(options)
    keys = ("color_topic", "depth_topic", "info_topic", "world_frame", "camera_frame", "max_dt", "timeout",
            "dds_config", "interface")
    kw = {k: options.pop(k) for k in keys if k in options}
    options.pop("realtime", None)  # a live stream comes at its own pace
    options.pop("limits", None)
    if options:
        raise SourceError(f"ros2:{rest}: unknown option(s) for a ROS 2 source: {', '.join(options)}")
    return Ros2LiveSource(rest, **kw)
