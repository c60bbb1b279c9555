"""Display decisions for the workbench: colouring, decimation, pacing, playback, live parameters, histories.

Everything here is pure numpy/OpenCV (no UI library): the workbench in app/ only wires these
to viser. Cloud points are in the camera frame (OpenCV: x right, y down, z forward); map things
(voxels, ROIs, OOI instances, frontiers) in the map's world frame, as the engine gives them (see
View); colours are (N, 3) uint8 RGB; heat is float in [0, 1].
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
from typing import TYPE_CHECKING, Any, Callable, Optional

import numpy as np
from numpy.typing import NDArray

from .errors import ConfigError
from .geometry import R_to_euler, R_to_quat
from .types import Intrinsics

if TYPE_CHECKING:
    from .engine import FrameResult
    from .ooi.stage import OOIResult
    from .thermal.slicing import ROI
    from .types import Frame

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
        """One line per event, newest first: "`  12.3 s` discovered green_bottle #2 (2/3)"; alerts in bold.
        (No emoji: headless and minimal browsers lack the font.)"""
        ev = self.newest_first()
        if not ev:
            return "_no events yet_"
        return "  \n".join(f"`{e.t:6.1f} s` " + (f"**alert: {e.text}**" if e.kind == "alert" else e.text) for e in ev)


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

INSTANCE_BOX = 0.25
"""Side of the cube drawn round an OOI instance (the OOI map keeps a position, not an extent), metres."""


@dataclass
class InstanceView:
    """One OOI instance as drawn: a box with a label coloured by state."""

    id: int
    cls: str
    state: str  # "current" | "discovered" | "undiscovered"
    score: float  # 0..1, mean classifier score of its class
    center_world: NDArray[np.float64]  # (3,) map world frame, metres
    size: NDArray[np.float64]  # (3,) extent, metres
    box_px: Optional[tuple[int, int, int, int]] = None  # (u0, v0, u1, v1) in the colour frame, if in view

    @property
    def label(self) -> str:
        return f"{self.cls} #{self.id} · {self.state}"  # the colour says the state too; the score is in the panel


@dataclass
class RoiView:
    """One hot ROI cluster: its box in 3D and in the image, its crop."""

    center_world: NDArray[np.float64]  # (3,) heat-weighted centre, map world frame
    size: NDArray[np.float64]  # (3,) extent, metres (the pixel box at the centre's depth)
    box_px: tuple[int, int, int, int]  # (u0, v0, u1, v1)
    crop: NDArray[np.uint8]  # (h, w, 3) RGB


@dataclass
class View:
    """Everything the workbench draws for one frame, built by view_from_result.

    One display frame: the map's world frame (the engine's T_world_camera maps camera points into it).
    Camera-frame things (cloud, head pose, gaze) hang under T_world_camera; world things (voxels, ROIs, OOIs,
    frontiers) are given in the world frame. T_display_world puts that world upright (z up) in the viewer.
    """

    frame: Any  # hpt4m.types.Frame
    T_world_camera: NDArray[np.float64]  # (4, 4) camera frame -> map world
    T_display_world: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.eye(4))  # map world -> viewer (z up)
    pose: Any = None  # HeadPose (camera frame) or None
    reason: str = ""  # why there is no pose
    track_detail: Any = None  # the tracker's own detail (status_lines(), draw(image)) when it has one
    true_T_camera_head: Optional[NDArray[np.float64]] = None
    pixel_heat: Optional[NDArray[np.float32]] = None  # (H, W) heat of each pixel's point in [0, 1], None = no map
    map_points: Optional[NDArray[np.float32]] = None  # (M, 3) warm voxel centres, map world frame
    map_heat: Optional[NDArray[np.float32]] = None  # (M,)
    map_colors: Optional[NDArray[np.uint8]] = None  # (M, 3) their palette colours
    instances: list[InstanceView] = dataclasses.field(default_factory=list)
    rois: list[RoiView] = dataclasses.field(default_factory=list)
    frontiers: list[tuple[NDArray, NDArray]] = dataclasses.field(default_factory=list)  # (centre, extent) world
    coverage_percent: Optional[float] = None  # share of the seen cells the gaze has reached
    events: list[tuple[float, str, str]] = dataclasses.field(default_factory=list)  # (t s, kind, text) new this frame
    search_scores: dict = dataclasses.field(default_factory=dict)  # latest slice search: level % -> {class: score}
    timings_ms: dict = dataclasses.field(default_factory=dict)
    ooi_type: str = ""
    ooi_evidence: float = 0.0  # 0..1: the type's share of all accumulated type evidence
    ooi_dwells: int = 0  # confident dwells on the type
    alert: bool = False  # the subject left with instances undiscovered
    n_discovered: int = 0

    @property
    def discovered_text(self) -> str:
        if not self.instances:
            return ""
        return f"discovered {self.n_discovered}/{len(self.instances)}"

    @property
    def up_world(self) -> NDArray[np.float64]:
        """(3,) the viewer's up (+z) expressed in the map world frame."""
        return np.asarray(self.T_display_world, np.float64)[2, :3].copy()


def display_T_world_camera(frame: Any, config: Any = None) -> NDArray[np.float64]:
    """Camera pose for display: the frame's own, else the config's camera.T_world_camera, else a level camera 1.2 m up."""
    if frame.T_world_camera is not None:
        return np.asarray(frame.T_world_camera, np.float64)
    if frame.truth is not None and frame.truth.T_world_camera is not None:
        return np.asarray(frame.truth.T_world_camera, np.float64)
    T = None if config is None else config.camera.T_world_camera
    if T:
        return np.asarray(T, np.float64).reshape(4, 4)
    return DEFAULT_T_WORLD_CAMERA.copy()


def event_line(event: dict) -> tuple[float, str, str]:
    """An OOI map event (hpt4m.ooi.ooi_map: a plain dict) -> (t seconds, kind, one readable line).

    kind is "discovery", "alert" or "info"; the line reads like "discovered green_bottle #2 (2/3)".
    """
    t, name = float(event.get("t", 0.0)), str(event.get("event", "?"))
    if name == "instance_discovered":
        return t, "discovery", f"discovered {event['cls']} #{event['id']} ({event['discovered']})"
    if name == "ooi_type":
        prev = event.get("previous")
        return t, "info", f"object type: {event['cls']}" + (f" (was {prev})" if prev else "")
    if name == "subject_lost":
        left = ", ".join(f"#{u['id']}" for u in event.get("undiscovered", []))
        return t, "alert", f"subject lost for {event['lost_s']:.1f} s; {event['cls']} {left} undiscovered"
    rest = ", ".join(f"{k} {v}" for k, v in event.items() if k not in ("event", "t", "frame"))
    return t, "info", f"{name.replace('_', ' ')}{': ' + rest if rest else ''}"


def project_box(T_camera_world: NDArray, intrinsics: Intrinsics, center_world: NDArray,
                size: float) -> Optional[tuple[int, int, int, int]]:
    """Pixel box (u0, v0, u1, v1) of a cube of side `size` m centred at a world point; None when behind the
    camera or outside the image."""
    c = T_camera_world[:3, :3] @ np.asarray(center_world, np.float64) + T_camera_world[:3, 3]
    if c[2] <= 0.05:
        return None
    u, v = intrinsics.fx * c[0] / c[2] + intrinsics.cx, intrinsics.fy * c[1] / c[2] + intrinsics.cy
    hu, hv = intrinsics.fx * size / 2 / c[2], intrinsics.fy * size / 2 / c[2]
    u0, v0 = max(0, int(u - hu)), max(0, int(v - hv))
    u1, v1 = min(intrinsics.width - 1, int(u + hu)), min(intrinsics.height - 1, int(v + hv))
    return (u0, v0, u1, v1) if u1 > u0 and v1 > v0 else None


def _roi_view(roi: "ROI", frame: Any, T_camera_world: NDArray) -> RoiView:
    """An engine ROI (pixel box + world centroid) as a world box: its pixel box's size at the centroid's depth."""
    from .thermal.slicing import roi_crop

    z = max(float((T_camera_world[:3, :3] @ roi.centroid_world + T_camera_world[:3, 3])[2]), 0.1)
    u0, v0, u1, v1 = (int(x) for x in roi.box)
    intr = frame.intrinsics
    wx, wy = (u1 - u0) * z / intr.fx, (v1 - v0) * z / intr.fy
    return RoiView(center_world=np.asarray(roi.centroid_world, np.float64), size=np.array([wx, wx, wy]),
                   box_px=(u0, v0, u1, v1), crop=roi_crop(frame.color, roi))


def _add_ooi(v: View, ooi: "OOIResult", T_camera_world: NDArray) -> None:
    for inst in ooi.instances:
        v.instances.append(InstanceView(
            id=inst.id, cls=inst.cls, state=inst.state, score=float(np.clip(inst.score, 0.0, 1.0)),
            center_world=np.asarray(inst.position_world, np.float64), size=np.full(3, INSTANCE_BOX),
            box_px=project_box(T_camera_world, v.frame.intrinsics, inst.position_world, INSTANCE_BOX)))
    v.n_discovered = ooi.n_discovered
    if ooi.frontiers is not None:
        v.coverage_percent = ooi.frontiers.coverage_percent
        v.frontiers = [(np.asarray(f.centroid_world, float), np.asarray(f.extent, float)) for f in ooi.frontiers.frontiers]
    v.events = [event_line(e) for e in ooi.events]
    if ooi.search is not None:
        v.search_scores = ooi.search.table()
    v.alert = ooi.alert
    if ooi.ooi_type is not None:
        v.ooi_type = ooi.ooi_type
        total = sum(e.score for e in ooi.evidence.values())
        ev = ooi.evidence.get(ooi.ooi_type)
        if ev is not None:
            v.ooi_evidence = float(ev.score / total) if total > 0 else 0.0
            v.ooi_dwells = ev.dwells


def view_from_result(frame: "Frame", result: Optional["FrameResult"] = None, config: Any = None, *,
                     stride: Optional[int] = None) -> View:
    """The engine's FrameResult (None: the frame alone) as what the workbench draws.

    stride: the engine's thermal.stride (its points each stand for a stride x stride pixel cell); default
    the config's. The frame's display pose (display_T_world_camera) puts the map world upright when the
    engine mapped without a camera pose (T_world_camera = identity: its world is the camera frame).
    """
    from .geometry import invert_T

    T_display_camera = display_T_world_camera(frame, config)
    T_wc = T_display_camera if result is None else np.asarray(result.T_world_camera, np.float64)
    v = View(frame=frame, T_world_camera=T_wc, T_display_world=T_display_camera @ invert_T(T_wc))
    if frame.truth is not None:
        v.true_T_camera_head = np.asarray(frame.truth.T_camera_head, np.float64)
    if result is None:
        return v
    v.pose, v.reason = result.pose, result.track.reason
    v.track_detail = getattr(result.track, "detail", None)
    if stride is None:
        stride = config.thermal.stride if config is not None else 1
    v.pixel_heat = heat_image(frame.depth.shape, result.point_uv, result.point_heat, stride)
    v.map_points, v.map_heat, v.map_colors = result.voxel_centres, result.voxel_heat, result.voxel_colors
    v.timings_ms = dict(result.timings_ms)
    T_cw = invert_T(T_wc)
    v.rois = [_roi_view(r, frame, T_cw) for r in result.rois]
    if result.ooi is not None:
        _add_ooi(v, result.ooi, T_cw)
    return v


def source_choices(scenes: list[str], scenes_dir: str | Path, recordings_dir: str | Path) -> list[str]:
    """What the browser's source picker may open: configured scenes that exist, and recordings (folders with
    meta.yaml) directly inside the configured recordings folder. Nothing else is ever opened from the browser."""
    out = [f"synthetic:{s}" for s in scenes if (Path(scenes_dir) / f"{s}.yaml").is_file()]
    rec = Path(recordings_dir)
    if rec.is_dir():
        out += [str(p) for p in sorted(rec.iterdir()) if (p / "meta.yaml").is_file()]
    return out
