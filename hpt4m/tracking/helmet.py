"""Helmet head-pose tracking from RGB-D frames: the thesis pipeline (3.4.1), step by step.

1. orange helmet blob on a downscaled image -> padded ROI;  2. yellow balls in the ROI (Hough,
contours as fallback);  3. iris: colour ranges learned from recent balls;  4. periscope mask round
the yellow balls;  5. blue ball inside it;  6. ball centres to 3D through depth;  7. labelled rigid
fit to the helmet model, scored also by the balls a pose puts in view that the frame shows absent
(negative evidence: the blue ball not seen tells the back of the head from a side or the front),
impossible poses rejected;  8. One-Euro filter.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..config import TrackerConfig
from ..geometry import rotation_angle
from ..types import Frame, HeadPose, TrackResult
from .balls import find_circles
from .base import Tracker
from .constellation import FitResult, HelmetModel, fit_constellation
from .evidence import SearchedArea, find_torso
from .filter import PoseFilter
from .helmet_config import HelmetTrackerConfig
from .iris import ColorRanges, Iris
from .lift import lift_ball
from .masks import HelmetBlob, clean_mask, find_helmet_blobs, hsv_mask, pad_box


@dataclass
class HelmetDetail:
    """What the helmet tracker saw in one frame: the balls it found, their model labels, the helmet ROI."""

    balls_px: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))  # (N, 3) found balls (u, v, radius px)
    labels: list[str] = field(default_factory=list)  # model ball name per row of balls_px ("" unlabelled)
    helmet_box: Optional[tuple[int, int, int, int]] = None  # (u0, v0, u1, v1) helmet ROI in pixels

    def status_lines(self) -> list[str]:
        named = sorted(lab for lab in self.labels if lab)
        n = len(self.balls_px)
        line = f"helmet: {n} ball{'' if n == 1 else 's'} found"
        if named:  # the balls the fit matched to the model are named; any others it left out
            line += f", {len(named)} matched ({', '.join(named)})" + (f", {n - len(named)} not" if n > len(named) else "")
        return [line + ("" if self.helmet_box else " · no helmet ROI")]

    def draw(self, image_rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The helmet ROI (white) and the balls (green circles with their labels) drawn in place."""
        if self.helmet_box is not None:
            u0, v0, u1, v1 = (int(x) for x in self.helmet_box)
            cv2.rectangle(image_rgb, (u0, v0), (u1, v1), (255, 255, 255), 1)
        for (u, v, r), lab in zip(self.balls_px, self.labels or [""] * len(self.balls_px)):
            cv2.circle(image_rgb, (int(round(u)), int(round(v))), int(round(r)), (0, 255, 0), 1)
            cv2.putText(image_rgb, lab or "?", (int(u + r + 2), int(v)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                        cv2.LINE_AA)
        return image_rgb


class _Attempt:
    """What tracking one helmet candidate produced (internal)."""

    def __init__(self) -> None:
        self.reason = ""
        self.T: Optional[NDArray[np.float64]] = None
        self.fit: Optional[FitResult] = None
        self.balls_px = np.zeros((0, 3))
        self.labels: list[str] = []
        self.box: Optional[tuple[int, int, int, int]] = None
        self.samples: dict[str, Optional[NDArray]] = {}
        self.n_used = 0


def _loose(rng: tuple, hue_pad: float) -> tuple[NDArray, NDArray]:
    """A colour range widened (hue by hue_pad, saturation/value floors halved) so that a ball the
    detector's range missed still shows in it: absence in the loose range is absence indeed."""
    lo, hi = np.asarray(rng[0], dtype=np.float64), np.asarray(rng[1], dtype=np.float64)
    return (np.array([lo[0] - hue_pad, 0.5 * lo[1], 0.5 * lo[2]]), np.array([hi[0] + hue_pad, 255.0, 255.0]))


class HelmetTracker(Tracker):
    """The orange-helmet, six-ball tracker. Built from config.tracker; holds the filter and iris state."""

    def __init__(self, tracker_cfg: TrackerConfig) -> None:
        self.cfg = tracker_cfg.helmet
        self.limits = tracker_cfg.limits
        self.use_filter = tracker_cfg.filter.enabled
        self.model = HelmetModel.from_config(self.cfg.balls)
        self.iris = Iris.from_config(self.cfg)
        self.filter = PoseFilter.from_config(tracker_cfg.filter)
        self.reset()

    def reset(self) -> None:
        self.filter.reset()
        self.iris.reset()
        self.last_accept_ts: Optional[float] = None
        self.last_T: Optional[NDArray[np.float64]] = None  # last accepted raw fit
        self._misses = 0

    # ------------------------------------------------------------------ public
    def update(self, frame: Frame) -> TrackResult:
        t0 = time.perf_counter()
        cfg = self.cfg
        ts = frame.timestamp
        recent = self.last_accept_ts is not None and ts - self.last_accept_ts <= self.limits.lost_after
        if not recent:
            self.last_T = None
        ranges = self.iris.ranges()
        # Long lost with learned colours: every other frame try the base ranges, so that a wrong
        # learned range cannot lock the tracker out.
        if self.iris.learned and self._misses > 0 and self._misses % 2 == 1 and not recent:
            ranges = self.iris.base
        timings: dict[str, float] = {}
        blobs, why = find_helmet_blobs(
            frame.color, frame.depth, frame.intrinsics, lo=ranges.orange[0], hi=ranges.orange[1],
            downscale=cfg.search_downscale, size_min=cfg.helmet_size_min, size_max=cfg.helmet_size_max,
        )
        timings["helmet"] = (time.perf_counter() - t0) * 1e3
        prior_T = self.filter.predict(ts) if (recent and self.use_filter) else (self.last_T if recent else None)
        best: Optional[_Attempt] = None
        fail: Optional[_Attempt] = None
        reasons: list[str] = []
        for blob in blobs:
            a = self._track_blob(frame, blob, ranges, prior_T, recent, timings)
            if a.T is not None:
                if best is None or a.fit.best.cost < best.fit.best.cost:  # type: ignore[union-attr]
                    best = a
                if prior_T is not None:
                    break  # with a prior, the first helmet that fits is the one we were tracking
            else:
                reasons.append(a.reason)
                if fail is None or (not fail.balls_px.size and a.balls_px.size):
                    fail = a
        if best is None:
            self._misses += 1
            reason = (fail.reason if fail is not None else "") or why
            timings["total"] = (time.perf_counter() - t0) * 1e3
            detail = (HelmetDetail(fail.balls_px, fail.labels, fail.box) if fail is not None
                      else HelmetDetail(helmet_box=blobs[0].box if blobs else None))
            return TrackResult(pose=None, reason=reason or "no helmet in view", detail=detail, timings_ms=timings)
        self._misses = 0
        if not recent:
            self.filter.reset()
        T = self.filter.update(best.T, ts) if self.use_filter else best.T
        self.last_T = best.T
        self.last_accept_ts = ts
        self.iris.learn(**best.samples)
        fit = best.fit
        h = fit.best  # type: ignore[union-attr]
        conf = min(1.0, best.n_used / 4.0) * float(np.exp(-0.5 * (h.rms / cfg.max_fit_residual) ** 2 * 2.0))
        if np.isfinite(fit.margin):
            conf *= float(1.0 - np.exp(-max(fit.margin, 0.0) / 3.0))
        timings["total"] = (time.perf_counter() - t0) * 1e3
        return TrackResult(
            pose=HeadPose(T_camera_head=T, confidence=float(np.clip(conf, 0.0, 1.0)), support=best.n_used, timestamp=ts),
            detail=HelmetDetail(best.balls_px, best.labels, best.box), timings_ms=timings,
        )

    # ------------------------------------------------------------------ steps
    def _track_blob(self, frame: Frame, blob: HelmetBlob, ranges: ColorRanges, prior_T, recent: bool, timings: dict) -> _Attempt:
        """Steps 2-7 on one helmet candidate: the balls in its ROI, their 3D centres, the labelled fit."""
        cfg = self.cfg
        a = _Attempt()
        t0 = time.perf_counter()
        intr = frame.intrinsics
        f = 0.5 * (intr.fx + intr.fy)
        z = max(blob.depth, 0.1)
        box = pad_box(blob.box, cfg.roi_pad * f / z, frame.shape)
        a.box = box
        u0, v0, u1, v1 = box
        hsv = cv2.cvtColor(np.ascontiguousarray(frame.color[v0:v1, u0:u1]), cv2.COLOR_RGB2HSV)

        # 2. yellow balls
        r_exp = f * cfg.ball_radius / z
        ymask = clean_mask(hsv_mask(hsv, *ranges.yellow), erode=1, dilate=1)
        circles = find_circles(ymask, 0.55 * r_exp, 1.6 * r_exp)
        if len(circles) > 6:  # keep the most ball-sized
            circles = circles[np.argsort(np.abs(circles[:, 2] - r_exp))[:6]]
        timings["yellow"] = timings.get("yellow", 0.0) + (time.perf_counter() - t0) * 1e3
        circles_full = circles + np.array([u0, v0, 0.0])
        a.balls_px = circles_full
        a.labels = [""] * len(circles_full)
        if len(circles) == 0:
            a.reason = "no balls on the helmet"
            return a

        # 6. lift to 3D
        t1 = time.perf_counter()
        yellow_pts, keep, holes = self._lift_yellow(frame, circles_full, ymask, (u0, v0), z)
        timings["lift"] = timings.get("lift", 0.0) + (time.perf_counter() - t1) * 1e3

        # 4./5. periscope filter and the blue ball
        t2 = time.perf_counter()
        scope, blue_pt, blue_px = self._find_blue(frame, hsv, ranges, (u0, v0), circles, keep, yellow_pts, r_exp, z, f)
        timings["blue"] = timings.get("blue", 0.0) + (time.perf_counter() - t2) * 1e3
        if blue_px is not None:
            a.balls_px = np.vstack([circles_full, blue_px[None]])
            a.labels = [""] * len(a.balls_px)

        n_obs = len(yellow_pts) + (blue_pt is not None)
        if n_obs < 3:
            if holes and n_obs + holes >= 3:
                a.reason = "depth hole on the balls"
            else:
                a.reason = "one ball" if n_obs + holes <= 1 else "two balls"
            return a

        # 7. constellation
        t3 = time.perf_counter()
        fit = self._fit(frame, hsv, ranges, box, scope, yellow_pts, blue_pt, prior_T)
        timings["fit"] = timings.get("fit", 0.0) + (time.perf_counter() - t3) * 1e3
        a.fit = fit
        if fit.best is None:
            a.reason = fit.reason
            return a
        rows = keep + ([len(circles_full)] if blue_pt is not None else [])
        if not self._accept(a, fit, rows, frame.timestamp, prior_T, recent):
            return a

        # iris samples from this accepted frame (wide hue windows so the statistics can follow drift)
        if self.iris.enabled:
            a.samples = self._iris_samples(hsv, blob.box, (u0, v0), circles[keep], blue_px)
        return a

    def _lift_yellow(self, frame: Frame, circles_full: NDArray, ymask: NDArray, origin, z: float):
        """3D centres of the yellow balls near the helmet's depth: (points, their rows, rows lost to depth holes)."""
        yellow_pts, keep, holes = [], [], 0
        for i, (u, v, r) in enumerate(circles_full):
            p, _ = lift_ball(frame.depth, frame.intrinsics, u, v, r, self.cfg.ball_radius, mask=ymask, mask_origin=origin)
            if p is None:
                holes += 1
                continue
            if abs(p[2] - z) > 0.4:  # not on this helmet
                continue
            yellow_pts.append(p)
            keep.append(i)
        return yellow_pts, keep, holes

    def _find_blue(self, frame: Frame, hsv: NDArray, ranges: ColorRanges, origin, circles: NDArray, keep: list[int],
                   yellow_pts: list, r_exp: float, z: float, f: float):
        """The periscope mask round the found yellow balls (ROI-local), and the blue ball inside it:
        (scope or None, its 3D centre or None, its (u, v, r) pixels or None)."""
        cfg = self.cfg
        u0, v0 = origin
        if not keep:
            return None, None, None
        scope = np.zeros(hsv.shape[:2], dtype=np.uint8)
        for i in keep:
            u, v, r = circles[i]
            rad = cfg.periscope_radius * f / max(yellow_pts[keep.index(i)][2], 0.1)
            cv2.circle(scope, (int(round(u)), int(round(v))), int(round(rad)), 255, -1)
            cv2.circle(scope, (int(round(u)), int(round(v))), int(round(1.1 * r)), 0, -1)  # the ball itself is not blue
        bmask = cv2.bitwise_and(hsv_mask(hsv, *ranges.blue), scope)
        bmask = clean_mask(bmask, erode=1, dilate=1)
        bc = find_circles(bmask, 0.55 * r_exp, 1.6 * r_exp)
        if len(bc):
            j = int(np.argmin(np.abs(bc[:, 2] - r_exp)))
            bu, bv, br = bc[j] + np.array([u0, v0, 0.0])
            p, _ = lift_ball(frame.depth, frame.intrinsics, bu, bv, br, cfg.ball_radius, mask=bmask, mask_origin=(u0, v0))
            if p is not None and abs(p[2] - z) <= 0.4:
                return scope, p, np.array([bu, bv, br])
        return scope, None, None

    def _fit(self, frame: Frame, hsv: NDArray, ranges: ColorRanges, box, scope, yellow_pts: list, blue_pt, prior_T) -> FitResult:
        """The labelled rigid fit, scored by negative evidence where the balls were searched for (box: the ROI)."""
        cfg = self.cfg
        u0, v0, u1, v1 = box
        intr = frame.intrinsics
        prior_R = prior_T[:3, :3] if prior_T is not None else None
        searched = None
        if cfg.negative_evidence and scope is not None:
            searched = SearchedArea.build(
                hsv, frame.depth[v0:v1, u0:u1], (u0, v0), intr,
                {"yellow": np.full(hsv.shape[:2], 255, np.uint8), "blue": scope},
                {"yellow": _loose(ranges.yellow, 5.0), "blue": _loose(ranges.blue, 10.0)}, cfg.ball_radius,
            )
        torso = None
        if cfg.negative_evidence and prior_R is None:  # only a cold start needs the body's heading
            # the yellow balls' centroid is some 8 cm above the head centre
            torso = find_torso(frame.depth, intr, np.mean(yellow_pts, axis=0) + np.array([0.0, 0.08, 0.0]))
        return fit_constellation(
            self.model, np.array(yellow_pts).reshape(-1, 3), blue_pt, prior_R=prior_R, torso=torso,
            spacing_tolerance=cfg.spacing_tolerance, max_tilt_deg=self.limits.max_tilt_deg, searched=searched,
            shell_centre=np.asarray(cfg.shell_centre, dtype=np.float64), shell_radius=cfg.shell_radius,
        )

    def _accept(self, a: _Attempt, fit: FitResult, rows: list[int], timestamp: float, prior_T, recent: bool) -> bool:
        """Take the best labelling that passes the plausibility checks into `a` (a.T set); False with a.reason."""
        h, why_not = None, ""
        for cand in fit.ranked:  # the best labelling that passes the checks
            why_not = self._implausible(cand, timestamp, recent)
            if not why_not:
                h = cand
                break
        if h is None:
            self._label(a, rows, fit.best)
            a.reason = why_not
            return False
        if h is not fit.best:
            fit.margin = 0.0 if prior_T is None else fit.margin
        fit.best = h
        self._label(a, rows, h)
        if prior_T is None and fit.margin < 3.0:
            a.reason = "ambiguous constellation (no previous pose to choose)"
            return False
        a.T = h.T
        return True

    def _label(self, a: _Attempt, rows: list[int], h) -> None:
        for row, lab in zip(rows, h.labels):
            a.labels[row] = self.model.names[lab] if lab >= 0 else ""
        a.n_used = int((h.labels >= 0).sum())

    def _implausible(self, h, timestamp: float, recent: bool) -> str:
        """Why a fitted pose is impossible ("" when it is possible)."""
        cfg, limits = self.cfg, self.limits
        if h.rms > cfg.max_fit_residual:
            return f"fit residual {h.rms * 1e3:.0f} mm over {cfg.max_fit_residual * 1e3:.0f} mm"
        if recent and self.last_T is not None and self.last_accept_ts is not None:
            dt = max(timestamp - self.last_accept_ts, 1e-3)
            ang = np.degrees(rotation_angle(h.R, self.last_T[:3, :3]))
            dist = float(np.linalg.norm(h.t - self.last_T[:3, 3]))
            if ang / dt > limits.max_turn_rate_deg and ang > 20.0:
                return f"jump of {ang:.0f}° in {dt * 1e3:.0f} ms, faster than a head can turn"
            if dist / dt > limits.max_head_speed and dist > 0.05:
                return f"jump of {dist * 1e3:.0f} mm in {dt * 1e3:.0f} ms, faster than a head can move"
        return ""

    @staticmethod
    def _iris_samples(hsv: NDArray[np.uint8], helmet_box, origin, yellow_px: NDArray, blue_px: Optional[NDArray]) -> dict:
        """Median HSV of the found yellow balls, the blue ball and the helmet (ROI-local circles)."""
        u0, v0 = origin
        ys = []
        for u, v, r in yellow_px:
            rr = 0.6 * r
            a0, a1 = int(max(0, v - rr)), int(min(hsv.shape[0], v + rr + 1))
            b0, b1 = int(max(0, u - rr)), int(min(hsv.shape[1], u + rr + 1))
            ys.append(hsv[a0:a1, b0:b1].reshape(-1, 3))
        out: dict[str, Optional[NDArray]] = {}
        y = np.concatenate(ys) if ys else np.zeros((0, 3), np.uint8)
        y = y[(y[:, 0] >= 15) & (y[:, 0] <= 50) & (y[:, 1] >= 30)]
        out["yellow"] = np.median(y, axis=0).astype(np.float64) if len(y) >= 5 else None
        bu0, bv0, bu1, bv1 = helmet_box
        box = hsv[max(0, bv0 - v0) : bv1 - v0 : 3, max(0, bu0 - u0) : bu1 - u0 : 3].reshape(-1, 3)
        # the balls are not helmet: hue of orange or of an over-exposed orange, well saturated
        o = box[(box[:, 0] <= 45) & (box[:, 1] >= 80) & (box[:, 2] >= 25)]
        if len(y):
            o = o[o[:, 0] < max(1.0, float(np.median(y[:, 0])) - 4)]
        out["orange"] = np.median(o, axis=0).astype(np.float64) if len(o) >= 5 else None
        if blue_px is not None:
            u, v, r = blue_px[0] - u0, blue_px[1] - v0, 0.6 * blue_px[2]
            b = hsv[int(max(0, v - r)) : int(v + r + 1), int(max(0, u - r)) : int(u + r + 1)].reshape(-1, 3)
            b = b[(b[:, 0] >= 90) & (b[:, 0] <= 140)]
            out["blue"] = np.median(b, axis=0).astype(np.float64) if len(b) >= 5 else None
        return out
