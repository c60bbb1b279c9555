"""The face tracker: landmarks tracked frame to frame (the detector only when the face is lost), lifted through
depth and fitted to the canonical face; depth-only ICP on the head model when the face turns away; no pose, with
the reason, when neither holds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from ...geometry import project_points, rotation_angle
from ...types import Frame, HeadPose, TrackResult
from ..base import Tracker
from ..filter import PoseFilter
from .body import BodyTrack
from .config import FaceTrackerConfig
from .detail import STATE_DEPTH, STATE_FACE, STATE_LOST, FaceDetail
from .detector import FaceBox, FaceDetector
from .fit import color_fit, depth_fit, facing_camera, flatness, head_pose, vertical_turn
from .headmodel import HeadModel, head_points
from .landmarks import LandmarkModel, Landmarks, roi_from_detection, roi_from_landmarks
from .lift import lift_landmarks
from .models import canonical_face
from .motion import HeadTrack, walking_heading

if TYPE_CHECKING:
    from ...config import TrackerConfig


def _facing_deg(T: NDArray) -> float:
    """Angle between the head's forward axis and its line of sight to the camera (0 = facing it squarely)."""
    c = T[:3, 3]
    return float(np.degrees(np.arccos(np.clip(-T[:3, 0] @ c / max(np.linalg.norm(c), 1e-9), -1.0, 1.0))))


def _face_turn_deg(R: NDArray, t: NDArray) -> float:
    """Angle between a fitted canonical face's forward (its z axis, R[:, 2]) and its line of sight to the camera."""
    return float(np.degrees(np.arccos(np.clip(R[:, 2] @ -t / np.linalg.norm(t), -1.0, 1.0))))


def _past_landmark_range(yaw_off: float) -> "_FacePose":
    return _FacePose(reason=f"face turned {yaw_off:.0f}° from the camera, past the landmark model's range", turned=True)


@dataclass
class _FacePose:
    T: Optional[NDArray[np.float64]] = None
    confidence: float = 0.0
    used: int = 0
    reason: str = ""
    note: str = ""
    rms: Optional[float] = None
    turned: bool = False  # no pose only because the face is turned past the landmark model's range


def make_face_tracker(tracker_cfg: "TrackerConfig") -> "FaceTracker":
    """The registry's factory: tracker.face.* settings, the shared filter (tracker.filter) and limits (tracker.limits)."""
    f = tracker_cfg.filter
    return FaceTracker(tracker_cfg.section("face"), PoseFilter.from_config(f) if f.enabled else None,
                       max_turn_rate_deg=tracker_cfg.limits.max_turn_rate_deg, lost_after=tracker_cfg.limits.lost_after)


class FaceTracker(Tracker):
    """Markerless head pose (tracker.kind: face). `pose_filter`: the shared One-Euro filter, or None."""

    def __init__(self, cfg: FaceTrackerConfig, pose_filter: Optional[PoseFilter] = None, *, max_turn_rate_deg: float = 900.0,
                 lost_after: float = 0.5, depth_min: float = 0.2, depth_max: float = 8.0) -> None:
        self.cfg = cfg
        self.filter = pose_filter
        self.max_turn_rate_deg, self.lost_after = max_turn_rate_deg, lost_after
        self.depth_range = (depth_min, depth_max)
        self.face = canonical_face()
        self.detector = FaceDetector(cfg.detector, cfg.detector_min_score, cfg.threads)
        self.crop_detector = FaceDetector("short", cfg.detector_min_score, cfg.threads)
        self.landmarks = LandmarkModel(cfg.threads)
        self.head_centre = np.asarray(cfg.head_centre, dtype=np.float64)
        self.track = HeadTrack(cfg.walk_window)
        self.body = BodyTrack(cfg.model_voxel, cfg.model_max_points, reach=cfg.body_reach, drop=cfg.body_drop,
                              max_distance=2 * cfg.icp_max_distance, iterations=cfg.icp_iterations,
                              min_fitness=cfg.icp_min_fitness, max_points_icp=cfg.icp_points)
        self.reset()

    def reset(self) -> None:
        if self.filter is not None:
            self.filter.reset()
        self.roi = None
        self.last_T: Optional[NDArray[np.float64]] = None  # last accepted raw pose
        self.last_ts: Optional[float] = None
        self.scale_samples: list[float] = []
        self._scale = self.cfg.default_scale
        self.model = HeadModel(self.cfg.model_voxel, self.cfg.model_max_points)
        self.walk_model = HeadModel(self.cfg.model_voxel, self.cfg.model_max_points)  # head and shoulders
        self.depth_only_since: Optional[float] = None
        self._face_frames = 0
        self._depth_frames = 0
        self.track.reset()
        self.body.reset()
        self._moving_until = -np.inf
        self.up: Optional[NDArray[np.float64]] = None
        self.color_pose: Optional[tuple[int, NDArray[np.float64]]] = None  # (frame index, T) of the last colour fit

    @property
    def _body(self) -> Optional[tuple[float, float]]:
        return (self.cfg.body_reach, self.cfg.body_drop) if self.cfg.body_cue else None

    @property
    def _shoulders(self) -> tuple[float, float]:
        return self.cfg.body_reach, self.cfg.body_drop

    @property
    def scale(self) -> float:
        """The subject's scale: the median of the depth fits so far (held after scale_frames), else the default."""
        return self._scale

    # ------------------------------------------------------------------ per frame
    def update(self, frame: Frame) -> TrackResult:
        t0 = time.perf_counter()
        cfg, ts = self.cfg, frame.timestamp
        if self.last_ts is None or ts - self.last_ts > self.lost_after or ts < self.last_ts:
            self.last_T, self.roi, self.depth_only_since = None, None, None
            self.model = HeadModel(cfg.model_voxel, cfg.model_max_points)
            self.walk_model = HeadModel(cfg.model_voxel, cfg.model_max_points)
            self.track.reset()
            self.body.reset()
        timings: dict[str, float] = {}
        detail = FaceDetail()
        lm, why = self._find_landmarks(frame, detail, timings)
        face_reason = why
        if lm is not None:
            fp = self._face_pose(frame, lm, detail)
            timings["fit"] = (time.perf_counter() - t0) * 1e3 - sum(timings.values())
            if fp.T is not None and self.depth_only_since is not None and self.cfg.reacquire_max_deg < 180.0:
                fp = self._check_reacquired(frame, fp)
            if fp.T is not None:
                self.roi = roi_from_landmarks(lm.uv, cfg.roi_scale)
                T, refined = self._refine_turned(frame, fp.T)
                if not refined:
                    self._grow_model(frame, T)
                detail.state, detail.fit_rms_mm = STATE_FACE, fp.rms
                up = T[:3, 2] if self.up is None else self.up + 0.05 * (T[:3, 2] - self.up)  # the head's usual up
                self.up = up / np.linalg.norm(up)
                detail.note = fp.note or detail.note or ("turned face: refined on the head model" if refined else "")
                return self._accept(T, fp.confidence, fp.used, ts, detail, timings, t0)
            # a face merely turned past the landmark model's range is followed by its landmarks (no detector run
            # next frame); landmarks that were not good enough restart the detector
            self.roi = roi_from_landmarks(lm.uv, cfg.roi_scale) if fp.turned else None
            face_reason = fp.reason
        if self.last_T is not None and cfg.depth_only and len(self.model) and frame.registered:
            T, conf, why_depth = self._depth_only(frame)
            timings["icp"] = (time.perf_counter() - t0) * 1e3 - sum(timings.values())
            if T is not None:
                detail.state, detail.note = STATE_DEPTH, f"depth-only ({face_reason})"
                T, conf, walk_note = self._walk_prior(T, conf)
                detail.note += walk_note
                return self._accept(T, conf, 0, ts, detail, timings, t0, depth_only=True)
            face_reason = f"{face_reason}; {why_depth}"
        detail.state, detail.model_points = STATE_LOST, len(self.model)
        timings["total"] = (time.perf_counter() - t0) * 1e3
        return TrackResult(pose=None, reason=face_reason or "no face in view", timings_ms=timings, detail=detail)

    def _accept(self, T: NDArray, conf: float, used: int, ts: float, detail: FaceDetail, timings: dict,
                t0: float, depth_only: bool = False) -> TrackResult:
        if not depth_only:
            self.depth_only_since = None
        elif self.depth_only_since is None:
            self.depth_only_since = ts
        if self.filter is not None and self.last_T is None:
            self.filter.reset()
        self.last_T, self.last_ts = T, ts
        self.track.add(ts, T[:3, 3])
        # depth noise grows with the square of distance: beyond confidence_range the same fit is worth less
        conf *= min(1.0, self.cfg.confidence_range / max(float(np.linalg.norm(T[:3, 3])), 1e-6))
        out = self.filter.update(T, ts) if self.filter is not None else T
        detail.model_points = len(self.model)
        timings["total"] = (time.perf_counter() - t0) * 1e3
        return TrackResult(pose=HeadPose(T_camera_head=out, confidence=float(conf), support=used, timestamp=ts),
                           reason="", timings_ms=timings, detail=detail)

    # ------------------------------------------------------------------ steps
    def _find_landmarks(self, frame: Frame, detail: FaceDetail, timings: dict) -> tuple[Optional[Landmarks], str]:
        """Landmarks from the tracked ROI; when there is none, or they fail, from a fresh detection."""
        t0 = time.perf_counter()
        cfg = self.cfg
        tracking_depth = self.depth_only_since is not None and self.last_T is not None
        facing = _facing_deg(self.last_T) if tracking_depth else 0.0
        if facing > cfg.redetect_max_yaw_deg:
            # the depth pose has the face turned past where the landmark model could use it: no model run
            self.roi = None
            return None, f"face turned {facing:.0f}° away (depth pose)"
        if self.roi is not None:
            lm = self.landmarks.run(frame.color, self.roi)
            if lm.presence >= cfg.min_presence:
                detail.landmarks_px, detail.box, detail.faces_found = lm.uv, self.roi.box, 1
                timings["landmarks"] = (time.perf_counter() - t0) * 1e3
                return lm, ""
        if tracking_depth and frame.index % cfg.redetect_every:
            return None, "face away (the detector runs every few frames while depth tracks)"
        faces = self._detect(frame, crop_only=tracking_depth)
        timings["detector"] = (time.perf_counter() - t0) * 1e3
        detail.faces_found = len(faces)
        if not faces:
            return None, "no face in view"
        face, note = self._choose(frame, faces)
        detail.note = note
        t1 = time.perf_counter()
        lm = self.landmarks.run(frame.color, roi_from_detection(face, cfg.roi_scale))
        timings["landmarks"] = (time.perf_counter() - t1) * 1e3
        detail.box = lm.roi.box
        if lm.presence < cfg.min_presence:
            return None, f"face found but its landmarks are not (presence {lm.presence:.2f})"
        detail.landmarks_px = lm.uv
        return lm, ""

    def _detect(self, frame: Frame, crop_only: bool = False) -> list[FaceBox]:
        """With a recent pose, the short-range detector on a crop round the head first (cheap, and it sees far
        faces large); then, unless crop_only (depth tracks the head, so the face can only be there), the
        configured detector on the whole frame."""
        if self.last_T is not None:
            c = self.last_T[:3, 3]
            uv, _ = project_points(c[None], frame.intrinsics)
            half = int(0.25 * frame.intrinsics.fx / max(c[2], 0.1))
            h, w = frame.depth.shape
            u0, v0 = max(0, int(uv[0, 0]) - half), max(0, int(uv[0, 1]) - half)
            u1, v1 = min(w, int(uv[0, 0]) + half), min(h, int(uv[0, 1]) + half)
            if u1 - u0 > 16 and v1 - v0 > 16:
                faces = self.crop_detector.detect(frame.color[v0:v1, u0:u1], offset=(u0, v0))
                if faces or crop_only:
                    return faces
        return self.detector.detect(frame.color)

    def _choose(self, frame: Frame, faces: list[FaceBox]) -> tuple[FaceBox, str]:
        """One face of several: nearest the previous pose when there is one, else nearest the camera."""
        if len(faces) == 1:
            return faces[0], ""
        if self.last_T is not None:
            uv, _ = project_points(self.last_T[:3, 3][None], frame.intrinsics)
            k = int(np.argmin([np.linalg.norm(f.centre - uv[0]) for f in faces]))
            return faces[k], f"{len(faces)} faces: took the one nearest the previous pose"
        dist = []
        for f in faces:
            u, v = np.clip(f.centre.astype(int), 0, [frame.depth.shape[1] - 1, frame.depth.shape[0] - 1])
            d = float(frame.depth[v, u]) if frame.registered else 0.0
            dist.append(d if d > 0 else frame.intrinsics.fx * 0.16 / max(f.size, 1.0))  # from the face's size
        k = int(np.argmin(dist))
        return faces[k], f"{len(faces)} faces: took the one nearest the camera"

    def _face_pose(self, frame: Frame, lm: Landmarks, detail: FaceDetail) -> _FacePose:
        """Colour fit, then the trimmed depth fit on the visible lifted landmarks; colour-only without depth."""
        cfg, face, intr = self.cfg, self.face, frame.intrinsics
        lifted = None
        if frame.registered:
            lifted = lift_landmarks(lm.uv, frame.depth, intr, window=cfg.lift_window, depth_min=self.depth_range[0],
                                    depth_max=self.depth_range[1], min_valid=cfg.lift_min_valid,
                                    max_spread=cfg.lift_max_spread)
        distance = float(np.median(lifted.points[lifted.ok, 2])) if lifted is not None and lifted.ok.sum() >= 3 else None
        R_c, t_c, _ = color_fit(lm.uv, lm.z, intr, face, self.scale, distance)
        # the landmarks' own pose, kept for the multi tracker's depth-only restart of a face turned past their range
        # (they under-estimate the turn there, but tell its side)
        self.color_pose = (frame.index, head_pose(R_c, t_c, self.scale, self.head_centre))
        yaw_off = _face_turn_deg(R_c, t_c)
        if yaw_off > cfg.max_face_yaw_deg:
            return _past_landmark_range(yaw_off)
        usable = facing_camera(R_c, t_c, face, self.scale, cfg.visible_cos)
        if lifted is not None:
            usable &= lifted.ok
        if lifted is None or usable.sum() < cfg.min_depth_landmarks:
            why = "depth not registered to colour" if lifted is None else "no depth on the face"
            if not cfg.color_only:
                return _FacePose(reason=why)
            T = head_pose(R_c, t_c, self.scale, self.head_centre)
            return _FacePose(T=T, confidence=cfg.color_only_confidence, used=len(face.basis_ids), note=f"{why}: colour-only pose")
        pts = lifted.points
        # a photo or screen is flat; compare with the relief the same landmarks have on a real face (a profile's
        # cheek is flat-ish too)
        relief, expected = flatness(pts[usable]), flatness(face.vertices[usable] * self.scale)
        if relief < cfg.flat_ratio * expected:
            return _FacePose(reason=f"flat face ({1e3 * relief:.1f} mm from a plane, a face has {1e3 * expected:.0f} mm): "
                             "a photo or a screen, not a head")
        weights = 1.0 / (lifted.spread + 0.005)
        fit = depth_fit(pts, usable, weights, face, self.scale, rounds=cfg.trim_rounds, floor=cfg.trim_floor,
                        min_points=cfg.min_depth_landmarks)
        if fit is None or fit.rms > cfg.max_fit_rms:
            rms = "" if fit is None else f" (rms {1e3 * fit.rms:.1f} mm)"
            return _FacePose(reason=f"the face's depth does not fit the face model{rms}")
        yaw_off = _face_turn_deg(fit.R, fit.t)
        if yaw_off > cfg.max_face_yaw_deg:
            return _past_landmark_range(yaw_off)
        if (not len(self.model) or self._frontal_only()) and yaw_off > cfg.cold_start_yaw_deg:
            # no head model yet to check a turned face on (or a pose the face has yet to confirm)
            return _FacePose(reason=f"face turned {yaw_off:.0f}° from the camera: waiting for a frontal view to start")
        if len(self.scale_samples) < cfg.scale_frames:
            self.scale_samples.append(fit.scale)
            self._scale = float(np.median(self.scale_samples))
        n = int(fit.inliers.sum())
        conf = float(np.clip(n / 150.0, 0.2, 1.0) * (1.0 - 0.5 * fit.rms / cfg.max_fit_rms))
        return _FacePose(T=head_pose(fit.R, fit.t, self.scale, self.head_centre), confidence=conf, used=n, rms=1e3 * fit.rms)

    def _check_reacquired(self, frame: Frame, fp: _FacePose) -> _FacePose:
        """Coming back from depth-only, a face whose pose disagrees with the depth fit is not taken yet: a face at
        the edge of the landmark model's range under-estimates its turn, and depth has been tracking it all along."""
        T_depth, _, _ = self._depth_only(frame, grow=False)
        if T_depth is None:
            return fp
        off = np.degrees(rotation_angle(T_depth[:3, :3], fp.T[:3, :3]))
        if off <= self.cfg.reacquire_max_deg:
            return fp
        return _FacePose(reason=f"the face's pose is {off:.0f}° from the depth fit's")

    def _refine_turned(self, frame: Frame, T: NDArray) -> tuple[NDArray, bool]:
        """A face turned far from the camera (its landmarks under-estimate the turn) is refined by ICP of the head
        and shoulders against the head model, from the face's pose; the model then stays as the frontal views built it."""
        cfg = self.cfg
        if not (frame.registered and len(self.model) and cfg.depth_only) or _facing_deg(T) < cfg.refine_yaw_deg:
            return T, False
        pts = head_points(frame, T, cfg.head_radius, self._body, max_points=cfg.icp_points)
        if len(pts) < 50:
            return T, False
        r = self.model.register(pts, T, cfg.icp_max_distance, cfg.icp_iterations)
        ok = r.fitness >= cfg.icp_min_fitness and np.degrees(rotation_angle(r.T_camera_head[:3, :3], T[:3, :3])) <= 30.0
        if not ok:
            return T, False
        if not cfg.refine_yaw_only:
            return r.T_camera_head, True
        # only the turn about the head's vertical axis, the one the landmarks under-estimate: the face's own pitch
        # and roll stand, rather than those of a model that depth-only stretches may have bent
        return vertical_turn(T, r.T_camera_head), True

    def _walk_prior(self, T: NDArray, conf: float) -> tuple[NDArray, float, str]:
        """A depth-only pose facing well away from where the subject walks is turned to face it, at low confidence."""
        cfg = self.cfg
        if not cfg.walk_prior:
            return T, conf, ""
        T2, changed = walking_heading(T, self.track.velocity(), min_speed=cfg.walk_min_speed, max_deg=cfg.walk_max_deg,
                                      weight=cfg.walk_weight, up=self.up, max_tilt_deg=cfg.walk_max_tilt_deg)
        if not changed:
            return T, conf, ""
        return T2, min(conf, cfg.walk_confidence), "; turned to the walking direction"

    def _grow_model(self, frame: Frame, T: NDArray) -> None:
        self._face_frames += 1
        if frame.registered and (self._face_frames - 1) % self.cfg.model_every == 0:
            self.model.add(head_points(frame, T, self.cfg.head_radius, self._body), T)
            if self.cfg.body_prior and self._follow_body_now():
                self.body.follow(frame, T, grow=True)
            if self.cfg.walk_body_icp:
                self.walk_model.add(head_points(frame, T, self.cfg.head_radius, self._shoulders), T)

    def _frontal_only(self) -> bool:
        """Whether only a face within cold_start_yaw_deg is taken even with a head model: never for one person (the
        multi tracker's depth-only restart of a person back side-on waits for a frontal face to confirm it)."""
        return False

    def _follow_body_now(self) -> bool:
        """Whether the shoulders are registered (and their model grown) at this head-model update of a face-tracked
        frame: always for one person (PeopleTracker thins it for several)."""
        return True

    def _depth_only(self, frame: Frame, grow: bool = True) -> tuple[Optional[NDArray], float, str]:
        """ICP of the head's depth points to the head model from the previous pose (grow: add them to the model)."""
        cfg, ts = self.cfg, frame.timestamp
        assert self.last_T is not None and self.last_ts is not None
        if self.depth_only_since is not None and ts - self.depth_only_since > cfg.depth_only_max_time:
            return None, 0.0, f"depth-only for over {cfg.depth_only_max_time:.0f} s: waiting for the face"
        if float(np.linalg.norm(self.last_T[:3, 3])) > cfg.depth_only_max_range:
            return None, 0.0, (f"head {np.linalg.norm(self.last_T[:3, 3]):.1f} m away, past depth_only_max_range: its depth is "
                               "too noisy for depth-only tracking")
        init, body_turn = self.last_T, 0.0
        if cfg.body_prior and grow:
            delta = self.body.follow(frame, self.last_T, grow=cfg.icp_grow and self._depth_frames % cfg.model_every == 0)
            if delta is not None:  # the head turns and moves with the body
                init, body_turn = delta @ self.last_T, float(np.degrees(rotation_angle(delta[:3, :3], np.eye(3))))
        # walking or turning round, the head goes with the body: the shoulders join the ICP (a far head alone, seen
        # side-on, slides round); a head turning on a still body is registered alone
        v = self.track.velocity()
        if (v is not None and np.linalg.norm(v) >= cfg.walk_min_speed) or body_turn >= cfg.body_turn_deg:
            self._moving_until = ts + cfg.walk_window  # and a little after: a turn slows down before it ends
        pts = head_points(frame, self.last_T, cfg.head_radius, self._body, max_points=cfg.icp_points)
        if len(pts) < 50:
            return None, 0.0, "too few depth points on the head for depth-only tracking"
        pts_j = head_points(frame, self.last_T, cfg.head_radius, self._shoulders,
                            max_points=cfg.icp_points) if cfg.walk_body_icp else None
        r = None
        if pts_j is not None and len(self.walk_model) and ts <= self._moving_until and len(pts_j) >= 50:
            r = self.walk_model.register(pts_j, init, cfg.icp_max_distance, cfg.icp_iterations)
            r = r if r.fitness >= cfg.icp_min_fitness else None  # the model has not seen this side yet: the head alone
        if r is None:
            r = self.model.register(pts, init, cfg.icp_max_distance, cfg.icp_iterations)
        if r.fitness < cfg.icp_min_fitness:
            return None, 0.0, f"the head model explains only {100 * r.fitness:.0f}% of the head's depth"
        dt = max(ts - self.last_ts, 1e-3)
        turn = np.degrees(rotation_angle(r.T_camera_head[:3, :3], self.last_T[:3, :3]))
        if turn / dt > self.max_turn_rate_deg:
            return None, 0.0, f"depth-only fit turned {turn:.0f}° in {1e3 * dt:.0f} ms: rejected"
        self._depth_frames += grow
        if grow and cfg.icp_grow and self._depth_frames % cfg.model_every == 0:
            self.model.add(pts, r.T_camera_head)
            if pts_j is not None:  # the head with the shoulders grows round the back too, ready for a walk
                self.walk_model.add(pts_j, r.T_camera_head)
        return r.T_camera_head, 0.5 * r.fitness, ""
