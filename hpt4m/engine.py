"""The engine: source frame -> head pose -> thermal map -> ROIs (-> OOIs), one `step(frame)` at a time.

No UI imports: the workbench and the CLI verbs turn the FrameResult into pictures and files.
"""

from __future__ import annotations

import copy
import dataclasses
import threading
from collections import OrderedDict
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional

import numpy as np

from .config import Config, PeopleConfig, get_path, set_path
from .thermal import ThermalMap
from .thermal.map import PersonHead
from .thermal.slicing import CutOnRead
from .types import Frame, FrameResult, HeadPose, OOIStageProtocol, PersonTrack, TrackResult

CLASSIFIER_PARAMS = ("ooi.classifier", "ooi.model")
"""Parameters the engine applies by swapping the OOI stage's classifier (set_classifier), map and evidence kept;
every other ooi.* parameter rebuilds the stage (it reads its section once)."""

if TYPE_CHECKING:
    from .tracking.base import Tracker


@dataclass
class ParamEffects:
    """What a batch of parameter changes did beyond setting values, for the caller to act on and to tell the user."""

    retrack: bool = False  # a tracker.* or thermal.pose change: re-read and re-track the frames read ahead
    ooi_rebuilt: bool = False  # the OOI stage was built again (type, instances and events start afresh)
    notes: list[str] = field(default_factory=list)  # human-readable, one line per effect worth logging


TRACKED_AHEAD_KEPT = 16  # results of track_ahead waiting for their step (the read-ahead is 4 frames deep)


class Engine:
    """Composes tracker -> thermal map -> ROIs (-> OOI stage). Thread-safe: one lock guards step and parameters,
    another the tracker, so that track_ahead can run on the read-ahead worker while step maps the frame before."""

    def __init__(self, config: Optional[Config] = None, *, tracker: Optional[Tracker] = None,
                 ooi: Optional[OOIStageProtocol] = None, tracker_process: bool = False) -> None:
        """tracker_process: run a built-in tracker in a process of its own (tracking.process.TrackerProcess), as
        the workbench does, so that its Python work takes no GIL from the threads beside the engine."""
        self.config = copy.deepcopy(config) if config is not None else Config()
        self.tracker_process = tracker_process
        self._lock = threading.RLock()
        self._track_lock = threading.RLock()  # the tracker's; taken after _lock where both are
        # id(frame) -> (frame, (TrackResult, pose) or the exception, tracker ms): made by track_ahead, taken by step;
        # under its own lock, so that step need not wait while the worker tracks the frame after
        self._tracked_ahead: OrderedDict[int, tuple[Frame, Any, float]] = OrderedDict()
        self._ahead_lock = threading.Lock()
        self._last_effects = ParamEffects()
        self._tracker: Optional[Tracker] = tracker  # None: built from config.tracker on first use
        self.ooi: Optional[OOIStageProtocol] = ooi  # None: no OOI stage (ooi.stage: false)
        self.thermal = ThermalMap(self.config.thermal, self.config.camera)
        if self.ooi is None and self.config.ooi.stage:  # the default OOI stage (ooi.stage: false to skip)
            from .ooi.stage import make_ooi_stage

            self.ooi = make_ooi_stage(self.config, self.thermal)

    # ------------------------------------------------------------ parameters
    def set_param(self, name: str, value: Any) -> Any:
        """Set one parameter by dotted name ("thermal.heat_rate"), validated like the config files; returns it
        coerced. What it did besides (a tracker retuned, the OOI stage rebuilt) is in `last_param_effects`."""
        with self._lock, self._track_lock:
            value = set_path(self.config, name, value)
            old = self._changed({name: value})
        self._close_stage(old)
        return value

    def apply_params(self, changes: Mapping[str, Any]) -> ParamEffects:
        """Apply parameters that config.set_path has already validated and coerced (the workbench's LiveParams),
        all before the next frame; they are not validated a second time. Returns what they did besides (also
        kept as `last_param_effects`): the caller re-reads its read-ahead frames when `retrack` is set."""
        with self._lock, self._track_lock:
            for name, value in changes.items():
                set_path(self.config, name, value, check=False)
            old = self._changed(dict(changes))
        self._close_stage(old)
        return self._last_effects

    @property
    def last_param_effects(self) -> ParamEffects:
        """The effects of the latest set_param or apply_params call (ParamEffects() before any)."""
        return self._last_effects

    def _changed(self, changes: dict[str, Any]) -> Optional[OOIStageProtocol]:
        """The one policy for what a parameter change rebuilds, for values already set in self.config (both locks
        held): tracker.* retunes the tracker; ooi.classifier / ooi.model swap the classifier, keeping the map; any
        other ooi.* builds the OOI stage again. Records the ParamEffects; returns the replaced stage, to close."""
        fx = ParamEffects(retrack=any(n.startswith("tracker.") or n == "thermal.pose" for n in changes))
        old: Optional[OOIStageProtocol] = None
        if any(n.startswith("tracker.") for n in changes):
            self._retune_tracker()
        if any(n.startswith("ooi.") and n not in CLASSIFIER_PARAMS for n in changes):
            from .ooi.stage import make_ooi_stage

            # the stage reads its section once; a new classifier in the same batch comes with the new stage
            old, self.ooi = self.ooi, make_ooi_stage(self.config, self.thermal)
            what = ", ".join(f"{n} = {v}" for n, v in changes.items() if n.startswith("ooi."))
            fx.ooi_rebuilt = True
            fx.notes.append(f"OOI stage rebuilt ({what}): type and instances start afresh")
        elif any(n in CLASSIFIER_PARAMS for n in changes) and self.ooi is not None:
            from .ooi.classify import make_classifier

            self.ooi.set_classifier(make_classifier(self.config.ooi))  # at once: the next search uses it
        self._last_effects = fx
        return old

    @staticmethod
    def _close_stage(stage: Optional[OOIStageProtocol]) -> None:
        """Close a replaced OOI stage outside the engine's locks: its worker may still finish a search."""
        if stage is not None:
            stage.close()

    def get_param(self, name: str) -> Any:
        with self._lock:
            return get_path(self.config, name)

    def reset_map(self) -> None:
        """Forget all heat (the tracker keeps its state)."""
        with self._lock:
            self.thermal.reset()

    def close(self) -> None:
        """Stop the OOI stage's worker threads and a tracker process. Call before the process exits: a thread still
        inside onnxruntime/Open3D at interpreter shutdown aborts the process ("terminate called ...")."""
        if self.ooi is not None:
            self.ooi.close()
        with self._track_lock:
            self._close_tracker()

    def _retune_tracker(self) -> None:
        """New tracker settings: a tracker process builds its tracker again (no restart); any other tracker is
        dropped and built from the new settings at the next step."""
        from .tracking.process import TrackerProcess

        if isinstance(self._tracker, TrackerProcess) and not self._builds_in_process(self.config.tracker.kind):
            self._tracker.configure(copy.deepcopy(self.config.tracker))
        else:
            self._close_tracker()

    def _close_tracker(self) -> None:
        if hasattr(self._tracker, "close"):
            self._tracker.close()
        self._tracker = None

    @staticmethod
    def _builds_in_process(kind: str) -> bool:
        """True where tracker `kind` must be built here: a plugin's, which a fresh interpreter may not import."""
        from .tracking import BUILTIN_TRACKERS

        return kind not in BUILTIN_TRACKERS

    def __enter__(self) -> "Engine":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def reset(self) -> None:
        """Forget heat and tracker state (a new source, a seek). Seek the source first: a read-ahead worker
        still tracking the old frames would otherwise feed one of them to the fresh tracker."""
        with self._lock:
            self.thermal.reset()
            self.reset_tracker()
            if self.ooi is not None:
                self.ooi.reset()

    def reset_tracker(self) -> None:
        """Forget the tracker's history and the frames tracked ahead (new tracker settings: the reader drops the
        frames it read ahead and reads them again, so that the new settings track them, in order)."""
        with self._track_lock:
            with self._ahead_lock:
                self._tracked_ahead.clear()
            if self._tracker is not None:
                self._tracker.reset()

    @property
    def tracked_ahead_count(self) -> int:
        """Frames tracked ahead (track_ahead) whose step has not taken them yet."""
        with self._ahead_lock:
            return len(self._tracked_ahead)

    @property
    def tracker(self) -> Tracker:
        """The tracker config.tracker.kind names (any registered one), built on first use."""
        if self._tracker is None:
            from .tracking import make_tracker
            from .tracking.process import TrackerProcess  # its errors come back on the frame, as a tracker's do

            if self.tracker_process and not self._builds_in_process(self.config.tracker.kind):
                self._tracker = TrackerProcess(copy.deepcopy(self.config.tracker))
            else:
                self._tracker = make_tracker(self.config.tracker)
        return self._tracker

    # ------------------------------------------------------------ the pipeline
    def _pose(self, frame: Frame) -> tuple[TrackResult, Optional[HeadPose]]:
        if self.config.thermal.pose == "truth":
            if frame.truth is None:
                return TrackResult(pose=None, reason="no ground truth in this frame (thermal.pose: truth)"), None
            pose = HeadPose(np.asarray(frame.truth.T_camera_head, dtype=np.float64), confidence=1.0, support=0,
                            timestamp=frame.timestamp)
            people = []
            if len(frame.truth.people) > 1:  # several people: each one's true head, seen or not (truth sees all)
                people = [PersonTrack(p.index, pose if p.index == 0 else
                                      HeadPose(np.asarray(p.T_camera_head, np.float64), 1.0, 0, frame.timestamp),
                                      "truth") for p in frame.truth.people]
            return TrackResult(pose=pose, people=people), pose
        tr = self.tracker.update(frame)
        return tr, tr.pose

    def track_ahead(self, frame: Frame) -> None:
        """Track `frame` before its step, on the thread that reads the frames (FrameSource.prepare, called on the
        read-ahead worker in frame order): the tracker's work on the next frames then overlaps the map's work on
        this one, on the other core. step(frame) takes the result, or raises what the tracker raised."""
        with self._track_lock:
            t0 = time.perf_counter()
            try:
                out: Any = self._pose(frame)
            except Exception as e:  # raised by step, on the engine's thread, as an inline tracker's would be
                out = e
            with self._ahead_lock:
                self._tracked_ahead[id(frame)] = (frame, out, (time.perf_counter() - t0) * 1e3)
                while len(self._tracked_ahead) > TRACKED_AHEAD_KEPT:  # frames read but never stepped (a seek)
                    self._tracked_ahead.popitem(last=False)

    def _track(self, frame: Frame) -> tuple[TrackResult, Optional[HeadPose], float]:
        """(what the tracker said, the pose, tracker ms): track_ahead's result for this frame, else tracked now."""
        with self._ahead_lock:
            ahead = self._tracked_ahead.pop(id(frame), None)
        if ahead is None or ahead[0] is not frame:
            with self._track_lock:
                t0 = time.perf_counter()
                track, pose = self._pose(frame)
                return track, pose, (time.perf_counter() - t0) * 1e3
        if isinstance(ahead[1], Exception):
            raise ahead[1]
        return ahead[1][0], ahead[1][1], ahead[2]

    def step(self, frame: Frame) -> FrameResult:
        """Run every stage on one frame."""
        with self._lock:
            t0 = time.perf_counter()
            track, pose, track_ms = self._track(frame)
            track = _merged(track, self.config.people)
            t1 = time.perf_counter()
            T_primary = None if pose is None else pose.T_camera_head
            upd = self.thermal.update(frame, T_primary, confidence=track.confidence,
                                      people=_heads(track.people, T_primary) if track.people else None)
            t2 = time.perf_counter()
            level = self.config.thermal.slice_percent
            rois = self.thermal.rois_at(level)
            layer_ids, layers = self.thermal.voxel_layers()
            person_rois = CutOnRead({pid: self.thermal.slice_view(pid) for pid in layer_ids}, level)
            t3 = time.perf_counter()
            centres, heat, colors = self.thermal.voxels()
            res = FrameResult(
                frame=frame, track=track, pose=pose, T_world_camera=self.thermal.camera_pose(frame),
                voxel_centres=centres, voxel_heat=heat, voxel_colors=colors, points=upd.points_world,
                point_heat=upd.point_heat, point_colors=upd.point_colors, point_uv=upd.point_uv, rois=rois,
                motion_factor=upd.motion_factor, envelope_diameter=self.config.thermal.envelope_diameter,
                envelope_range=self.config.thermal.max_range, voxel_layers=layers, layer_ids=layer_ids,
                person_rois=person_rois,
            )
            res.timings_ms = {"track": track_ms, "thermal": (t2 - t1) * 1e3, "rois": (t3 - t2) * 1e3}
            if frame.depth_invalid:
                res.notes.append(f"{frame.depth_invalid} depth pixels were NaN, infinite or negative: treated as holes")
            if upd.clock_note:
                res.notes.append(upd.clock_note)
            if self.ooi is not None:
                t4 = time.perf_counter()
                res.ooi = self.ooi.update(frame, res)
                res.timings_ms["ooi"] = (time.perf_counter() - t4) * 1e3
            res.timings_ms["total"] = (time.perf_counter() - t0) * 1e3
            return res


def _merged(track: TrackResult, people: PeopleConfig) -> TrackResult:
    """The tracked people under the ids the operator's merges give them (people.roster's same_as): one person the
    tracker gave two ids is one person in every output. Two of them in one frame: the one with the surer pose."""
    if not track.people or not any(e.same_as is not None for e in people.roster):
        return track
    out: list[PersonTrack] = []
    at: dict[int, int] = {}
    for person in track.people:
        pid = people.resolve(person.id)
        moved = person if pid == person.id else dataclasses.replace(person, id=pid)
        k = at.get(pid)
        if k is None:
            at[pid] = len(out)
            out.append(moved)
        elif person.pose is not None and (out[k].pose is None or person.confidence > out[k].confidence):
            out[k] = moved
    return dataclasses.replace(track, people=out)


def _heads(people: list[PersonTrack], T_primary) -> list[PersonHead]:
    """The tracked people as the thermal map's heads; the primary's pose the very array of the map's own pose (the
    map tells the primary by identity)."""
    heads = []
    for person in people:
        T = None if person.pose is None else person.pose.T_camera_head
        if T is not None and T_primary is not None and T is not T_primary and np.array_equal(T, T_primary):
            T = T_primary
        heads.append(PersonHead(person.id, T, person.confidence))
    return heads
