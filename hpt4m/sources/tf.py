"""A ROS tf tree read from a bag: static and timed transforms, interpolated to an image's timestamp and
composed along the tree.

Edges are T_parent_child (4, 4): p_parent = T @ p_child, as a geometry_msgs/TransformStamped gives them
(header.frame_id = parent, child_frame_id = child). Timed edges are interpolated linearly in translation
and by slerp in rotation between the two samples round the query time; a query outside the samples (more
than `tolerance` seconds), or across a gap wider than `max_gap`, is an error, not an extrapolation.

Camera frames: ROS optical frames (names ending in `optical_frame` or `_optical`) already have OpenCV's axes
(x right, y down, z forward). Any other frame is a REP-103 body frame (x forward, y left, z up), such as
`camera_link`; `optical_pose` turns its pose into the optical frame's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Optional

import numpy as np
from numpy.typing import NDArray

from ..errors import FrameError, SourceError
from ..geometry import make_T, quat_to_R

# T_body_optical: the optical frame's axes (x right, y down, z forward) in a REP-103 body frame (x fwd, y left, z up)
T_BODY_OPTICAL = make_T(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]), np.zeros(3))

TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf2_msgs/TFMessage")
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/PoseStamped",
              "geometry_msgs/msg/PoseWithCovarianceStamped", "geometry_msgs/PoseWithCovarianceStamped",
              "nav_msgs/msg/Odometry", "nav_msgs/Odometry")


class TransformError(FrameError):
    """No transform between two frames at a time (a frame not in the tree, or a gap in its samples)."""


def is_optical(frame: str) -> bool:
    """A ROS optical frame (OpenCV axes) by its name: `..._optical_frame` or `..._optical`."""
    return frame.endswith(("optical_frame", "_optical"))


def optical_pose(T_world_frame: NDArray, frame: str) -> NDArray[np.float64]:
    """T_world_camera in OpenCV axes of a camera whose tf frame is `frame` (a body frame is turned)."""
    return np.asarray(T_world_frame, dtype=np.float64) if is_optical(frame) else T_world_frame @ T_BODY_OPTICAL


def clean_frame(name: str) -> str:
    """ROS1 frame ids may start with '/'; tf2 drops it."""
    return str(name).lstrip("/")


def slerp(q0: NDArray, q1: NDArray, a: NDArray) -> NDArray[np.float64]:
    """(N, 4) unit quaternions (w, x, y, z) between q0 and q1 (N, 4) at fractions a (N,), the short way round."""
    q0, q1 = np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64).copy()
    a = np.asarray(a, dtype=np.float64)[:, None]
    dot = np.sum(q0 * q1, axis=1)
    q1[dot < 0] *= -1
    dot = np.abs(dot)[:, None]
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    s = np.sin(theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = np.where(s > 1e-9, np.sin((1 - a) * theta) / s, 1 - a)
        w1 = np.where(s > 1e-9, np.sin(a * theta) / s, a)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@dataclass
class _Edge:
    parent: str
    static: bool
    times: list = field(default_factory=list)  # seconds
    trans: list = field(default_factory=list)  # (3,)
    quats: list = field(default_factory=list)  # (w, x, y, z)

    def freeze(self) -> None:
        order = np.argsort(np.asarray(self.times, dtype=np.float64), kind="stable")
        self.t = np.asarray(self.times, dtype=np.float64)[order]
        self.p = np.asarray(self.trans, dtype=np.float64).reshape(-1, 3)[order]
        self.q = np.asarray(self.quats, dtype=np.float64).reshape(-1, 4)[order]


class TransformTree:
    """The tf tree of a bag: `add` every transform, then `lookup(target, source, t)` -> T_target_source."""

    def __init__(self, *, tolerance: float = 0.05, max_gap: float = 0.5) -> None:
        self.tolerance, self.max_gap = float(tolerance), float(max_gap)
        self._edges: dict[str, _Edge] = {}  # child -> its edge to the parent
        self._frozen = False

    def add(self, parent: str, child: str, t: float, translation: Iterable[float], quat_wxyz: Iterable[float], *,
            static: bool = False) -> None:
        """One transform T_parent_child at time t (seconds; ignored for a static one)."""
        parent, child = clean_frame(parent), clean_frame(child)
        if parent == child:
            raise SourceError(f"tf: a transform from {child!r} to itself")
        e = self._edges.get(child)
        if e is None or (static and not e.static):
            e = self._edges[child] = _Edge(parent, static)
        elif e.parent != parent:
            raise SourceError(f"tf: frame {child!r} has two parents, {e.parent!r} and {parent!r}; a tf tree has one")
        if static:
            e.times, e.trans, e.quats = [0.0], [list(translation)], [list(quat_wxyz)]
        elif not e.static:
            e.times.append(float(t))
            e.trans.append(list(translation))
            e.quats.append(list(quat_wxyz))
        self._frozen = False

    def _freeze(self) -> None:
        if not self._frozen:
            for e in self._edges.values():
                e.freeze()
            self._frozen = True

    def __bool__(self) -> bool:
        return bool(self._edges)

    @property
    def frames(self) -> list[str]:
        """Every frame in the tree, sorted."""
        return sorted(set(self._edges) | {e.parent for e in self._edges.values()})

    def roots(self) -> list[str]:
        """Frames with no parent (the world frames of their trees), sorted."""
        return sorted({e.parent for e in self._edges.values()} - set(self._edges))

    def chain(self, frame: str) -> list[str]:
        """`frame`, its parent, ..., its root."""
        out, seen = [frame], {frame}
        while out[-1] in self._edges:
            p = self._edges[out[-1]].parent
            if p in seen:
                raise SourceError(f"tf: the tree has a loop through {p!r}")
            out.append(p)
            seen.add(p)
        return out

    def root_of(self, frame: str) -> str:
        return self.chain(clean_frame(frame))[-1]

    def is_static(self, frame: str, base: Optional[str] = None) -> bool:
        """Every edge between `frame` and `base` (default: its root) is static."""
        up = self.chain(clean_frame(frame))
        if base is not None:
            down = self.chain(clean_frame(base))
            common = next((f for f in up if f in set(down)), up[-1])
            edges = up[: up.index(common)] + (down[: down.index(common)] if common in down else down)
        else:
            edges = up[:-1]
        return all(self._edges[f].static for f in edges)

    def time_range(self) -> Optional[tuple[float, float]]:
        """(first, last) time of the timed transforms; None when all are static."""
        self._freeze()
        ts = [e.t for e in self._edges.values() if not e.static and len(e.t)]
        return (min(float(t[0]) for t in ts), max(float(t[-1]) for t in ts)) if ts else None

    def _edge_T(self, child: str, t: float) -> NDArray[np.float64]:
        e = self._edges[child]
        if e.static or len(e.t) == 1 and abs(t - e.t[0]) <= self.tolerance:
            return make_T(quat_to_R(e.q[0]), e.p[0])
        what = f"tf {e.parent} -> {child}"
        if t < e.t[0] - self.tolerance or t > e.t[-1] + self.tolerance:
            raise TransformError(f"{what}: no transform at t={t:.3f} s; its samples span {e.t[0]:.3f}..{e.t[-1]:.3f} s "
                                 f"(no extrapolation beyond {self.tolerance} s)")
        j = int(np.clip(np.searchsorted(e.t, t), 1, len(e.t) - 1))
        t0, t1 = e.t[j - 1], e.t[j]
        if t1 - t0 > self.max_gap and t0 < t < t1:
            raise TransformError(f"{what}: a gap of {t1 - t0:.3f} s in its samples ({t0:.3f}..{t1:.3f} s) at "
                                 f"t={t:.3f} s; more than max_gap {self.max_gap} s to interpolate over")
        a = float(np.clip((t - t0) / (t1 - t0), 0.0, 1.0)) if t1 > t0 else 0.0
        q = slerp(e.q[j - 1][None], e.q[j][None], np.array([a]))[0]
        return make_T(quat_to_R(q), (1 - a) * e.p[j - 1] + a * e.p[j])

    def lookup(self, target: str, source: str, t: float) -> NDArray[np.float64]:
        """T_target_source (4, 4) at time t (seconds): p_target = T @ p_source, composed along the tree."""
        self._freeze()
        target, source = clean_frame(target), clean_frame(source)
        known = self.frames
        for f in (target, source):
            if f not in known:
                raise TransformError(f"tf: frame {f!r} is not in the tree; frames: {', '.join(known) or 'none'}")
        up_s, up_t = self.chain(source), self.chain(target)
        if up_s[-1] != up_t[-1]:
            raise TransformError(f"tf: {source!r} (root {up_s[-1]!r}) and {target!r} (root {up_t[-1]!r}) are in "
                                 "different trees; no transform joins them")
        common = next(f for f in up_s if f in set(up_t))

        def to_common(chain: list[str]) -> NDArray[np.float64]:
            T = np.eye(4)
            for f in chain[: chain.index(common)]:
                T = self._edge_T(f, t) @ T
            return T

        T_common_source, T_common_target = to_common(up_s), to_common(up_t)
        R, p = T_common_target[:3, :3], T_common_target[:3, 3]
        return make_T(R.T, -R.T @ p) @ T_common_source


def add_tf_message(tree: TransformTree, msg, *, static: bool) -> None:
    """Every geometry_msgs/TransformStamped of a tf2_msgs/TFMessage into `tree`."""
    for ts in msg.transforms:
        tr, q = ts.transform.translation, ts.transform.rotation
        tree.add(ts.header.frame_id, ts.child_frame_id, stamp_seconds(ts.header.stamp), (tr.x, tr.y, tr.z),
                 (q.w, q.x, q.y, q.z), static=static)


def pose_edge(msg, topic: str) -> tuple[str, str, float, tuple, tuple]:
    """(parent, child, t, translation, quat_wxyz) of a pose message. nav_msgs/Odometry names its child frame;
    a PoseStamped (or PoseWithCovarianceStamped) on /a/b becomes the pose of frame `a/b` in its header's frame."""
    child = getattr(msg, "child_frame_id", "") or topic.strip("/")
    pose = msg.pose.pose if hasattr(msg.pose, "pose") else msg.pose
    p, q = pose.position, pose.orientation
    return msg.header.frame_id, child, stamp_seconds(msg.header.stamp), (p.x, p.y, p.z), (q.w, q.x, q.y, q.z)


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time (sec, nanosec) or ROS1 time (secs, nsecs) in seconds."""
    sec = getattr(stamp, "sec", None)
    if sec is None:
        return float(stamp.secs) + 1e-9 * float(stamp.nsecs)
    return float(sec) + 1e-9 * float(stamp.nanosec)
