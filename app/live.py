"""Play a source once through a session, exactly as `hpt4m serve` plays it, and collect what the engine made of
every frame: `eval search --live` and `eval clustered --live` judge the live pipeline with this.

The session runs as under the workbench (its engine thread, read-ahead and track-ahead, the async OOI stage, the
playback clock at the source's rate); no web server starts, and looping is off, so the run ends at the source's end.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Optional

from hpt4m.errors import HPT4MError
from hpt4m_app.session import Session, SessionListener


@dataclass
class LiveRun:
    """What a live run leaves: the OOI stage (its map holds the outcome), the frames, the engine's rate."""

    stage: Any
    frames: int = 0
    seconds: float = 0.0  # wall time of the playing
    source_seconds: float = 0.0  # source time played
    searches_dropped: int = 0  # requests the searcher replaced before they started
    lag_waits: Optional[dict] = None  # times the engine waited for async work that fell behind (OOIStage.lag_waits)

    @property
    def engine_fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def summary(self) -> dict:
        """The run's own figures, for the evaluations' JSON."""
        return {"mode": "live", "wall_seconds": round(self.seconds, 1), "source_seconds": round(self.source_seconds, 2),
                "engine_fps": round(self.engine_fps, 2), "searches_dropped": self.searches_dropped,
                "lag_waits": self.lag_waits}


class _Collect(SessionListener):
    """Counts the frames played (stopping after `frames`) and hands each to `observe`; calls `opened`."""

    def __init__(self, session: Session, run: "LiveRun", frames: Optional[int], observe, opened, search_log) -> None:
        self.session = session  # paused after `frames` frames
        self.run, self.frames, self.observe, self.on_open, self.search_log = run, frames, observe, opened, search_log
        self.enough = frames is not None and frames <= 0
        self.first_t: Optional[float] = None

    def opened(self, session: Session) -> None:
        if self.search_log is not None and session.engine.ooi is not None:  # on the new stage, before its first frame
            session.engine.ooi.search_log = self.search_log
        if self.on_open is not None:
            self.on_open(session)

    def stepped(self, frame, result) -> None:
        if self.enough:
            return
        self.run.frames += 1
        self.first_t = float(frame.timestamp) if self.first_t is None else self.first_t
        self.run.source_seconds = float(frame.timestamp) - self.first_t
        if self.observe is not None:
            self.observe(frame, result)
        if self.frames is not None and self.run.frames >= self.frames:
            self.enough = True
            self.session.playback.pause()  # the engine thread asks the playback before its next frame: none follows


def run_live(source: Any, config: Any, *, frames: Optional[int] = None,
             observe: Optional[Callable[[Any, Any], None]] = None, timeout: Optional[float] = None,
             search_log: Optional[list] = None, opened: Optional[Callable[[Session], None]] = None) -> LiveRun:
    """Play `source` (a URI or an open FrameSource) once through a Session on its engine thread; observe(frame,
    result) sees every frame there; search_log (a list) collects every slice search the stage applies;
    opened(session) is called when its engine is built, before the first frame. Stops after `frames` frames when
    given; raises HPT4MError after `timeout` s."""
    session = Session(config, source, loop=False)
    run = LiveRun(stage=None)
    collect = _Collect(session, run, frames, observe, opened, search_log)
    session.listeners.append(collect)
    t0 = time.perf_counter()
    session.start()
    try:
        end = None if timeout is None else t0 + timeout
        while not (session.finished.is_set() or collect.enough):
            if session.error is not None:
                raise HPT4MError(f"the live engine failed: {session.error.strip().splitlines()[-1]}")
            if end is not None and time.perf_counter() > end:
                raise HPT4MError(f"the live run did not finish in {timeout:g} s ({run.frames} frames played)")
            time.sleep(0.05)
        run.seconds = time.perf_counter() - t0
        stage = session.engine.ooi
        if stage is None:
            raise HPT4MError("the live engine has no OOI stage (ooi.stage is off)")
        session.playback.pause()
        time.sleep(0.1)  # the engine thread finishes the frame it is on
        stage.finish()  # the last search and candidate pass, as the evaluation's synchronous run has them
        run.stage = stage
        run.searches_dropped = stage.searcher.dropped
        run.lag_waits = dict(stage.lag_waits)
    finally:
        session.stop()
    return run


def live_search(source: Any, config: Any, *, frames: Optional[int] = None, step: int = 1,
                timeout: Optional[float] = None) -> Any:
    """hpt4m.evaluation.search.run_search's SearchRun, from a live run: the truth of every frame the session
    played, and its OOI stage. `step` other than 1 is refused: the live pipeline plays every frame."""
    import copy

    from hpt4m.evaluation.search import SearchRun, collect_truth

    if step != 1:
        raise HPT4MError("--live plays every frame as serve does; leave out --step")
    out = SearchRun(stage=None)

    def observe(frame, res) -> None:
        collect_truth(out, frame, res)

    live = run_live(source, copy.deepcopy(config), frames=frames, timeout=timeout, observe=observe,
                    search_log=out.searches)
    out.stage, out.frames, out.seconds, out.live = live.stage, live.frames, live.seconds, live.summary()
    return out


def live_clustered(source: Any, config: Any, *, frames: Optional[int] = None, min_dwell: float = 2.0,
                   settle: float = 1.5, timeout: Optional[float] = None) -> tuple[list, LiveRun]:
    """hpt4m.evaluation.clustered's episodes from a live run (live_episodes: the stage's own searches and current
    instance), and the run."""
    import copy

    from hpt4m.evaluation.clustered import LiveFrame, live_episodes

    frames_seen: list[LiveFrame] = []
    cls_of: dict[str, str] = {}
    searches: list = []
    stages: list = []

    def observe(frame, res) -> None:
        tr = frame.truth
        if tr is None:
            return
        for o in tr.objects:
            cls_of[o.name] = o.cls
        stage = stages[-1] if stages else None  # every class's instances, as run_clustered reads them
        cur = next((i.cls for i in stage.map.instances_all if i.is_current), None) if stage is not None else None
        frames_seen.append(LiveFrame(float(frame.timestamp), tr.looking_at, cur))

    run = run_live(source, copy.deepcopy(config), frames=frames, timeout=timeout, observe=observe, search_log=searches,
                   opened=lambda session: stages.append(session.engine.ooi))
    return live_episodes(frames_seen, cls_of, searches, min_dwell=min_dwell, settle=settle), run
