"""Display decisions for the workbench: colouring, decimation, pacing, playback, live parameters, histories.

Everything here is pure numpy/OpenCV (no UI library): the workbench in app/ only wires these
to viser. Points are in the camera frame (OpenCV: x right, y down, z forward) unless a name
says otherwise; colours are (N, 3) uint8 RGB; heat is float in [0, 1].
"""

from __future__ import annotations

import copy
import dataclasses
import math
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
from numpy.typing import NDArray

from .errors import ConfigError
from .geometry import R_to_euler, R_to_quat
from .types import Intrinsics

COLOR_MODES = ("thermal", "rgb", "heat")
"""Cloud colouring: heat blended over the camera colours, camera colours only, heat palette only."""

STATE_COLORS = {"current": (230, 40, 40), "discovered": (40, 190, 70), "undiscovered": (50, 100, 235)}
"""OOI instance state -> RGB (the thesis: red current, green discovered, blue undiscovered)."""

# Camera pose used for display when neither the source nor the config gives one: camera 1.2 m above the
# floor, looking along world +y, so the OpenCV frame (x right, y down, z forward) shows upright in a z-up view.
DEFAULT_T_WORLD_CAMERA = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.2], [0.0, 0.0, 0.0, 1.0]]
)


# ---------------------------------------------------------------- colours


def heat_palette(heat: NDArray) -> NDArray[np.uint8]:
    """(N,) heat in [0, 1] -> (N, 3) uint8 colours on the engine's thermal palette (blue, cyan, green, yellow, red)."""
    from .thermal.palette import heat_to_rgb

    return heat_to_rgb(np.asarray(heat, np.float32).reshape(-1))


def blend_colors(rgb: NDArray[np.uint8], heat: Optional[NDArray], mode: str = "thermal", *,
                 cold_threshold: float = 0.01) -> NDArray[np.uint8]:
    """Cloud colours for one colouring mode.

    rgb: (N, 3) uint8 camera colours; heat: (N,) in [0, 1] or None (no map yet: all cold).
    "thermal": the palette where heat >= cold_threshold, the camera colour elsewhere (the engine's rule, so
    the room stays readable); "heat": the palette everywhere; "rgb": the camera colours.
    """
    from .thermal.palette import colorize

    if mode not in COLOR_MODES:
        raise ConfigError(f"colour mode {mode!r}: expected one of {', '.join(COLOR_MODES)}")
    rgb = np.asarray(rgb, dtype=np.uint8).reshape(-1, 3)
    if mode == "rgb":
        return rgb
    h = np.zeros(len(rgb), np.float32) if heat is None else np.asarray(heat, np.float32).reshape(-1)
    if len(h) != len(rgb):
        raise ValueError(f"heat has {len(h)} values for {len(rgb)} colours; pass one heat per point")
    if mode == "heat":
        return heat_palette(h)
    return colorize(h, rgb, cold_threshold=cold_threshold)


def heat_image(shape: tuple[int, int], uv: NDArray, heat: NDArray, stride: int) -> NDArray[np.float32]:
    """(H, W) per-pixel heat from the engine's subsampled points: (M, 2) pixel (u, v) with (M,) heat, taken
    every `stride` pixels; each value fills its stride x stride cell, so any display decimation finds one."""
    h, w = shape
    s = max(1, int(stride))
    small = np.zeros(((h + s - 1) // s, (w + s - 1) // s), np.float32)
    uv = np.asarray(uv).reshape(-1, 2)
    if len(uv):
        small[uv[:, 1] // s, uv[:, 0] // s] = np.asarray(heat, np.float32).reshape(-1)
    return np.repeat(np.repeat(small, s, axis=0), s, axis=1)[:h, :w]


# ---------------------------------------------------------------- point sampling


def auto_decimation(width: int, height: int, max_points: int) -> int:
    """Smallest pixel stride that keeps a (height, width) frame at or under max_points points."""
    return max(1, int(math.ceil(math.sqrt(width * height / max(1, max_points)))))


def unproject_pixels(depth: NDArray, intrinsics: Intrinsics, flat_idx: NDArray) -> NDArray[np.float32]:
    """(K,) flat pixel indices of a (H, W) depth image in metres -> (K, 3) float32 camera-frame points."""
    w = depth.shape[1]
    v, u = np.divmod(flat_idx, w)
    z = depth.reshape(-1)[flat_idx].astype(np.float32)
    x = (u.astype(np.float32) - intrinsics.cx) / intrinsics.fx * z
    y = (v.astype(np.float32) - intrinsics.cy) / intrinsics.fy * z
    return np.stack([x, y, z], axis=1)


@dataclass
class CloudSample:
    """The display cloud of one frame."""

    flat_idx: NDArray[np.int64]  # (K,) pixel indices (v * W + u) the cloud's points come from
    points: Optional[NDArray[np.float32]]  # (K, 3) camera frame, metres; None = geometry unchanged, send colours only


class CloudSampler:
    """Decides which pixels form the display cloud and when its geometry must be resent.

    A static camera sees (mostly) static geometry, so points are sent once and then only colours change.
    The geometry is resent when more than `refresh_fraction` of the sampled pixels moved by more than `tol`
    metres (someone walked through), at most `geometry_hz` times a second, or when the stride changes.
    """

    def __init__(self, *, step: int = 1, depth_min: float = 0.0, depth_max: float = np.inf,
                 tol: float = 0.05, refresh_fraction: float = 0.01, geometry_hz: float = 5.0) -> None:
        self.step = int(step)
        self.depth_min, self.depth_max = float(depth_min), float(depth_max)
        self.tol, self.refresh_fraction, self.geometry_hz = tol, refresh_fraction, geometry_hz
        self._ref: Optional[NDArray[np.float32]] = None  # (K,) depth of the sent points
        self._idx: Optional[NDArray[np.int64]] = None
        self._shape: Optional[tuple] = None
        self._last_geometry = -np.inf
        self.geometry_sends = 0

    def set_step(self, step: int) -> None:
        if int(step) != self.step:
            self.step = max(1, int(step))
            self._idx = None

    def invalidate(self) -> None:
        """Force the next sample to resend geometry (a seek, a new source, a new client)."""
        self._idx = None

    def sample(self, depth: NDArray[np.float32], intrinsics: Intrinsics, now: Optional[float] = None) -> CloudSample:
        """depth: (H, W) metres, 0 = no return. now: seconds (monotonic), for the geometry rate limit."""
        now = time.monotonic() if now is None else now
        h, w = depth.shape
        if self._idx is not None and self._shape == (h, w):
            d = depth.reshape(-1)[self._idx]
            moved = np.abs(d - self._ref) > self.tol
            if moved.mean() <= self.refresh_fraction or now - self._last_geometry < 1.0 / self.geometry_hz:
                return CloudSample(self._idx, None)
        vv, uu = np.mgrid[0:h:self.step, 0:w:self.step]
        grid = (vv * w + uu).reshape(-1)
        d = depth.reshape(-1)[grid]
        keep = (d > max(self.depth_min, 1e-6)) & (d <= self.depth_max)
        self._idx = grid[keep].astype(np.int64)
        self._ref = d[keep].astype(np.float32)
        self._shape = (h, w)
        self._last_geometry = now
        self.geometry_sends += 1
        return CloudSample(self._idx, unproject_pixels(depth, intrinsics, self._idx))


# ---------------------------------------------------------------- poses for scene nodes


def T_to_wxyz_position(T: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(4, 4) transform -> ((w, x, y, z) quaternion, (3,) translation) as viser nodes take them."""
    T = np.asarray(T, dtype=np.float64)
    return R_to_quat(T[:3, :3]), T[:3, 3].copy()


def gaze_cylinder_pose(T_camera_head: NDArray, length: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose of a cylinder (axis along its local z, centred) that spans `length` metres along the gaze (head +x)."""
    T = np.asarray(T_camera_head, dtype=np.float64)
    x, y, z = T[:3, 0], T[:3, 1], T[:3, 2]
    # local (x, y, z) of the cylinder = head (y, z, x): a right-handed frame whose z is the gaze
    R = np.stack([y, z, x], axis=1)
    return R_to_quat(R), T[:3, 3] + x * (length / 2.0)


def head_yaw_deg(T_world_head: NDArray) -> float:
    """Heading of the head (its +x) about the world z axis, degrees in (-180, 180]."""
    return float(np.degrees(R_to_euler(np.asarray(T_world_head)[:3, :3])[0]))


# ---------------------------------------------------------------- pacing, histories, events


class Pacer:
    """Rate limiter: ready(now) is True at most max_hz times a second."""

    def __init__(self, max_hz: float) -> None:
        self.max_hz = float(max_hz)
        self._next = -np.inf

    def ready(self, now: Optional[float] = None) -> bool:
        now = time.monotonic() if now is None else now
        if now < self._next:
            return False
        self._next = max(self._next + 1.0 / self.max_hz, now) if np.isfinite(self._next) else now + 1.0 / self.max_hz
        return True


class RateMeter:
    """Events per second over a sliding window."""

    def __init__(self, window_s: float = 2.0) -> None:
        self.window_s = window_s
        self._t: deque[float] = deque()

    def tick(self, now: Optional[float] = None) -> None:
        now = time.monotonic() if now is None else now
        self._t.append(now)
        while self._t and now - self._t[0] > self.window_s:
            self._t.popleft()

    def rate(self, now: Optional[float] = None) -> float:
        now = time.monotonic() if now is None else now
        while self._t and now - self._t[0] > self.window_s:
            self._t.popleft()
        if len(self._t) < 2:
            return 0.0
        return (len(self._t) - 1) / max(self._t[-1] - self._t[0], 1e-6)


class YawHistory:
    """Tracked (and true) head yaw over the last window_s seconds, for the yaw plot."""

    def __init__(self, window_s: float = 10.0) -> None:
        self.window_s = window_s
        self._rows: deque[tuple[float, float, float]] = deque()

    def add(self, t: float, tracked_deg: Optional[float], true_deg: Optional[float] = None) -> None:
        if self._rows and t < self._rows[-1][0]:
            self._rows.clear()  # a seek or a loop went back in time
        nan = float("nan")
        self._rows.append((t, nan if tracked_deg is None else tracked_deg, nan if true_deg is None else true_deg))
        while self._rows and t - self._rows[0][0] > self.window_s:
            self._rows.popleft()

    def clear(self) -> None:
        self._rows.clear()

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(t seconds relative to the newest sample, tracked deg, true deg); NaN where absent."""
        if not self._rows:
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        a = np.array(self._rows, dtype=np.float64)
        return a[:, 0] - a[-1, 0], a[:, 1], a[:, 2]


@dataclass
class Event:
    t: float  # source time, seconds
    kind: str  # "discovery", "alert", "info"
    text: str


class EventLog:
    """The last `keep` events (discoveries, alerts), newest first."""

    def __init__(self, keep: int = 10) -> None:
        self._events: deque[Event] = deque(maxlen=keep)
        self._lock = threading.Lock()

    def add(self, t: float, kind: str, text: str) -> None:
        with self._lock:
            self._events.append(Event(float(t), kind, text))

    def newest_first(self) -> list[Event]:
        with self._lock:
            return list(reversed(self._events))

    def as_markdown(self) -> str:
        icon = {"discovery": "✅", "alert": "⚠️"}
        ev = self.newest_first()
        if not ev:
            return "_no events yet_"
        return "\n".join(f"- `{e.t:7.2f}s` {icon.get(e.kind, '•')} {e.text}" for e in ev)


# ---------------------------------------------------------------- live parameters


@dataclass(frozen=True)
class ParamSpec:
    """One tunable as the config schema declares it."""

    path: str  # "thermal.heat_rate"
    doc: str
    unit: str
    min: Any
    max: Any
    choices: Optional[tuple]
    default: Any


def param_spec(path: str, config: Any = None) -> ParamSpec:
    """Metadata of config field `path` ("section.name"), read from the dataclass field's param(...)."""
    from .config import Config

    obj = config if config is not None else Config()
    *parents, name = path.split(".")
    for p in parents:
        obj = getattr(obj, p)
    fields = {f.name: f for f in dataclasses.fields(obj)}
    if name not in fields:
        raise ConfigError(f"{path}: unknown parameter; {'.'.join(parents) or 'top level'} has {', '.join(fields)}")
    m = fields[name].metadata
    return ParamSpec(path, m.get("doc", ""), m.get("unit", ""), m.get("min"), m.get("max"), m.get("choices"),
                     getattr(obj, name))


class LiveParams:
    """The one lock-protected place where live parameter changes go.

    GUI callbacks (any thread) call set(); the engine thread calls take_pending() each frame and applies
    what changed before the next frame; listeners (the panels of every client) hear each accepted change.
    Values are validated against the config schema, so a bad value never reaches the engine.
    """

    def __init__(self, config: Any) -> None:
        self._config = copy.deepcopy(config)
        self._lock = threading.Lock()
        self._pending: dict[str, Any] = {}
        self._listeners: list[Callable[[str, Any], None]] = []
        self.version = 0

    def get(self, path: str) -> Any:
        with self._lock:
            return self._get(path)

    def _get(self, path: str) -> Any:
        obj = self._config
        for p in path.split("."):
            obj = getattr(obj, p)
        return obj

    def set(self, path: str, value: Any) -> bool:
        """Validate and store; returns True when the value changed. Raises ConfigError when out of range."""
        from .config import check_field

        *parents, name = path.split(".")
        with self._lock:
            sect = self._config
            for p in parents:
                sect = getattr(sect, p)
            value = check_field(type(sect), name, value, path)
            if getattr(sect, name) == value:
                return False
            setattr(sect, name, value)
            self._pending[path] = value
            self.version += 1
            listeners = list(self._listeners)
        for cb in listeners:
            cb(path, value)
        return True

    def take_pending(self) -> dict[str, Any]:
        """Changes since the last call (path -> value), emptied."""
        with self._lock:
            out, self._pending = self._pending, {}
            return out

    def on_change(self, cb: Callable[[str, Any], None]) -> None:
        with self._lock:
            self._listeners.append(cb)

    def config(self) -> Any:
        """A copy of the whole current configuration."""
        with self._lock:
            return copy.deepcopy(self._config)


# ---------------------------------------------------------------- playback


class Playback:
    """Play/pause/step/seek/speed/loop for a finite source, as state the engine thread polls.

    Thread-safe: GUI callbacks change it, the engine thread asks due() and take_seek().
    """

    def __init__(self, *, frame_count: Optional[int], fps: float, seekable: bool, loop: bool = True) -> None:
        self.frame_count, self.fps, self.seekable = frame_count, float(fps) or 30.0, seekable
        self.loop = loop
        self.playing = True
        self.speed = 1.0
        self._steps = 0
        self._seek: Optional[int] = None
        self._next_due = 0.0
        self._lock = threading.Lock()

    @property
    def is_live(self) -> bool:
        return self.frame_count is None

    def play(self) -> None:
        with self._lock:
            self.playing = True

    def pause(self) -> None:
        with self._lock:
            self.playing = False

    def step(self, n: int = 1) -> None:
        with self._lock:
            self.playing = False
            self._steps += n

    def seek(self, index: int) -> None:
        if not self.seekable or self.frame_count is None:
            return
        with self._lock:
            self._seek = int(np.clip(index, 0, self.frame_count - 1))
            self._steps += 0 if self.playing else 1  # paused: show the frame sought

    def set_speed(self, speed: float) -> None:
        with self._lock:
            self.speed = float(np.clip(speed, 0.05, 16.0))

    def take_seek(self) -> Optional[int]:
        with self._lock:
            s, self._seek = self._seek, None
            return s

    def due(self, now: Optional[float] = None) -> float:
        """Seconds to wait before the next frame should be read (0 = read now; inf = paused, nothing to do)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if self.is_live:
                return 0.0
            if self._steps > 0:
                return 0.0
            if not self.playing:
                return math.inf
            return max(0.0, self._next_due - now)

    def consumed(self, now: Optional[float] = None) -> None:
        """The engine thread read one frame."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if self._steps > 0:
                self._steps -= 1
            period = 1.0 / (self.fps * self.speed)
            self._next_due = max(self._next_due + period, now) if now - self._next_due < period else now + period

    def at_end(self) -> bool:
        """The source ran out: True = seek to 0 and go on (loop), False = pause."""
        with self._lock:
            if self.loop and self.seekable:
                return True
            self.playing = False
            self._steps = 0
            return False


# ---------------------------------------------------------------- overlays, text, files


def draw_overlays(color: NDArray[np.uint8], boxes: list[tuple[tuple[int, int, int, int], str, str]],
                  text: str = "") -> NDArray[np.uint8]:
    """A copy of the (H, W, 3) RGB frame with boxes ((u0, v0, u1, v1), state, label) by state colour and a caption."""
    import cv2

    img = np.ascontiguousarray(color).copy()
    for (u0, v0, u1, v1), state, label in boxes:
        c = STATE_COLORS.get(state, (255, 255, 255))
        cv2.rectangle(img, (int(u0), int(v0)), (int(u1), int(v1)), c, 2)
        if label:
            cv2.putText(img, label, (int(u0), max(10, int(v0) - 4)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, c, 1, cv2.LINE_AA)
    if text:
        cv2.rectangle(img, (0, 0), (8 + 8 * len(text), 20), (0, 0, 0), -1)
        cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def write_ply(path: str | Path, points: NDArray, colors: NDArray[np.uint8], heat: Optional[NDArray] = None) -> Path:
    """Binary little-endian PLY of (N, 3) points with (N, 3) uint8 colours and an optional (N,) float heat."""
    points = np.asarray(points, np.float32).reshape(-1, 3)
    colors = np.asarray(colors, np.uint8).reshape(-1, 3)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if heat is not None:
        fields.append(("heat", "<f4"))
    rec = np.empty(len(points), dtype=fields)
    rec["x"], rec["y"], rec["z"] = points.T
    rec["red"], rec["green"], rec["blue"] = colors.T
    if heat is not None:
        rec["heat"] = np.asarray(heat, np.float32).reshape(-1)
    ply_type = {"<f4": "float", "u1": "uchar"}
    header = "ply\nformat binary_little_endian 1.0\n" + f"element vertex {len(points)}\n"
    header += "".join(f"property {ply_type[t]} {n}\n" for n, t in fields) + "end_header\n"
    path = Path(path)
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(rec.tobytes())
    return path


def timestamped_name(prefix: str, now: Optional[float] = None) -> str:
    """prefix-YYYYmmdd-HHMMSS-mmm, a folder name that sorts by time."""
    now = time.time() if now is None else now
    return f"{prefix}-{time.strftime('%Y%m%d-%H%M%S', time.localtime(now))}-{int(now * 1000) % 1000:03d}"


def safe_class_name(name: str) -> str:
    """A class name usable as a folder name (training crops DIR/CLASS/*.png); raises ConfigError if empty."""
    import re

    clean = re.sub(r"[^A-Za-z0-9_-]+", "_", name.strip()).strip("_")
    if not clean:
        raise ConfigError(f"class name {name!r}: use letters, digits, '_' or '-'")
    return clean


# ---------------------------------------------------------------- what the workbench shows of one frame


@dataclass
class InstanceView:
    """One OOI instance as drawn: a box with a label coloured by state."""

    name: str
    cls: str
    state: str  # "current" | "discovered" | "undiscovered"
    confidence: float  # 0..1
    center: NDArray[np.float64]  # (3,) camera frame, metres
    size: NDArray[np.float64]  # (3,) extent, metres
    box_px: Optional[tuple[int, int, int, int]] = None  # (u0, v0, u1, v1) in the colour frame, if in view

    @property
    def label(self) -> str:
        return f"{self.cls} {self.confidence:.0%} ({self.state})"


@dataclass
class RoiView:
    """One hot ROI cluster: its box in 3D and in the image, its crop and class scores per slice level."""

    center: NDArray[np.float64]  # (3,) camera frame
    size: NDArray[np.float64]  # (3,) extent, metres
    box_px: Optional[tuple[int, int, int, int]] = None
    crop: Optional[NDArray[np.uint8]] = None  # (h, w, 3) RGB
    scores: dict = dataclasses.field(default_factory=dict)  # slice percent -> {class: score}


@dataclass
class View:
    """Everything the workbench draws for one frame; built by view_from_result from whatever the engine returned."""

    frame: Any  # hpt4m.types.Frame
    T_world_camera: NDArray[np.float64]  # (4, 4) camera frame -> display world (z up)
    pose: Any = None  # HeadPose or None
    reason: str = ""  # why there is no pose
    true_T_camera_head: Optional[NDArray[np.float64]] = None
    pixel_heat: Optional[NDArray[np.float32]] = None  # (H, W) heat of each pixel's point in [0, 1], None = no map
    map_points: Optional[NDArray[np.float32]] = None  # (M, 3) warm voxel centres, the engine's world frame
    map_heat: Optional[NDArray[np.float32]] = None  # (M,)
    map_colors: Optional[NDArray[np.uint8]] = None  # (M, 3) their palette colours
    instances: list[InstanceView] = dataclasses.field(default_factory=list)
    rois: list[RoiView] = dataclasses.field(default_factory=list)
    frontiers: list[tuple[NDArray, NDArray]] = dataclasses.field(default_factory=list)  # (center, size) camera frame
    events: list[tuple[str, str]] = dataclasses.field(default_factory=list)  # (kind, text) new this frame
    timings_ms: dict = dataclasses.field(default_factory=dict)
    ooi_type: str = ""
    ooi_evidence: float = 0.0

    @property
    def discovered_text(self) -> str:
        oois = [i for i in self.instances]
        if not oois:
            return ""
        k = sum(i.state == "discovered" for i in oois)
        return f"discovered {k}/{len(oois)}"


def display_T_world_camera(frame: Any, config: Any = None) -> NDArray[np.float64]:
    """Camera pose for display: the frame's own, else the config's camera.T_world_camera, else a level camera 1.2 m up."""
    if getattr(frame, "T_world_camera", None) is not None:
        return np.asarray(frame.T_world_camera, np.float64)
    truth = getattr(frame, "truth", None)
    if truth is not None and truth.T_world_camera is not None:
        return np.asarray(truth.T_world_camera, np.float64)
    T = getattr(getattr(config, "camera", None), "T_world_camera", None)
    if T:
        return np.asarray(T, np.float64).reshape(4, 4)
    return DEFAULT_T_WORLD_CAMERA.copy()


def _g(obj: Any, *names: str, default: Any = None) -> Any:
    for n in names:
        if obj is not None and hasattr(obj, n):
            v = getattr(obj, n)
            if v is not None:
                return v
    return default


def _roi_view(roi: Any, frame: Any, T_camera_world: NDArray) -> RoiView:
    """An engine ROI (pixel box + world centroid) as a camera-frame box: its pixel box at the centroid's depth."""
    from .thermal.slicing import roi_crop

    c = (T_camera_world[:3, :3] @ np.asarray(roi.centroid_world, np.float64)) + T_camera_world[:3, 3]
    u0, v0, u1, v1 = (int(x) for x in roi.box)
    intr = frame.intrinsics
    z = max(float(c[2]), 0.1)
    wx, wy = (u1 - u0) * z / intr.fx, (v1 - v0) * z / intr.fy
    return RoiView(center=c, size=np.array([wx, wy, min(wx, wy)]), box_px=(u0, v0, u1, v1),
                   crop=roi_crop(frame.color, roi), scores=dict(_g(roi, "scores", default={})))


def view_from_result(frame: Any, result: Any = None, config: Any = None) -> View:
    """Adapt the engine's FrameResult (or None: frame only) to what the workbench draws. The only place that
    knows the result's field names, so the engine can grow without the workbench changing."""
    from .geometry import invert_T

    v = View(frame=frame, T_world_camera=display_T_world_camera(frame, config))
    if frame.truth is not None:
        v.true_T_camera_head = np.asarray(frame.truth.T_camera_head, np.float64)
    if result is None:
        return v
    track = _g(result, "track")
    v.pose = _g(result, "pose", default=_g(track, "pose"))
    v.reason = _g(track, "reason", default="")
    T_camera_world = invert_T(np.asarray(_g(result, "T_world_camera", default=np.eye(4)), np.float64))
    uv, ph = _g(result, "point_uv"), _g(result, "point_heat")
    if uv is not None and ph is not None:
        uv = np.asarray(uv).reshape(-1, 2)
        # the engine may scale its stride with the resolution: the grid its pixels lie on says which it used
        stride = int(np.gcd.reduce(uv.reshape(-1))) if len(uv) and uv.any() else 1
        v.pixel_heat = heat_image(frame.depth.shape, uv, ph, max(1, stride))
    if _g(result, "voxel_centres") is not None:
        v.map_points = np.asarray(result.voxel_centres, np.float32)
        v.map_heat = np.asarray(result.voxel_heat, np.float32)
        v.map_colors = np.asarray(_g(result, "voxel_colors", default=heat_palette(v.map_heat)), np.uint8)
    v.timings_ms = dict(_g(result, "timings_ms", default={}))
    v.rois = [_roi_view(r, frame, T_camera_world) for r in (_g(result, "rois", default=[]) or [])]
    ooi = _g(result, "ooi")
    for inst in _g(ooi, "instances", default=[]) or []:
        v.instances.append(InstanceView(
            name=str(_g(inst, "name", "id", default="?")), cls=str(_g(inst, "cls", "class_name", default="?")),
            state=str(_g(inst, "state", default="undiscovered")), confidence=float(_g(inst, "confidence", default=0.0)),
            center=np.asarray(_g(inst, "center", "position_camera", default=np.zeros(3)), float),
            size=np.asarray(_g(inst, "size", default=np.full(3, 0.15)), float), box_px=_g(inst, "box_px", "box")))
    frontiers = _g(ooi, "frontiers", default=[])
    frontiers = _g(frontiers, "frontiers", default=frontiers)  # a FrontierResult holds its list
    for fr in frontiers if isinstance(frontiers, (list, tuple)) else []:
        v.frontiers.append((np.asarray(_g(fr, "center", default=np.zeros(3)), float),
                            np.asarray(_g(fr, "size", default=np.full(3, 0.5)), float)))
    for e in _g(ooi, "events", default=[]) or []:
        v.events.append((str(_g(e, "kind", default="info")), str(_g(e, "text", default=e))))
    v.ooi_type = str(_g(ooi, "ooi_type", "type", default=""))
    ev = _g(ooi, "evidence", default=0.0)
    ev = _g(ev, "score", "confidence", "probability", default=ev)  # a TypeEvidence: its score
    if isinstance(ev, dict):  # per class: the best
        ev = max((float(_g(x, "score", "confidence", default=x)) for x in ev.values()), default=0.0)
    v.ooi_evidence = float(ev) if isinstance(ev, (int, float)) else 0.0
    return v


def source_choices(scenes: list[str], scenes_dir: str | Path, recordings_dir: str | Path) -> list[str]:
    """What the browser's source picker may open: configured scenes that exist, and recordings (folders with
    meta.yaml) directly inside the configured recordings folder. Nothing else is ever opened from the browser."""
    out = [f"synthetic:{s}" for s in scenes if (Path(scenes_dir) / f"{s}.yaml").is_file()]
    rec = Path(recordings_dir)
    if rec.is_dir():
        out += [str(p) for p in sorted(rec.iterdir()) if (p / "meta.yaml").is_file()]
    return out
