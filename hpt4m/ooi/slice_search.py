"""Slice search: classify the attention ROI cut at several gradient-slice levels and keep the best (thesis 4.3).

The 100% slice is the whole gaze envelope and, with objects clustered together, holds several of them;
cutting the same map at 80, 60, 40, 20% sifts it down to the hottest core. Every level's attended ROI (the
cluster taking the most of this frame's heating -- heat left on a neighbour from an earlier look is memory, not
the current object -- or the hottest when nothing heats now) is cropped (masked to its cluster) and all crops go to the classifier in one batch. The winner (`select`):
"tightest", the tightest level whose best non-background class is confident (score >= `confident`) -- the
hottest core is what the subject attends, a looser slice also holds its confident neighbours -- falling
back to the best score at any level; or "best", the highest non-background score at any level.

`slice_search(view, color, classifier)` is the pure step. `SliceSearcher` runs it off the frame loop: a
worker thread (hpt4m.ooi.worker.LatestWorker) takes the latest request (older unserved ones are dropped), so a slow classifier never
stalls tracking; results come back tagged with the frame index they belong to. `mode="sync"` runs each
request at once, for tests and evaluations.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field, replace
from typing import Mapping, Optional, Protocol, Sequence, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..thermal.slicing import attended
from ..types import ROI
from .classify import BACKGROUND, MIN_CROP_PX, Classifier
from .worker import LatestWorker

DEFAULT_LEVELS = (100.0, 80.0, 60.0, 40.0, 20.0)
SELECT = ("tightest", "best")


class Cutter(Protocol):
    """Anything that cuts ROIs at a slice level: a thermal SliceView, or a test double built from boxes."""

    def cut(self, slice_percent: float) -> list[ROI]: ...


@dataclass
class LevelResult:
    """What one slice level gave: its attended ROI (None when the level has none) and its class scores."""

    level: float  # slice level, %
    roi: Optional[ROI]
    scores: dict[str, float] = field(default_factory=dict)  # {} when nothing was classified
    reason: str = ""  # why there are no scores ("no ROI", "ROI 2x3 px is too small"); "" when classified

    @property
    def best(self) -> tuple[Optional[str], float]:
        """(class, score) of the best non-background class, (None, 0) without scores."""
        return best_class(self.scores)


@dataclass
class SliceSearchResult:
    """The outcome of one slice search."""

    frame_index: int  # the frame the ROI came from (results arrive later than that in async mode)
    timestamp: float  # seconds, of that frame
    levels: list[LevelResult]  # one per requested level, in request order
    best_level: Optional[float] = None  # %, the level whose class won; None when nothing was classified
    best_class: Optional[str] = None  # the winning non-background class
    best_score: float = 0.0
    reason: str = ""  # "" when classified, else why not ("no ROI at any level")
    ms: float = 0.0  # time the search took (cut + crop + classify)
    person: Optional[int] = None  # several people: whose layer was searched (None: the map's own heat)

    def table(self) -> dict[float, dict[str, float]]:
        """{level: {class: score}} of the classified levels."""
        return {lv.level: dict(lv.scores) for lv in self.levels if lv.scores}

    @property
    def where(self) -> Optional[NDArray[np.float64]]:
        """(3,) world, metres: the heat-weighted centre of the winning level's attended cluster (what the subject
        looked at, as the map saw it); None when nothing won."""
        lv = next((r for r in self.levels if r.level == self.best_level and r.roi is not None), None)
        return None if lv is None else np.asarray(lv.roi.centroid_world, dtype=np.float64)


def best_class(scores: dict[str, float]) -> tuple[Optional[str], float]:
    """(class, score) with the highest score other than background; (None, 0.0) for no scores."""
    best, best_s = None, 0.0
    for c, s in scores.items():
        if c != BACKGROUND and (best is None or s > best_s):
            best, best_s = c, float(s)
    return best, best_s


def check_levels(levels: Sequence[float]) -> tuple[float, ...]:
    """Slice levels as floats in (0, 100]; ConfigError saying what came otherwise."""
    out = tuple(float(x) for x in levels)
    if not out or any(not (0.0 < x <= 100.0) for x in out):
        raise ConfigError(f"slice levels must be a non-empty list of percentages in (0, 100], got {list(levels)}")
    return out


def snap_to_objects(roi: ROI, objects: Sequence, *, min_px: int = 4,
                    min_fraction: float = 0.1) -> Optional[tuple[tuple[int, int, int, int], NDArray[np.bool_]]]:
    """(box, box-local mask) spanning the ROI and the objects its hot pixels cover, or None when they cover none.

    objects: things with .box (u0, v0, u1, v1) and a box-local .mask, e.g. the candidate finder's clusters (planes
    removed, so the table an object stands on is none of them). The slice selects what the subject attends; the
    objects' own outlines delimit the crop, so a tight slice that holds only the base of a drill still shows
    the drill. An object counts when at least `min_px` and `min_fraction` of its pixels are hot (a neighbour
    the slice only grazes does not). The ROI's own box stays in: a flat object lies in the removed table plane
    and is no candidate.
    """
    m = getattr(roi, "mask", None)
    u0, v0, u1, v1 = (int(x) for x in roi.box)
    if m is None or np.asarray(m).shape != (v1 - v0, u1 - u0) or not objects:
        return None
    m = np.asarray(m, dtype=bool)
    hit = []
    for ob in objects:
        a0, b0, a1, b1 = (int(x) for x in ob.box)
        i0, j0, i1, j1 = max(u0, a0), max(v0, b0), min(u1, a1), min(v1, b1)
        if i1 <= i0 or j1 <= j0:
            continue
        om = np.asarray(ob.mask, dtype=bool)
        if om.shape != (b1 - b0, a1 - a0):
            continue
        hot = int(np.count_nonzero(m[j0 - v0 : j1 - v0, i0 - u0 : i1 - u0] & om[j0 - b0 : j1 - b0, i0 - a0 : i1 - a0]))
        if hot >= max(min_px, min_fraction * int(np.count_nonzero(om))):
            hit.append(ob)
    if not hit:
        return None
    box = (min([u0] + [int(o.box[0]) for o in hit]), min([v0] + [int(o.box[1]) for o in hit]),
           max([u1] + [int(o.box[2]) for o in hit]), max([v1] + [int(o.box[3]) for o in hit]))
    mask = np.zeros((box[3] - box[1], box[2] - box[0]), dtype=bool)
    mask[v0 - box[1] : v1 - box[1], u0 - box[0] : u1 - box[0]] = m
    for o in hit:
        a0, b0, a1, b1 = (int(x) for x in o.box)
        mask[b0 - box[1] : b1 - box[1], a0 - box[0] : a1 - box[0]] |= np.asarray(o.mask, dtype=bool)
    return box, mask


def crop_roi(color: NDArray[np.uint8], roi: ROI, *, support: Optional[NDArray[np.bool_]] = None, close_px: int = 5,
             pad: int = 4, context: float = 0.0) -> tuple[Optional[NDArray[np.uint8]], Optional[NDArray[np.bool_]], str]:
    """(crop, mask, "") of an ROI's box in `color` (H, W, 3), clipped to the image; (None, None, why) when the
    clipped box is under MIN_CROP_PX on a side (an ROI at the image edge or off-screen) or its mask is empty.

    support: optional (H, W) bool of supporting-surface pixels (floor, walls, table tops: the candidate
    finder's planes). The hot slice spreads over the table an object stands on; those pixels leave the
    mask (closed over `close_px` first, the map's mask being a strided sample) and the crop shrinks to the
    rest plus `pad` px, so the classifier sees the objects in the hot region rather than the table.
    context: grow the box on every side by this fraction of its longer side (the mask grows with False): a tight
    slice picks the object but may hold only a part of it, and a classifier needs the object's outline.
    """
    H, W = color.shape[:2]
    u0, v0, u1, v1 = (int(x) for x in roi.box)
    m0 = getattr(roi, "mask", None)
    if context > 0:
        g = int(round(context * max(u1 - u0, v1 - v0)))
        if m0 is not None and np.asarray(m0).shape == (v1 - v0, u1 - u0):
            m0 = np.pad(np.asarray(m0, dtype=bool), g)
        u0, v0, u1, v1 = u0 - g, v0 - g, u1 + g, v1 + g
    cu0, cv0, cu1, cv1 = max(u0, 0), max(v0, 0), min(u1, W), min(v1, H)
    if cu1 - cu0 < MIN_CROP_PX or cv1 - cv0 < MIN_CROP_PX:
        return None, None, f"ROI {max(cu1 - cu0, 0)}x{max(cv1 - cv0, 0)} px in the image is too small to classify"
    mask = None
    m = m0
    if m is not None and np.asarray(m).shape == (v1 - v0, u1 - u0):
        mask = np.asarray(m, dtype=bool)[cv0 - v0 : cv1 - v0, cu0 - u0 : cu1 - u0]
        if not mask.any():
            return None, None, "ROI mask has no pixel in the image"
    if support is not None and np.asarray(support).shape == (H, W):
        import cv2

        full = np.ones((cv1 - cv0, cu1 - cu0), dtype=bool) if mask is None else mask
        if close_px > 1:
            k = np.ones((close_px, close_px), np.uint8)
            full = cv2.morphologyEx(full.astype(np.uint8), cv2.MORPH_CLOSE, k).astype(bool)
        full = full & ~np.asarray(support, dtype=bool)[cv0:cv1, cu0:cu1]
        vs, us = np.nonzero(full)
        if len(vs) == 0:
            return None, None, "ROI lies on supporting surfaces only"
        a0, b0 = max(int(us.min()) - pad, 0), max(int(vs.min()) - pad, 0)
        a1, b1 = min(int(us.max()) + 1 + pad, full.shape[1]), min(int(vs.max()) + 1 + pad, full.shape[0])
        if a1 - a0 < MIN_CROP_PX or b1 - b0 < MIN_CROP_PX:
            return None, None, f"ROI off its supporting surface is {a1 - a0}x{b1 - b0} px, too small to classify"
        mask = full[b0:b1, a0:a1]
        cu0, cv0, cu1, cv1 = cu0 + a0, cv0 + b0, cu0 + a1, cv0 + b1
    return color[cv0:cv1, cu0:cu1], mask, ""


def slice_search(
    view: Optional[Cutter],
    color: NDArray[np.uint8],
    classifier: Classifier,
    *,
    levels: Sequence[float] = DEFAULT_LEVELS,
    masked: bool = True,
    frame_index: int = -1,
    timestamp: float = 0.0,
    support: Optional[NDArray[np.bool_]] = None,
    select: str = "tightest",
    confident: float = 0.5,
    context: float = 0.0,
    objects: Optional[Sequence] = None,
) -> SliceSearchResult:
    """Classify the attended ROI (`thermal.slicing.attended`) of each slice level of `view` in one batch; keep the best level and class.

    view: the frame's slice view (thermal.ThermalMap.slice_view()); None = no map yet.
    color: (H, W, 3) uint8 RGB of the frame the view was projected into.
    masked: grey out the box pixels outside the ROI's cluster (what makes the levels differ inside one box).
    support: (H, W) bool supporting-surface pixels to cut out of every ROI (see `crop_roi`); None = keep all.
    select: "tightest" (the tightest level whose best class scores >= `confident`, else the best score) or "best".
    context: grow each crop's box by this fraction of its longer side (see `crop_roi`).
    objects: the agent's object candidates (.box, .mask); a level's crop then spans the objects its hot pixels
    touch (`snap_to_objects`), the ROI box when they touch none.
    Never raises for a missing, empty or off-screen ROI: those levels get a reason and no scores.
    """
    t0 = time.perf_counter()
    levels = check_levels(levels)
    if select not in SELECT:
        raise ConfigError(f"slice search select must be one of {', '.join(SELECT)}, got {select!r}")
    results = [LevelResult(lv, None) for lv in levels]
    crops, masks, which = [], [], []
    same: list[tuple[LevelResult, int]] = []  # levels whose crop equals an earlier level's: classified once
    for res in results:
        rois = view.cut(res.level) if view is not None else []
        if not rois:
            res.reason = "no ROI"
            continue
        res.roi = attended(rois)
        snapped = snap_to_objects(res.roi, objects) if objects else None
        target = res.roi if snapped is None else replace(res.roi, box=snapped[0], mask=snapped[1])
        crop, mask, why = crop_roi(color, target, support=None if snapped else support, context=context)
        if crop is None:
            res.reason = why
            continue
        mask = mask if masked else None
        # crops are views into `color`: the same start address and shape is the same region
        k = next((j for j, w in enumerate(which) if crops[j].shape == crop.shape and _addr(crops[j]) == _addr(crop)
                  and _same_mask(masks[j], mask)), None)
        if k is not None:
            same.append((res, k))
            continue
        crops.append(crop)
        masks.append(mask)
        which.append(res)
    if crops:
        for res, scores in zip(which, classifier.classify_batch(crops, masks)):
            res.scores = scores
        for res, k in same:
            res.scores = dict(which[k].scores)
    out = SliceSearchResult(frame_index, timestamp, results)
    for res in results:
        c, s = res.best
        if c is not None and (out.best_class is None or s > out.best_score):
            out.best_level, out.best_class, out.best_score = res.level, c, s
    if select == "tightest":
        for res in sorted(results, key=lambda r: r.level):
            c, s = res.best
            if c is not None and s >= confident:
                out.best_level, out.best_class, out.best_score = res.level, c, s
                break
    if out.best_class is None:
        out.reason = "no ROI at any level" if all(r.roi is None for r in results) else (
            "; ".join(sorted({r.reason for r in results if r.reason})) or "only background")
    out.ms = (time.perf_counter() - t0) * 1e3
    return out


def _addr(a: NDArray) -> int:
    return int(a.__array_interface__["data"][0])


def _same_mask(a: Optional[NDArray], b: Optional[NDArray]) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return a.shape == b.shape and bool(np.array_equal(a, b))


@dataclass
class _Request:
    views: list[tuple[Optional[int], Optional[Cutter]]]  # (whose: None = the map's heat, their view)
    color: NDArray[np.uint8]
    frame_index: int
    timestamp: float
    support: Optional[NDArray[np.bool_]] = None
    objects: Optional[Sequence] = None


class SliceSearcher:
    """Runs slice searches for a stream of frames, off the caller's thread (`mode="async"`) or inline ("sync"),
    on a LatestWorker (hpt4m.ooi.worker).

    submit(view, color, frame_index, timestamp) hands over the newest ROI; in async mode a pending request
    not yet started is replaced (only the latest matters). With several people, `view` is {person id: their
    view} and one request searches each one's layer (a result per person, tagged with `person`, so everyone is
    searched as often as one subject would be). latest() returns the newest finished result (tagged with its
    frame index), poll() the finished results not yet collected, oldest first.
    """

    def __init__(self, classifier: Classifier, *, levels: Sequence[float] = DEFAULT_LEVELS, masked: bool = True,
                 mode: str = "async", select: str = "tightest", confident: float = 0.5, context: float = 0.0) -> None:
        if mode not in ("async", "sync"):
            raise ConfigError(f"slice search mode must be async or sync, got {mode!r}")
        self.classifier = classifier
        self.levels = check_levels(levels)
        self.masked = masked
        self.mode = mode
        if select not in SELECT:
            raise ConfigError(f"slice search select must be one of {', '.join(SELECT)}, got {select!r}")
        self.select, self.confident, self.context = select, float(confident), float(context)
        self._latest_lock = threading.Lock()
        self._latest: Optional[SliceSearchResult] = None
        self._worker: LatestWorker[_Request, list[SliceSearchResult]] = LatestWorker(
            self._run, name="hpt4m-slice-search", mode=mode, daemon=True,
            describe=lambda req: f"frame {req.frame_index}", on_result=self._keep_latest)

    @property
    def errors(self) -> list[str]:
        """Classifier failures in the worker, newest last (it keeps running)."""
        return self._worker.errors

    @property
    def dropped(self) -> int:
        """Requests replaced before they started."""
        return self._worker.dropped

    @property
    def closed(self) -> bool:
        return self._worker.closed

    def _run(self, req: _Request) -> list[SliceSearchResult]:
        out = []
        for person, view in req.views:
            res = slice_search(view, req.color, self.classifier, levels=self.levels, masked=self.masked,
                               frame_index=req.frame_index, timestamp=req.timestamp, support=req.support,
                               select=self.select, confident=self.confident, context=self.context, objects=req.objects)
            res.person = person
            out.append(res)
        return out

    def _keep_latest(self, results: list[SliceSearchResult]) -> None:
        with self._latest_lock:
            for res in results:  # several people: the best of the frame's (the display's "what is attended")
                if self._latest is None or res.frame_index > self._latest.frame_index or (
                        res.frame_index == self._latest.frame_index and res.best_score > self._latest.best_score):
                    self._latest = res

    def submit(self, view: Union[Optional[Cutter], Mapping[int, Cutter]], color: NDArray[np.uint8], frame_index: int,
               timestamp: float, support: Optional[NDArray[np.bool_]] = None,
               objects: Optional[Sequence] = None) -> Union[None, SliceSearchResult, list[SliceSearchResult]]:
        """Queue (async: returns None) or run (sync: returns the result; a list of them, one per person, for a
        mapping of views) a search of this frame's ROIs."""
        many = isinstance(view, Mapping)
        views = [(int(p), v) for p, v in view.items()] if many else [(None, view)]
        res = self._worker.submit(_Request(views, color, int(frame_index), float(timestamp), support, objects))
        return res if res is None or many else res[0]

    @property
    def busy(self) -> bool:
        """A request is running or waiting."""
        return self._worker.busy

    def latest(self) -> Optional[SliceSearchResult]:
        with self._latest_lock:
            return self._latest

    def forget(self) -> None:
        """Drop the finished results: a new run (loop, seek, source) numbers its frames from 0 again, and latest()
        keeps the highest frame index, so the old run's last search would stand for the whole new run."""
        self._worker.poll()
        with self._latest_lock:
            self._latest = None

    def poll(self) -> list[SliceSearchResult]:
        """Finished results not collected yet, oldest first (a request's per-person results in its order)."""
        return [res for results in self._worker.poll() for res in results]

    def wait(self, timeout: float = 10.0) -> bool:
        """Block until no request is running or waiting (True) or the timeout passes (False)."""
        return self._worker.wait(timeout)

    def close(self) -> None:
        """Stop the worker (a running search finishes first)."""
        self._worker.close(timeout=10.0)

    def __enter__(self) -> "SliceSearcher":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
