"""Several people with the face tracker (issue 24): one FaceTracker per person, stable ids, re-identification.

    tracker = PeopleTracker(FaceTracker(...), max_people=4)   # the registry's factory: make_people_tracker
    result = tracker.update(frame)    # result.people: [PersonTrack(id, pose, source, detail, reason)], left_out
                                      # result.pose: the primary person's (the lowest id tracked now)

Each person keeps their own FaceTracker state (ROI, filter, head model, body track, walk prior) in a
_PersonFaceTracker, a shallow copy of the first that shares its LiteRT models (detector, landmarks, canonical
face), so memory and start-up do not grow with the people. Per frame:

1. the tracks that can follow themselves (a recent pose) run, nearest first; one whose ROI lies behind a nearer
   person's face this frame is not run (hidden: held); each one's detector skips the faces other tracks hold;
2. every `people_detect_every` frames, and every frame while someone is held or nobody is tracked, BlazeFace runs
   over the whole frame; a face no track holds (box or 3D head position) goes to a held person near where they
   were, else to a dropped person whose appearance matches (within people_reid_window), else to a new track
   (the nearest first, up to max_people; the rest are counted in left_out); a new track gets an id at its
   first pose (a poster's flat face never gets one: rejected as today);
3. a track that jumped onto someone else's head is held instead; two heads whose depth merges keep their ids at
   low confidence; a person not seen for people_hold is dropped (kept for re-identification).

With others in view, a face-tracked person's shoulders (the body model depth-only tracking leans on) can be
registered on every people_body_every-th head-model update only (off by default: it costs depth-only accuracy on
trio-crossing): that ICP, with the normals of a model that grows each time, is the costliest step of a face-tracked
frame (about a quarter of the two people's time on duo-search-room).

A person back side-on (re-identified, or held while hidden, with the face turned past cold_start_yaw_deg) restarts
from depth alone when people_depth_return is on: the head model FaceTracker built while they were tracked (kept on
the person: FaceTracker starts it afresh after a gap) is registered to the head's depth from a few turns on the side
the landmarks see, and the restarted pose stays at low confidence until a frontal face confirms it.

Appearance is a colour model (hue-saturation histograms of the face, the hair above it and the clothes below,
only pixels at the head's depth): no weights, well under a millisecond, and it sees a person whose face is turned
away (hair, clothes), which a face embedding (dlib's 128-D, 126 MB of weights, a frontal face needed) does not.

With one person in view (one track, nothing left out) every step of a track is FaceTracker's own: the poses are
FaceTracker's to the bit (tests/tracking/face/test_people.py).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ...geometry import make_T, project_points, unproject_pixels
from ...types import Frame, PersonTrack, TrackResult
from ..filter import PoseFilter
from .body import BodyTrack
from .detail import STATE_DEPTH, STATE_FACE, FaceDetail
from .detector import FaceBox
from .fit import vertical_turn
from .headmodel import HeadModel, head_points
from .motion import HeadTrack
from .tracker import FaceTracker

if TYPE_CHECKING:
    from ...config import TrackerConfig

_SOURCE = {STATE_FACE: "face", STATE_DEPTH: "depth"}
_CLAIM_DISTANCE = 0.3  # m: a detection this close to a track's head is that track's face
_FACE_TO_CENTRE = 0.09  # m: the head centre lies about this far behind the nose tip
_MERGE_HELD = 0.5  # s: a person held this long or less still counts where last seen for the depth-merge flag
# A person back side-on (restart_from_depth): the turns about the vertical the stored head model is registered from,
# degrees added to the landmarks' own turn, away from the camera (past their range they under-estimate it by 30-50°)
_RETURN_YAWS = (0.0, 15.0, 30.0, 45.0, 60.0)
_RETURN_MAX_OFF = 75.0  # degrees: the restarted pose turns at most this from the landmarks' turn
_RETURN_MAX_FACING = 100.0  # degrees from the camera: a face was detected, so the head does not face away
_SURFACE_TO_CENTRE = 0.045  # m: a visible head's depth centroid lies about half a head radius before its centre
_RETURN_COARSE = 0.05  # m: the first ICP's correspondence distance (the guessed centre is a few cm off)


def make_people_tracker(tracker_cfg: "TrackerConfig") -> "PeopleTracker":
    """The registry's factory for tracker "face": FaceTracker's settings, tracker.max_people people."""
    f = tracker_cfg.filter
    first = _PersonFaceTracker(tracker_cfg.section("face"), PoseFilter.from_config(f) if f.enabled else None,
                               max_turn_rate_deg=tracker_cfg.limits.max_turn_rate_deg,
                               lost_after=tracker_cfg.limits.lost_after)
    return PeopleTracker(first, max_people=tracker_cfg.max_people, max_head_speed=tracker_cfg.limits.max_head_speed)


class _PersonFaceTracker(FaceTracker):
    """FaceTracker for one of several people: the multi tracker may hand it its detection (seed), and unless it is
    alone it does not take faces other tracks hold (exclude) or faces away from its own head."""

    seed: Optional[list] = None  # FaceBoxes to choose from (FaceTracker's own choice: nearest the camera)
    unconfirmed: bool = False  # on a depth-only restart (restart_from_depth) no frontal face has confirmed yet
    alone: bool = True
    exclude: list = []  # (u0, v0, u1, v1) boxes of the faces other tracks hold this frame

    def spawn(self) -> "_PersonFaceTracker":
        """A tracker for another person: the same settings and models (shared), its own state."""
        new = copy.copy(self)
        new.filter = copy.deepcopy(self.filter)
        cfg = self.cfg
        new.track = HeadTrack(cfg.walk_window)
        new.body = BodyTrack(cfg.model_voxel, cfg.model_max_points, reach=cfg.body_reach, drop=cfg.body_drop,
                             max_distance=2 * cfg.icp_max_distance, iterations=cfg.icp_iterations,
                             min_fitness=cfg.icp_min_fitness, max_points_icp=cfg.icp_points)
        new.seed, new.alone, new.exclude, new.unconfirmed = None, True, [], False
        new.reset()
        return new

    def kept_model(self) -> Optional[tuple[HeadModel, HeadModel, Optional[NDArray]]]:
        """The head model (and the head-and-shoulders one, the usual up) built while this person was tracked, or None;
        FaceTracker.update starts them afresh after lost_after without a pose, so the multi tracker keeps them first."""
        return (self.model, self.walk_model, self.up) if len(self.model) else None

    def restart_from_depth(self, frame: Frame, centre_guess: NDArray, kept: tuple, *, confidence: float
                           ) -> tuple[Optional[TrackResult], str]:
        """A person back in view whose face is turned too far for a cold start: their stored head model registered by
        ICP to the depth round the head, from a few turns about the vertical (_RETURN_YAWS), the best fit kept when it
        explains icp_min_fitness of the head's depth and turns the face towards the camera. On success the tracker
        goes on depth-only from that pose (with the stored models) at most at `confidence`; (result, why not)."""
        t0 = time.perf_counter()
        cfg = self.cfg
        model, walk_model, up = kept
        # FaceTracker.update has just started the models afresh (the gap): the stored ones stay, fit or not, for the
        # next try and for a face within max_face_yaw_deg, which a head model can check (_refine_turned)
        self.model, self.walk_model, self.up = model, walk_model, up
        if not frame.registered:
            return None, "depth not registered to colour"
        if float(np.linalg.norm(centre_guess)) > cfg.depth_only_max_range:
            return None, "head past depth_only_max_range"
        pts = head_points(frame, make_T(np.eye(3), centre_guess), cfg.head_radius, max_points=cfg.icp_points)
        if len(pts) < 50:
            return None, "too few depth points round the face"
        c = pts.mean(0)
        c = c + _SURFACE_TO_CENTRE * c / np.linalg.norm(c)
        u = np.asarray(up, dtype=np.float64) if up is not None else np.array([0.0, -1.0, 0.0])  # camera y is down
        to_cam = -c - float(-c @ u) * u
        to_cam /= max(float(np.linalg.norm(to_cam)), 1e-9)
        side = np.cross(u, to_cam)

        def turn(T: NDArray) -> float:  # the head's forward about the vertical, degrees from facing the camera
            return float(np.degrees(np.arctan2(T[:3, 0] @ side, T[:3, 0] @ to_cam)))

        if self.color_pose is None or self.color_pose[0] != frame.index:
            return None, "no landmarks this frame to tell which way the face is turned"
        seen = turn(self.color_pose[1])  # a round head fits nearly as well at any turn: the landmarks say which side
        pts = head_points(frame, make_T(np.eye(3), c), cfg.head_radius, max_points=cfg.icp_points)
        if len(pts) < 50:
            return None, "too few depth points on the head"
        best = None
        for dy in _RETURN_YAWS:
            yaw = np.radians(seen + np.copysign(dy, seen))
            fwd = np.cos(yaw) * to_cam + np.sin(yaw) * side
            T = make_T(np.column_stack([fwd, np.cross(u, fwd), u]), c)  # head frame: x forward, y left, z up
            r = model.register(pts, T, _RETURN_COARSE, cfg.icp_iterations)
            r = model.register(pts, r.T_camera_head, cfg.icp_max_distance, cfg.icp_iterations)
            if r.fitness >= cfg.icp_min_fitness and (best is None or r.rmse < best[0].rmse):
                best = r, T
        if best is None:
            return None, f"the stored head model explains under {100 * cfg.icp_min_fitness:.0f}% of the head's depth"
        # only ICP's turn about the vertical: the head stays upright (the usual up), as a refined turned face does
        best, T = best[0], vertical_turn(best[1], best[0].T_camera_head)
        facing = float(np.degrees(np.arccos(np.clip(-T[:3, 0] @ T[:3, 3] / np.linalg.norm(T[:3, 3]), -1.0, 1.0))))
        off = abs((turn(T) - seen + 180.0) % 360.0 - 180.0)
        if facing > _RETURN_MAX_FACING or off > _RETURN_MAX_OFF:
            return None, (f"the stored head model's best fit turns {facing:.0f}° from the camera, {off:.0f}° from the "
                          "landmarks' turn")
        self.roi, self.unconfirmed = None, True
        detail = FaceDetail(state=STATE_DEPTH, note=f"back turned {facing:.0f}°: depth-only restart on the stored head "
                            f"model ({100 * best.fitness:.0f}% of the head's depth, rms {1e3 * best.rmse:.1f} mm), "
                            "low confidence until the face confirms it")
        res = self._accept(T, min(0.5 * best.fitness, confidence), 0, frame.timestamp, detail, {}, t0, depth_only=True)
        res.timings_ms["depth_return"] = res.timings_ms["total"]
        return res, ""

    def reset(self) -> None:
        super().reset()
        self.unconfirmed = False

    def _frontal_only(self) -> bool:
        # a restarted pose is confirmed only by a face the landmarks see well: past cold_start_yaw_deg they
        # under-estimate the turn (trio-crossing's rory at 70°: taken at 77° off and refined no better)
        return self.unconfirmed

    def _follow_body_now(self) -> bool:
        # with others in view, the shoulders (the costliest step of a face-tracked frame: an ICP and the normals of
        # a model that grows each time) are registered on every people_body_every-th head-model update only; the
        # body model is what depth alone leans on once the face turns away, and there it follows every frame
        if self.alone:
            return True
        return ((self._face_frames - 1) // self.cfg.model_every) % self.cfg.people_body_every == 0

    def _detect(self, frame: Frame, crop_only: bool = False) -> list[FaceBox]:
        if self.seed is not None:
            faces, self.seed = self.seed, None
            return faces
        if self.alone:
            return super()._detect(frame, crop_only)
        if self.last_T is None:  # lost: only the multi tracker's detections (by position, appearance) restart it
            return []
        uv, _ = project_points(self.last_T[:3, 3][None], frame.intrinsics)
        reach = 0.3 * frame.intrinsics.fx / max(float(self.last_T[2, 3]), 0.1)  # px: about a head's width either side
        return [f for f in super()._detect(frame, crop_only)
                if not any(_inside(f.centre, b) for b in self.exclude) and np.linalg.norm(f.centre - uv[0]) <= reach]


def _lagging_models(trk: FaceTracker) -> tuple:
    """The point models whose ICP cloud may lag with others in view: the shoulders' and the head-and-shoulders' (the
    head's own model, which the turned face and depth-only poses register to, is rebuilt whenever points join)."""
    return (trk.body.model, trk.walk_model)


def _inside(uv: NDArray, box) -> bool:
    return bool(box[0] <= uv[0] <= box[2] and box[1] <= uv[1] <= box[3])


def _overlap(a, b) -> float:
    """Share of box a covered by box b."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    area = max((a[2] - a[0]) * (a[3] - a[1]), 1e-9)
    return max(w, 0) * max(h, 0) / area


def face_position(frame: Frame, box: NDArray) -> NDArray[np.float64]:
    """(3,) head centre in the camera frame for a face box: the depth at the box's centre (median of a small
    window), else the distance a 16 cm face would be at; pushed back from the face to the head centre."""
    u, v = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    h, w = frame.depth.shape
    z = 0.0
    if frame.registered:
        r = max(2, int(0.15 * (box[3] - box[1])))
        win = frame.depth[max(0, int(v) - r):min(h, int(v) + r + 1), max(0, int(u) - r):min(w, int(u) + r + 1)]
        ok = win[win > 0]
        z = float(np.median(ok)) if ok.size else 0.0
    if z <= 0:
        z = frame.intrinsics.fx * 0.16 / max(float(box[2] - box[0]), 1.0)
    p = unproject_pixels(np.array([[u, v]]), np.array([z]), frame.intrinsics)[0]
    return p + _FACE_TO_CENTRE * p / max(np.linalg.norm(p), 1e-9)


def stands_out(frame: Frame, box: NDArray, face_z: float, *, margin: float = 0.15) -> bool:
    """Whether a face is a head in front of what lies beside it: the depth half a face width left or right of the
    box is farther than the face by `margin` (or has no return) on at least one side. A face on a poster or a
    screen is as near as the wall round it (the landmark fit's flatness test misses it far off, where depth noise
    gives a flat face relief). True when depth cannot tell (not registered, both sides outside the image)."""
    if not frame.registered or face_z <= 0:
        return True
    h, w = frame.depth.shape
    fw = float(box[2] - box[0])
    v0, v1 = int(np.clip(box[1], 0, h - 1)), int(np.clip(box[3], 0, h - 1)) + 1
    seen = False
    for u in (box[0] - 0.5 * fw, box[2] + 0.5 * fw):
        if not 0 <= u < w:
            continue
        seen = True
        col = frame.depth[v0:v1, int(u)]
        ok = col[col > 0]
        if not ok.size or float(np.median(ok)) > face_z + margin:
            return True
    return not seen


# ---------------------------------------------------------------------------------------------- appearance
_HIST_BINS, _HIST_RANGES = [16, 8], [0, 180, 0, 256]


def appearance(frame: Frame, face_box, head_z: float) -> list[Optional[NDArray[np.float32]]]:
    """Hue-saturation histograms of the face, the hair above it and the clothes below it (None where the region has
    too few pixels), counting only pixels within 0.4 m of the head's depth (not the room behind)."""
    u0, v0, u1, v1 = (float(x) for x in face_box)
    fw, fh = u1 - u0, v1 - v0
    regions = [(u0, v0, u1, v1), (u0, v0 - 0.45 * fh, u1, v0 + 0.1 * fh),
               (u0 - 0.4 * fw, v1 + 0.5 * fh, u1 + 0.4 * fw, v1 + 2.0 * fh)]
    h, w = frame.depth.shape
    out: list[Optional[NDArray[np.float32]]] = []
    for a0, b0, a1, b1 in regions:
        a0, a1 = int(np.clip(a0, 0, w)), int(np.clip(a1, 0, w))
        b0, b1 = int(np.clip(b0, 0, h)), int(np.clip(b1, 0, h))
        if a1 - a0 < 4 or b1 - b0 < 4:
            out.append(None)
            continue
        # only the region is converted (per pixel: the same values as the whole frame's, at a fraction of the cost)
        hsv = cv2.cvtColor(np.ascontiguousarray(frame.color[b0:b1, a0:a1]), cv2.COLOR_RGB2HSV)
        mask = None
        if frame.registered and head_z > 0:
            d = frame.depth[b0:b1, a0:a1]
            mask = (np.abs(d - head_z) < 0.4).astype(np.uint8)
            if mask.sum() < 30:
                out.append(None)
                continue
        hist = cv2.calcHist([hsv], [0, 1], mask, _HIST_BINS, _HIST_RANGES)
        out.append(cv2.normalize(hist, None, 1.0, 0.0, cv2.NORM_L1))
    return out


def appearance_distance(a: list, b: list) -> float:
    """Mean Bhattacharyya distance over the regions both have (0 the same colours, 1 disjoint); 1 when none."""
    d = [cv2.compareHist(x, y, cv2.HISTCMP_BHATTACHARYYA) for x, y in zip(a, b) if x is not None and y is not None]
    return float(np.mean(d)) if d else 1.0


def _blend(old: list, new: list, rate: float = 0.2) -> list:
    return [n if o is None else (o if n is None else (1 - rate) * o + rate * n) for o, n in zip(old, new)]


# ---------------------------------------------------------------------------------------------- people
@dataclass
class _Person:
    tracker: _PersonFaceTracker
    id: Optional[int] = None  # given at the first pose
    last_pos: Optional[NDArray[np.float64]] = None  # head centre when last seen
    last_seen: Optional[float] = None
    box: Optional[tuple] = None  # the landmark ROI box when last face-tracked
    look: list = field(default_factory=list)  # appearance histograms
    looks: int = 0  # frames blended into look
    result: Optional[TrackResult] = None  # this frame's
    born: float = 0.0  # when the track was started
    note: str = ""
    kept: Optional[tuple] = None  # the tracker's head models when last run with them (kept_model): a gap restarts them


class PeopleTracker:
    """Markerless head pose of up to max_people people with stable ids (tracker.kind: face)."""

    def __init__(self, first: _PersonFaceTracker, *, max_people: int = 4, max_head_speed: float = 3.0) -> None:
        self.template = first
        self.cfg = first.cfg
        self.max_people = max_people
        self.max_head_speed = max_head_speed
        self.reset()

    def reset(self) -> None:
        self.template.reset()
        self._spare: list[_PersonFaceTracker] = [self.template]  # trackers free to take a new person
        self.active: list[_Person] = []
        self.dropped: list[_Person] = []  # left or lost for good: kept people_reid_window for re-identification
        self.next_id = 0
        self.left_out = 0
        self._frames = 0
        self._faces_found = 0  # in the last whole-frame detection
        self._rejected: list[tuple[tuple, float]] = []  # flat faces (posters) and when they were refused

    @property
    def scale(self) -> float:
        """The primary person's face scale (FaceTracker.scale; the default before anyone is tracked)."""
        tracked = sorted((p for p in self.active if p.id is not None), key=lambda p: p.id)
        return (tracked[0].tracker if tracked else self.template).scale

    # -------------------------------------------------------------------------------------------- per frame
    def update(self, frame: Frame) -> TrackResult:
        t0 = time.perf_counter()
        cfg, ts = self.cfg, frame.timestamp
        self._frames += 1
        self._failed: Optional[TrackResult] = None
        for p in self.active:
            p.result, p.note = None, ""
        alone = len(self.active) == 1 and self.left_out == 0
        # 1. the tracks that follow themselves, nearest first
        done: list[_Person] = []
        for p in sorted(self.active, key=lambda q: q.last_pos[2] if q.last_pos is not None else np.inf):
            trk = p.tracker
            if not alone and trk.last_T is None and not (p.id is None and trk.roi is not None):
                continue  # lost: waits for a detection (step 2); a new track on a turned face follows its landmarks
            hider = None if alone else self._hidden_behind(p, done)
            if hider is not None:
                p.note = f"hidden behind person {hider.id}"
                continue
            self._run(p, frame, alone, done)
            done.append(p)
        t_own = time.perf_counter()
        # 2. the whole-frame detector: new faces, held and returning people (not every frame for a new track that
        # follows a turned face by its own landmarks: it needs no detector, and a face whose start fails, cut by the
        # image edge, is then tried every people_detect_every frames rather than every frame)
        due = (self._frames - 1) % cfg.people_detect_every == 0 or not self.active or any(
            q.id is not None and (q.result is None or q.result.pose is None) for q in self.active) or (
            self.left_out > 0 and len(self.active) < self.max_people)  # someone was left out and a slot is free now
        if due:
            self._assign(frame, done)
        # 3. checks, holding and dropping
        self._settle(frame, done)
        return self._result(frame, t0, t_own)

    def _run(self, p: _Person, frame: Frame, alone: bool, done: list[_Person]) -> None:
        trk = p.tracker
        trk.alone = alone
        # with others in view, while the face is tracked, the shoulders' and the walking models' ICP clouds (their
        # normals) are rebuilt only once people_model_refresh of their points are new; alone, or on depth alone (whose
        # poses lean on those models: trio-crossing's quinn was 2.5-3.5° off instead of 2.0-2.2 in half the runs with
        # the lag there), whenever any join, FaceTracker's own
        share = 0.0 if alone or trk.depth_only_since is not None else self.cfg.people_model_refresh
        for m in _lagging_models(trk):
            m.refresh_share = share
        trk.exclude = [q.box for q in done if q.box is not None and q.result is not None and q.result.pose is not None]
        before_T, before_ts = trk.last_T, trk.last_ts
        p.kept = trk.kept_model() or p.kept
        p.result = trk.update(frame)
        pose = p.result.pose
        if pose is None or alone:
            return
        # a track that jumped onto another person's head (their face crossed its ROI) gives that pose back
        pos = pose.T_camera_head[:3, 3]
        if p.last_pos is not None and p.last_seen is not None:
            reach = max(self.cfg.people_same_head_distance,
                        self.max_head_speed * max(frame.timestamp - p.last_seen, 1e-3))
            jumped = np.linalg.norm(pos - p.last_pos) > reach + 0.05
            onto = [q for q in done if q is not p and q.result is not None and q.result.pose is not None
                    and np.linalg.norm(q.result.pose.T_camera_head[:3, 3] - pos) < self.cfg.people_same_head_distance]
            if jumped or onto:
                self._give_back(p, before_T, before_ts, f"took person {onto[0].id}'s face" if onto else
                                f"jumped {np.linalg.norm(pos - p.last_pos):.2f} m")

    def _give_back(self, p: _Person, T, ts, why: str) -> None:
        """Undo a pose that is someone else's: the track is held where it was."""
        trk = p.tracker
        trk.last_T, trk.last_ts, trk.roi, trk.depth_only_since = T, ts, None, None
        if trk.filter is not None:
            trk.filter.reset()
        p.result = TrackResult(pose=None, reason=why, timings_ms=p.result.timings_ms if p.result else {},
                               detail=p.result.detail if p.result else None)
        p.note = why

    def _hidden_behind(self, p: _Person, done: list[_Person]) -> Optional[_Person]:
        """The nearer person tracked this frame whose face covers p's ROI, or None."""
        if p.box is None or p.last_pos is None:
            return None
        for q in done:
            if q.result is None or q.result.pose is None or q.box is None:
                continue
            if q.result.pose.T_camera_head[2, 3] < p.last_pos[2] - 0.1 and _overlap(p.box, q.box) > 0.3:
                return q
        return None

    def _assign(self, frame: Frame, done: list[_Person]) -> None:
        cfg, ts = self.cfg, frame.timestamp
        for p in [q for q in self.active if q.id is None and q.tracker.roi is None and (q.result is None or q.result.pose is None)]:
            # a new track that follows nothing (its start failed, no landmarks to follow): forgotten now rather than
            # at the end of the frame, so that it holds no slot from the faces found now (demo-crowd: eli's stale
            # start filled the fourth slot and the poster was counted as left out with only two people tracked)
            self._forget(p)
        faces = self.template.detector.detect(frame.color)
        self._faces_found = len(faces)
        self._rejected = [(b, t) for b, t in self._rejected if ts - t < 3.0]
        free: list[tuple[FaceBox, NDArray]] = []
        for f in faces:
            pos = face_position(frame, f.box)
            if any(_inside(f.centre, b) for b, _ in self._rejected):
                continue  # a flat face (poster, screen) refused a moment ago
            if any(self._claims(q, f, pos) for q in self.active):
                continue
            free.append((f, pos))
        free.sort(key=lambda fp: fp[1][2])  # the nearest first
        # not run this frame (lost, or hidden behind someone): a free face near where they were may be theirs
        waiting = [q for q in self.active if q.result is None and q.last_pos is not None]
        left, first = 0, not self.active
        started: list[_Person] = []
        queue = list(free)
        while queue:
            f, pos = queue.pop(0)
            if any(self._claims(q, f, pos) for q in started):
                continue  # taken by a track started from an earlier face (the first one chooses among all of them)
            look = appearance(frame, f.box, pos[2] - _FACE_TO_CENTRE)
            p = self._held_match(waiting, pos, look, ts) or self._returning(look, ts)
            if p is None:
                if len(self.active) >= self.max_people:
                    left += 1
                    continue
                p = _Person(tracker=self._spare.pop() if self._spare else self.template.spawn(), born=ts)
                self.active.append(p)
            elif p in waiting:
                waiting.remove(p)
            # the first track from nobody chooses among all the faces as FaceTracker does (one person: its result)
            p.tracker.seed, p.note = (list(faces) if first else [f]), ""
            p.tracker.roi = None  # the seed, not a stale ROI from before it was hidden
            chose, first = first, False
            # (only beside others: one person alone is FaceTracker, who waits for a frontal face after a gap)
            kept = (p.tracker.kept_model() or p.kept) if p.id is not None and len(self.active) > 1 else None
            self._run(p, frame, False, done)
            if p.result.pose is None and kept is not None and cfg.people_depth_return:
                self._depth_return(p, frame, pos, kept, done)
            if chose and p.result.pose is not None and not self._claims(p, f, pos):
                queue.insert(0, (f, pos))  # it took another face (the nearest the camera): this one is still free
            if p.result.pose is None and p.result.reason.startswith("flat face"):
                self._rejected.append((tuple(f.box), ts))
            started.append(p)
            if p.id is None and p.result.pose is None and p.tracker.roi is None:
                # a new track that did not start (a flat face, a face cut by the image edge whose landmarks fail):
                # forgotten now, as _settle would at the end of the frame, so that it holds no slot from the faces
                # after it (demo-crowd: fay's failed start left the poster counted as left out with slots free)
                self._forget(p)
                continue
            done.append(p)
        self.left_out = left

    def _depth_return(self, p: _Person, frame: Frame, pos: NDArray, kept: tuple, done: list[_Person]) -> None:
        """A known person (re-identified or held) whose face is back but turned too far to start from it: their pose
        from their stored head model and depth alone (_PersonFaceTracker.restart_from_depth), unless it lands on
        someone else's head."""
        trk = p.tracker
        before_ts = trk.last_ts
        res, why = trk.restart_from_depth(frame, pos, kept, confidence=self.cfg.people_return_confidence)
        if res is None:
            p.result.reason = f"{p.result.reason}; depth-only restart: {why}" if p.result.reason else why
            return
        at = res.pose.T_camera_head[:3, 3]
        other = next((q for q in done if q is not p and q.result is not None and q.result.pose is not None and
                      np.linalg.norm(q.result.pose.T_camera_head[:3, 3] - at) < self.cfg.people_same_head_distance), None)
        if other is not None:  # undone: no pose, the stored models kept
            trk.last_T, trk.last_ts, trk.depth_only_since = None, before_ts, None
            trk.track.reset()
            p.result.reason = f"{p.result.reason}; depth-only restart landed on person {other.id}'s head"
            return
        res.timings_ms = {**p.result.timings_ms, "depth_return": res.timings_ms.get("depth_return", 0.0)}
        p.result, p.note = res, ""

    def _claims(self, q: _Person, f: FaceBox, pos: NDArray) -> bool:
        """Whether track q, run this frame, holds face f: its ROI box round the face, or its head near the face's.
        (A track not run this frame claims nothing: a face near it goes to it by _held_match.)"""
        if q.result is None:
            return False
        if q.result is not None and q.result.pose is not None and q.box is not None and _inside(f.centre, q.box):
            return True
        box = getattr(q.result.detail, "box", None) if q.result is not None else None
        if box is not None and q.tracker.roi is not None and _inside(f.centre, box):
            return True  # a track that follows a turned face by its landmarks (no pose yet)
        if q.result is not None and q.result.pose is not None:
            now = q.result.pose.T_camera_head[:3, 3]
        elif q.tracker.last_T is not None:
            now = q.tracker.last_T[:3, 3]
        elif q.last_pos is not None:
            now = q.last_pos  # it ran this frame and missed: the face near where it was is still its own
        else:
            return False
        return bool(np.linalg.norm(pos - now) < _CLAIM_DISTANCE)

    def _held_match(self, waiting: list[_Person], pos: NDArray, look: list, ts: float) -> Optional[_Person]:
        """The held person nearest the face, within how far they could have moved (and not looking unlike it)."""
        best, best_d = None, np.inf
        for q in waiting:
            reach = min(1.5, _CLAIM_DISTANCE + self.max_head_speed * (ts - q.last_seen))
            d = float(np.linalg.norm(pos - q.last_pos))
            if d < reach and d < best_d and (not q.look or appearance_distance(q.look, look) < 0.7):
                best, best_d = q, d
        return best

    def _returning(self, look: list, ts: float) -> Optional[_Person]:
        """A dropped person whose appearance matches best, within the re-identification window; back to active."""
        cfg = self.cfg
        for q in [q for q in self.dropped if ts - q.last_seen > cfg.people_reid_window]:
            self.dropped.remove(q)  # gone for good: the tracker is free for someone new
            q.tracker.reset()
            self._spare.append(q.tracker)
        if len(self.active) >= self.max_people:
            return None
        scored = [(appearance_distance(q.look, look), q) for q in self.dropped if q.look]
        if not scored:
            return None
        d, q = min(scored, key=lambda s: s[0])
        if d > cfg.people_reid_max_distance:
            return None
        self.dropped.remove(q)
        self.active.append(q)
        q.note = f"back after {ts - q.last_seen:.1f} s (appearance {d:.2f})"
        return q

    def _settle(self, frame: Frame, done: list[_Person]) -> None:
        cfg, ts = self.cfg, frame.timestamp
        tracked = [p for p in self.active if p.result is not None and p.result.pose is not None]
        # a new track on a face someone already holds is the same person twice: the newer one goes
        for p in list(tracked):
            if p.id is not None:
                continue
            pos = p.result.pose.T_camera_head[:3, 3]
            det = p.result.detail
            # (one face in view: FaceTracker's result as it is)
            if det is not None and det.box is not None and self._faces_found > 1 and not stands_out(
                    frame, self._face_box(det.box), float(pos[2]) - _FACE_TO_CENTRE):
                # a poster or a screen: as near as the wall beside it
                self._rejected.append((tuple(self._face_box(det.box)), ts))
                p.result = TrackResult(pose=None, reason="a face as near as the wall beside it (a poster or a screen): "
                                       "not a head", timings_ms=p.result.timings_ms, detail=det)
                tracked.remove(p)
                self._forget(p)
                continue
            if any(q is not p and q.id is not None and np.linalg.norm(q.result.pose.T_camera_head[:3, 3] - pos)
                   < cfg.people_same_head_distance for q in tracked):
                tracked.remove(p)
                self._forget(p)
        for p in tracked:
            if p.id is None:
                p.id, self.next_id = self.next_id, self.next_id + 1
        # where everyone's head is now: the tracked, and those held a moment (their depth is still beside the others')
        heads = [(q, q.result.pose.T_camera_head[:3, 3]) for q in tracked]
        heads += [(q, q.last_pos) for q in self.active if q not in tracked and q.id is not None and q.last_pos is not None
                  and ts - q.last_seen <= _MERGE_HELD]
        for p in tracked:
            pose = p.result.pose
            p.last_pos, p.last_seen = pose.T_camera_head[:3, 3].copy(), ts
            det = p.result.detail
            if det is not None and det.state == STATE_FACE:
                p.tracker.unconfirmed = False
            elif p.tracker.unconfirmed:  # still on the depth-only restart of a return side-on: no face confirmed it
                pose.confidence = min(pose.confidence, cfg.people_return_confidence)
            p.box = tuple(det.box) if det is not None and det.box is not None and det.state == STATE_FACE else None
            # depth merged with another head: ids held, the pose flagged rather than trusted
            gaps = [(float(np.linalg.norm(pos - p.last_pos)), q) for q, pos in heads if q is not p]
            gap, q = min(gaps, key=lambda g: g[0]) if gaps else (np.inf, None)
            if gap < cfg.people_merge_distance:
                pose.confidence = min(pose.confidence, cfg.people_merged_confidence)
                p.note = f"depth merged with person {q.id} (heads {gap:.2f} m apart): low confidence"
                if det is not None:
                    det.note = f"{p.note}; {det.note}" if det.note else p.note
            elif p.box is not None and pose.confidence >= 0.5 and (p.looks < 5 or frame.index % 10 == 0):
                look = appearance(frame, self._face_box(p.box), float(p.last_pos[2]) - _FACE_TO_CENTRE)
                p.look = look if not p.look else _blend(p.look, look)
                p.looks += 1
        for p in list(self.active):
            if p.result is not None and p.result.pose is not None:
                continue
            if p.id is None:  # never tracked (a face whose landmarks failed, one turned away too long): forgotten
                if p.tracker.roi is None or ts - p.born > cfg.people_hold:
                    self._forget(p)
                continue
            if ts - p.last_seen > cfg.people_hold:
                self.active.remove(p)
                self.dropped.append(p)
                p.box = None

    def _face_box(self, roi_box) -> NDArray[np.float64]:
        """The face's box from its landmark ROI's (roi_scale face extents)."""
        b = np.asarray(roi_box, dtype=np.float64)
        c, half = (b[:2] + b[2:]) / 2, (b[2:] - b[:2]) / (2 * self.cfg.roi_scale)
        return np.r_[c - half, c + half]

    def _forget(self, p: _Person) -> None:
        self.active.remove(p)
        if p.result is not None and self._failed is None:
            self._failed = p.result  # its words stand for the frame when nobody is tracked
        p.tracker.reset()
        p.tracker.seed = None
        self._spare.append(p.tracker)

    def _result(self, frame: Frame, t0: float, t_own: float) -> TrackResult:
        people = []
        for p in sorted((q for q in self.active if q.id is not None), key=lambda q: q.id):
            r = p.result
            if r is not None and r.pose is not None:
                state = getattr(r.detail, "state", STATE_FACE)
                people.append(PersonTrack(id=p.id, pose=r.pose, source=_SOURCE.get(state, "face"), detail=r.detail,
                                          reason=""))
            else:
                why = p.note or (r.reason if r is not None else "not seen")
                people.append(PersonTrack(id=p.id, pose=None, source="held", detail=r.detail if r is not None else None,
                                          reason=why))
        primary = next((p for p in sorted(self.active, key=lambda q: (q.id is None, q.id or 0))
                        if p.result is not None and p.result.pose is not None and p.id is not None), None)
        if primary is None:  # nobody tracked: the first track's own words (one person: FaceTracker's)
            primary = next((p for p in self.active if p.result is not None), None)
        base = primary.result if primary is not None else self._failed
        if base is not None:
            out = TrackResult(pose=base.pose, reason=base.reason, detail=base.detail, timings_ms=dict(base.timings_ms))
        else:
            out = TrackResult(pose=None, reason="no face in view", detail=FaceDetail(faces_found=self._faces_found),
                              timings_ms={})
        if out.pose is None and self.active and not out.reason:
            out.reason = "no face in view"
        out.people, out.left_out = people, self.left_out
        out.timings_ms["people"] = (time.perf_counter() - t_own) * 1e3
        out.timings_ms["total"] = (time.perf_counter() - t0) * 1e3
        return out
