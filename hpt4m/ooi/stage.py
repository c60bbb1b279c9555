"""The OOI stage the engine calls after the ROIs: slice search, OOI map, candidates and frontiers.

`OOIStage(config, thermal=engine.thermal).update(frame, result) -> OOIResult` once per frame. The slice
search runs on a worker thread (ooi.search_mode: async) so a slow classifier never stalls the frame loop,
and the candidate pass over the agent's whole view, which costs about a second, runs on a second one
(both hpt4m.ooi.worker.LatestWorker; the pass's plane fits in a child process, hpt4m.ooi.candidate_process, since
Open3D holds the GIL through them) every `candidate_every` frames, or sooner once the camera has moved `candidate_move` or turned
`candidate_turn_deg` since the last pass; their results are applied when ready, tagged with their frame. In
sync mode both run inline, for tests and evaluations.

A moving camera: every pass merges into the instances by world position (OOIMap.add_candidates), and the
slice search snaps its crops to the latest pass's objects re-projected into the current view.

When the machine is too slow for the async work, the frame loop waits for it rather than dropping it: a search
more than `search_max_lag` of source time behind, or a candidate pass more than `candidate_max_lag` behind, is
waited for (lag_waits counts it). What the map sees then depends on the source's time, not on the wall clock: a
slow machine plays slower (a live camera drops frames instead) but loses no dwell.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..config import Config
from ..thermal.slicing import slice_threshold
from ..types import ROI, Frame, FrameResult, OOIResult
from ..geometry import rotation_angle
from .candidate_process import CandidateProcess
from .candidates import Candidate, CandidateParams, classify_candidates, find_candidates, reproject_candidates
from .classify import Classifier, make_classifier
from .frontiers import FrontierMap, FrontierResult
from .instance_map import MapParams, OOIMap
from .slice_search import SliceSearcher, SliceSearchResult
from .worker import LatestWorker


class _FixedROIs:
    """A cutter that returns the engine's ROIs at every level (no thermal map given: a one-level search)."""

    def __init__(self, rois: list[ROI]) -> None:
        self.rois = rois

    def cut(self, slice_percent: float) -> list[ROI]:
        return self.rois


def map_params(cfg) -> MapParams:
    """MapParams from an OOIConfig."""
    return MapParams(confident_score=cfg.confident_score, dwell_time=cfg.dwell_time, dwell_gap=cfg.dwell_gap,
                     type_min_dwells=cfg.type_min_dwells, candidate_min_score=cfg.candidate_min_score,
                     instance_radius=cfg.instance_radius, instance_overlap=cfg.instance_overlap,
                     dwell_instances=cfg.dwell_instances,
                     current_radius=cfg.current_radius, current_share=cfg.current_share,
                     lost_alert_after=cfg.lost_alert_after)


def candidate_params(cfg, body_radius: float = 0.35) -> CandidateParams:
    """CandidateParams from an OOIConfig."""
    return CandidateParams(stride=cfg.candidate_stride, voxel=cfg.candidate_voxel, plane_distance=cfg.plane_distance,
                           plane_noise_at_1m=cfg.plane_noise_at_1m, plane_min_points=cfg.plane_min_points,
                           max_planes=cfg.max_planes, cluster_eps=cfg.cluster_eps,
                           cluster_min_points=cfg.cluster_min_points, min_size=cfg.candidate_min_size,
                           max_size=cfg.candidate_max_size, body_radius=body_radius, depth_max=cfg.candidate_depth_max)


class OOIStage:
    """Composes slice search, OOI map, object candidates and frontiers; implements types.OOIStageProtocol."""

    def __init__(self, config: Optional[Config] = None, *, classifier: Optional[Classifier] = None,
                 thermal: Any = None, mode: Optional[str] = None) -> None:
        self.config = config if config is not None else Config()
        cfg = self.config.ooi
        self.classifier = classifier if classifier is not None else make_classifier(cfg)
        self.thermal = thermal  # a ThermalMap: slice_view() gives every level; None = the engine's ROIs only
        self.mode = mode or cfg.search_mode
        self.searcher = SliceSearcher(self.classifier, levels=cfg.slice_levels, masked=cfg.search_masked, mode=self.mode,
                                      select=cfg.slice_select, confident=cfg.confident_score, context=cfg.crop_context)
        self.map = OOIMap(map_params(cfg))
        self.frontier_map = FrontierMap(cfg.frontier_cell)
        self._frontiers: Optional[FrontierResult] = None
        self._last_search = self._last_cand = self._last_frontier = None
        self._last_t: Optional[float] = None
        # one candidate pass at a time; not a daemon (see hpt4m.ooi.worker): a pass is short, and the interpreter
        # waits for it at exit instead of killing it inside OpenCV / Open3D. Each result: (frame, t, pass, its pose)
        self._cand_worker: LatestWorker[tuple, tuple[int, float, list[Candidate], NDArray]] = LatestWorker(
            lambda args: self._candidates(*args), name="hpt4m-candidates", mode=self.mode, daemon=False)
        # async: the pass's geometry in a child process (Open3D holds the GIL through its plane fits)
        self._cand_proc = CandidateProcess() if self.mode == "async" and cfg.candidate_process else None
        self._cand_frame = -1
        self._objects: list[Candidate] = []  # the latest candidate pass: slice-search crops snap to these
        self._objects_pose: Optional[NDArray] = None  # T_world_camera of the frame the objects' boxes are in
        self._objects_view: Optional[tuple[NDArray, list[Candidate]]] = None  # (pose, objects re-projected there)
        self._cand_pose: Optional[NDArray] = None  # T_world_camera of the latest candidate pass
        self.errors: list[str] = []
        self.search_log: Optional[list[SliceSearchResult]] = None  # evaluations set a list: every applied search
        self._search_t = self._cand_t = 0.0  # source time of the latest search request / candidate pass
        self.lag_waits = {"search": 0, "candidates": 0}  # times the frame loop waited for async work (search_max_lag...)

    def _search_slot(self, t: float) -> bool:
        """May a search be submitted at source time t? Async: when the worker is free; when it is busy with a request
        less than search_max_lag old, not yet (the next frame asks again: no request is replaced unseen); when it is
        busy with an older one, after waiting for it. So the time between searches that reach the map depends on the
        source's time, not on how loaded the machine is, and a dwell's confident run never breaks for want of CPU."""
        if self.mode == "sync" or not self.searcher.busy:
            return True
        if self._search_not_yet(t):
            return False
        self.searcher.wait(timeout=60.0)
        self.lag_waits["search"] += 1
        return True

    def _search_not_yet(self, t: float) -> bool:
        """_search_slot's answer without waiting: async, the worker busy with a request under search_max_lag old."""
        return self.mode == "async" and self.searcher.busy and t - self._search_t < self.config.ooi.search_max_lag

    @property
    def candidates_busy(self) -> bool:
        """A candidate pass is running or waiting to start."""
        return self._cand_worker.busy

    @property
    def candidate_pid(self) -> Optional[int]:
        """The process id of the candidate pass's child (ooi.candidate_process, async); None without one (yet)."""
        return None if self._cand_proc is None else self._cand_proc.pid

    def _apply_search(self, res: SliceSearchResult) -> None:
        self.map.add_search(res)
        if self.search_log is not None:
            self.search_log.append(res)

    def set_classifier(self, classifier: Classifier) -> None:
        """Classify with `classifier` from the next search on (a new model chosen live); the map and its
        evidence are kept, so classes the new model names add to what the old one found."""
        self.classifier = classifier
        self.searcher.classifier = classifier

    # ------------------------------------------------------------ pieces
    def _candidates(self, frame: Frame, T_world_camera: NDArray, T_camera_head: Optional[NDArray],
                    up: NDArray) -> Optional[tuple[int, float, list[Candidate], NDArray]]:
        """One candidate pass: (frame index, its time, the classified candidates, T_world_camera); None on failure."""
        try:
            body = max(self.config.thermal.body_radius, 0.3)
            params = candidate_params(self.config.ooi, body)
            if self._cand_proc is not None:
                cands = self._cand_proc.find(frame.depth, frame.intrinsics, T_world_camera,
                                             T_camera_head=T_camera_head, up_world=up, params=params)
            else:
                cands = find_candidates(frame, T_world_camera, T_camera_head=T_camera_head, up_world=up, params=params)
            classify_candidates(cands, frame.color, self.classifier, masked=True)  # the cluster alone, not the table
        except Exception as e:  # keep the stage alive; report it
            self.errors.append(f"candidates frame {frame.index}: {type(e).__name__}: {e}")
            return None
        return frame.index, frame.timestamp, cands, T_world_camera

    def _camera_moved(self, T_world_camera: NDArray) -> bool:
        """The camera has moved candidate_move or turned candidate_turn_deg since the latest candidate pass."""
        if self._cand_pose is None:
            return False
        cfg = self.config.ooi
        moved = float(np.linalg.norm(T_world_camera[:3, 3] - self._cand_pose[:3, 3]))
        turned = float(np.degrees(rotation_angle(T_world_camera[:3, :3], self._cand_pose[:3, :3])))
        return moved >= cfg.candidate_move or turned >= cfg.candidate_turn_deg

    def snap_objects(self, T_world_camera: NDArray, intr) -> list[Candidate]:
        """The latest pass's objects as the camera at T_world_camera sees them (re-projected when it has moved since)."""
        if not self._objects or self._objects_pose is None or np.allclose(T_world_camera, self._objects_pose, atol=1e-9):
            return self._objects
        if self._objects_view is None or not np.array_equal(self._objects_view[0], T_world_camera):
            objs = reproject_candidates(self._objects, T_world_camera, intr, voxel=self.config.ooi.candidate_voxel)
            self._objects_view = (T_world_camera.copy(), objs)
        return self._objects_view[1]

    def _up_world(self, T_world_camera: NDArray) -> NDArray:
        if np.allclose(T_world_camera, np.eye(4)):  # no camera pose: the configured up direction, camera frame
            return np.asarray(self.config.thermal.up_camera, dtype=np.float64)
        return np.array([0.0, 0.0, 1.0])

    def hot_slice(self, result: FrameResult, person: Optional[int] = None) -> tuple[NDArray, NDArray]:
        """((N, 3) world centres, (N,) heat) of the subject's hot slice (several people: of person `person`'s own
        layer, result.voxel_layers' column): heat >= the current_slice threshold and current_min_heat."""
        heat = np.asarray(result.voxel_heat) if person is None else \
            np.asarray(result.voxel_layers)[:, result.layer_ids.index(person)]
        if len(heat) == 0:
            return np.zeros((0, 3)), np.zeros(0)
        cfg = self.config.ooi
        hot = heat >= max(slice_threshold(heat, cfg.current_slice), cfg.current_min_heat)
        return np.asarray(result.voxel_centres)[hot], heat[hot]

    def _search_views(self, result: FrameResult) -> Any:
        """What the next slice search cuts: the map's slice view (the engine's ROIs without a map); with several
        people {id: their layer's view} of those with a pose and ROIs of their own now; None: nothing to search."""
        if result.pose is None or not result.rois:
            return None
        if result.person_rois and self.thermal is not None:
            # bystanders are tracked but not searched: their attention is no evidence of the team's type
            posed = {p.id for p in result.track.people if p.pose is not None
                     and self.config.people.role(p.id) != "bystander"}
            rois = result.person_rois  # cut on read: a bystander's are never cut
            views = {pid: self.thermal.slice_view(pid) for pid in rois if pid in posed and rois[pid]}
            views = {pid: v for pid, v in views.items() if v is not None}
            return views or None
        view = self.thermal.slice_view() if self.thermal is not None else None
        return view if view is not None else _FixedROIs(list(result.rois))

    # ------------------------------------------------------------ the hook
    def update(self, frame: Frame, result: FrameResult) -> OOIResult:
        """One frame: submit a slice search, apply finished work, update states, events and frontiers."""
        cfg = self.config.ooi
        t, idx = float(frame.timestamp), int(frame.index)
        dt = 0.0 if self._last_t is None else max(t - self._last_t, 0.0)
        self._last_t = t
        n_events = len(self.map.events)
        pose = result.pose
        T_world_camera = np.asarray(result.T_world_camera, dtype=np.float64)

        # slice search of the attention ROI (several people: of each one's own layer)
        if self._last_search is not None and idx < self._last_search:
            self._last_search = None
        due = (self._last_search is None or idx - self._last_search >= cfg.search_every) and not self._search_not_yet(t)
        views = self._search_views(result) if due else None  # what to search, only when a search may go
        if views is not None and self._search_slot(t):
            self.searcher.submit(views, frame.color, idx, t,
                                 objects=self.snap_objects(T_world_camera, frame.intrinsics)
                                 if cfg.snap_to_objects else None)
            self._last_search, self._search_t = idx, t
        for res in self.searcher.poll():
            self._apply_search(res)

        # candidates from the agent's own view, at a low rate, and only with a head pose: without one the
        # subject's body and helmet cannot be told from the objects
        if self._last_cand is not None and idx < self._last_cand:
            self._last_cand = None  # the source looped or seeked back
        # not while the child starts: its first pass waits for it to import Open3D (seconds under load), and the
        # frames must not stall for that at the start of every run
        warming = self._cand_proc is not None and self._cand_proc.warming
        if self._cand_worker.busy and t - self._cand_t > cfg.candidate_max_lag and not warming:
            self._cand_worker.wait(timeout=None)  # the pass is too far behind the frames: wait rather than lose attention
            self.lag_waits["candidates"] += 1
        if pose is not None and not self._cand_worker.busy:
            if self._last_cand is None or idx - self._last_cand >= cfg.candidate_every \
                    or self._camera_moved(T_world_camera):
                self._last_cand, self._cand_t = idx, t
                self._cand_pose = T_world_camera.copy()
                T_camera_head = None if pose is None else np.asarray(pose.T_camera_head)
                # sync: runs it now
                self._cand_worker.submit((frame, T_world_camera, T_camera_head, self._up_world(T_world_camera)))
        self._apply_candidates()

        # instance states, subject presence; several people: what each participant attends, by their own layer
        participants = [p for p in result.layer_ids if self.config.people.role(p) != "bystander"]
        if participants:
            self.map.update_people_attention({pid: self.hot_slice(result, pid) for pid in participants}, t, dt, idx)
        else:
            hot, hot_heat = self.hot_slice(result) if pose is not None else (None, None)
            self.map.update_attention(hot, t, dt, idx, hot_heat=hot_heat)
        self.map.update_subject(self._someone_present(frame, result), t, idx, participants=participants or None)

        # frontiers
        if self._last_frontier is None or not 0 <= idx - self._last_frontier < cfg.frontier_every:
            self._last_frontier = idx
            self.frontier_map.add_reached(result.voxel_centres)
            self._frontiers = self.frontier_map.frontiers(result.points)

        insts = self.map.instances
        return OOIResult(
            frame_index=idx, search=self.searcher.latest(), ooi_type=self.map.ooi_type,
            evidence=dict(self.map.evidence), instances=insts,
            n_discovered=sum(i.discovered_at is not None for i in insts), events=self.map.events[n_events:],
            frontiers=self._frontiers, subject_lost_s=self.map.lost_for, alert=self.map.alert,
            candidates_frame=self._cand_frame, errors=(self.errors + self.searcher.errors)[-8:],
        )

    def reset(self) -> None:
        """Forget the mission (a new source): type, instances, events, frontiers; the worker keeps running."""
        self.finish()
        self.searcher.forget()
        self.map = OOIMap(map_params(self.config.ooi))
        self.frontier_map.reset()
        self._frontiers = None
        self._last_search = self._last_cand = self._last_frontier = self._last_t = None
        self._search_t = self._cand_t = 0.0
        self._cand_worker.poll()  # a pass of the old run is not applied to the new one
        self._cand_frame = -1
        self._objects, self._objects_pose, self._objects_view, self._cand_pose = [], None, None, None

    def _someone_present(self, frame: Frame, result: FrameResult) -> bool:
        """Whether anyone is still there: the alert waits for the last participant to leave (several people; a
        bystander still in view does not hold it). A ground-truth pose exists even when the subject has left; then
        the head's visibility decides."""
        truth = self.config.thermal.pose == "truth" and frame.truth is not None
        people = result.track.people
        if not people:
            return result.pose is not None and not (truth and not frame.truth.helmet_visible)
        roster = self.config.people
        if truth and frame.truth.people:
            return any(p.head_visible for p in frame.truth.people
                       if roster.role(roster.resolve(p.index)) != "bystander")
        return any(p.pose is not None for p in people if roster.role(p.id) != "bystander")

    def _apply_candidates(self) -> None:
        """The candidate pass that finished since the last call, into the OOI map."""
        passes = self._cand_worker.poll()
        ready = passes[-1] if passes else None  # one pass at a time: at most the newest is left to apply
        if ready is not None:
            self._cand_frame = ready[0]
            self._objects, self._objects_pose, self._objects_view = ready[2], ready[3], None
            self.map.add_candidates(ready[2], ready[1])

    def finish(self, timeout: float = 30.0) -> None:
        """Wait for the running search and candidate pass, and apply them (evaluations and the exporters call this
        before reading the map: a short run's only pass may finish only now, in a candidate child still warming)."""
        self.searcher.wait(timeout)
        for res in self.searcher.poll():
            self._apply_search(res)
        self._cand_worker.wait(timeout)
        self._apply_candidates()

    def close(self) -> None:
        """Stop the slice search and candidate workers (a running search or pass finishes first)."""
        self.searcher.close()
        if self._cand_proc is not None and self._cand_worker.busy:
            # a pass in flight at close (a serve's Ctrl-C): its result would be dropped anyway, and waiting for it
            # can last until the child's answer timeout (60 s) while the interpreter waits for this worker thread
            self._cand_proc.kill()
        self._cand_worker.close(timeout=30.0)
        if self._cand_proc is not None:
            self._cand_proc.close()


def make_ooi_stage(config: Config, thermal: Any = None) -> Optional[OOIStage]:
    """The stage the engine builds by default (None when ooi.stage is off)."""
    return OOIStage(config, thermal=thermal) if config.ooi.stage else None
