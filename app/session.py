"""A session: one source played through one engine, with no UI. Every consumer runs on one: the workbench
(`serve`), `process`, `eval ... --live` and `bench-serve`, and later the robot bridge.

The session opens the source and fits the engine's depth range to its sensor, builds the engine, reads frames
ahead and tracks the head on the read-ahead worker (Engine.track_ahead), plays finite sources on the playback
clock (catching up after a slow frame), seeks with replay, steps and loops, reopens a live camera that stops,
applies parameter changes between frames (the engine says what they rebuild), logs what happened (EventLog)
and keeps the latest result as a typed value. Consumers hear of frames and notices through SessionListener.

Two ways to drive it: start() runs the engine on its own thread, paced by the playback clock (serve, eval
--live); play() steps every frame in order on the caller's thread, as fast as the engine goes (process).
"""

from __future__ import annotations

import dataclasses
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Optional, Union

from hpt4m.engine import Engine
from hpt4m.errors import HPT4MError, SourceError
from hpt4m.ooi.events import Alert, instance_name
from hpt4m.resources import SCENES_DIR, STATIC_DIR
from hpt4m.sources import READ_AHEAD, FrameSource, open_source
from hpt4m.sources.depth_range import sensor_depth_max
from hpt4m.types import Frame, FrameResult
from hpt4m_app.state.events import EventLog, event_line, never_attended_lines
from hpt4m_app.state.files import model_choices, source_choices, timestamped_name, working_path as _resolve
from hpt4m_app.state.pacing import RateMeter
from hpt4m_app.state.params import LiveParams
from hpt4m_app.settings import as_app_config
from hpt4m_app.state.playback import Playback


@dataclass(frozen=True)
class OpenAlert:
    """The subject-left alert, open until someone who controls the trial acknowledges it, whatever playback does
    (a loop, a seek, another source): what it said, and where the objects left undiscovered were then."""

    text: str
    flagged: tuple[tuple[str, tuple[float, float, float]], ...]  # ("green_bottle #3", map world position (m))
    # several people: "Alex never attended: green_bottle #3", one line per participant who missed something
    missed: tuple[str, ...] = ()


@dataclass(frozen=True)
class Latest:
    """The newest frame the engine stepped and what it made of it; seq counts the frames published."""

    seq: int
    frame: Frame
    result: FrameResult


class SessionListener:
    """What a consumer hears from a session. Every method is optional (these do nothing). They are called on the
    engine thread (or play()'s caller): keep them short, they pace the engine like the rest."""

    def opened(self, session: "Session") -> None:
        """A source and its engine were opened (before the first frame)."""

    def stepped(self, frame: Frame, result: FrameResult) -> None:
        """The engine stepped `frame` (every frame, replayed ones too)."""

    def alert(self, text: str) -> None:
        """The subject left with objects undiscovered (session.alert holds it): it stays until acknowledged."""

    def alert_cleared(self) -> None:
        """The alert was acknowledged."""

    def discovered(self, text: str) -> None:
        """An object instance was discovered."""

    def notice(self, title: str, body: str, color: str, seconds: Optional[float]) -> None:
        """Something the operator should see: the camera lost or back (seconds None: until closed)."""

    def replay(self, start: int, target: int, at: Optional[int]) -> None:
        """A seek's replay from frame `start` to `target`: at = the frame reached, None when it is over."""

    def skipped(self, index: int, reason: str) -> None:
        """Frame `index` could not be read and was skipped."""


class Session:
    """One source through one engine. `open()` (or `start()`, which also starts the engine thread), then read
    `latest`; `stop()` finishes a recording, closes the source and the engine. Thread-safe for its callers:
    changes are queued for the engine thread and applied between frames."""

    def __init__(self, config: Any, source: Union[str, FrameSource, None] = None, *, loop: bool = True,
                 source_options: Optional[dict] = None) -> None:
        self.live = LiveParams(as_app_config(config))  # the engine's Config will do: the server settings default
        self.loop = loop  # False: pause at the source's end and set `finished`
        self.source_options = dict(source_options or {})
        self.listeners: list[SessionListener] = []
        self.events = EventLog()
        self.source: Optional[FrameSource] = None
        self.source_uri = ""
        self.engine: Optional[Engine] = None
        self.playback: Optional[Playback] = None
        self.applied: dict[str, Any] = {}  # engine parameters applied by the engine thread (last value each)
        self.replaying = False
        self.frames_processed = 0
        self.engine_fps = 0.0
        self.recording_dir: Optional[Path] = None
        self.finished = threading.Event()  # a finite source played to its end with loop off
        self.error: Optional[str] = None  # the engine thread's last error
        self.alert: Optional[OpenAlert] = None  # the subject-left alert, until acknowledged
        self._last_alert: Optional[Alert] = None  # the engine's latest alert event (the replay's is raised after it)
        self.disconnected: Optional[str] = None  # why the live source stopped, while it is away
        self.stalled: Optional[str] = None  # the status line while the source gives no frame (source.stall_after)
        self._frame_at = time.monotonic()  # when the source last gave a frame (or opened)
        self._depth_noted = -1  # the events run in which invalid depth was last said
        self._source_arg = source if source is not None else self.live.config().server.source
        self._rate = RateMeter()
        self._lock = threading.Lock()  # guards _latest, _requests, the recorder and source swaps
        self._latest: Optional[Latest] = None
        self._requests: list[tuple[str, Any]] = []  # for the engine thread: ("reset", None), ("source", uri)
        self._recorder: Any = None
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._skips_shown: set[int] = set()
        self._tracker_switched = False  # _fit_tracker chose the face tracker for a bare-headed simulated subject
        self._retry_at = 0.0  # monotonic time of the next reopen attempt
        self._lost_at = 0.0
        self._clock: Optional[tuple[float, int]] = None  # (timestamp, index) a reopened device continues from
        self._shift: Optional[tuple[float, int]] = None  # what its frames get added to do so

    # ------------------------------------------------------------ life cycle

    def open(self) -> "Session":
        """Open the source given at construction and its engine (once; start() calls it)."""
        if self.source is None:
            self._open(self._source_arg)
        return self

    def start(self) -> "Session":
        """Open, then run the engine on its own thread, paced by the playback clock."""
        self.open()
        self._thread = threading.Thread(target=self._run, name="hpt4m-engine", daemon=True)
        self._thread.start()
        return self

    @property
    def thread(self) -> Optional[threading.Thread]:
        """The engine thread (None before start() and for play())."""
        return self._thread

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def wait(self, seconds: float) -> bool:
        """Sleep up to `seconds`, waking when the session stops (True then)."""
        return self._stop.wait(seconds)

    def stop(self) -> None:
        """Stop the engine thread, finish a recording, close the source and the engine. Safe to call twice."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self.recording_dir is not None:
            try:
                self.stop_recording()
            except HPT4MError:
                pass
        if self.source is not None:
            self.source.close()
            self.source = None
        if self.engine is not None:
            self.engine.close()  # its OOI threads and tracker process, before the interpreter exits

    def __enter__(self) -> "Session":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _open(self, source: Union[str, FrameSource]) -> None:
        """Open a source and a fresh engine for it (engine thread, or before it starts)."""
        src = source if isinstance(source, FrameSource) else open_source(
            str(source), limits=self.live.config().source, **self.source_options)  # limits: the readers' size caps
        self._skips_shown = set()
        self._frame_at = time.monotonic()
        src.on_skip = self._frame_skipped
        src.read_ahead = READ_AHEAD  # decoding a file, or waiting on a device, overlaps the engine's work
        for index, reason in src.skipped:  # dropped while it opened (a truncated .oni's lost tail)
            self._frame_skipped(index, reason)
        old = self.source
        self.disconnected, self._clock, self._shift = None, None, None
        self.source = src
        self.source_uri = src.uri if isinstance(source, FrameSource) else str(source)
        if self.engine is not None:
            self.engine.close()  # the old engine's OOI threads
        depth_max = sensor_depth_max(src)
        before = self.live.get("camera.depth_max")
        if depth_max is not None and depth_max > before:
            # the engine keeps what the camera returns (hpt4m.sources.depth_range)
            self.live.set("camera.depth_max", depth_max)
            self.live.take_pending()  # the engine below is built with it
            self.events.add(0.0, "info", f"depth range raised to {depth_max:g} m, the sensor's range "
                            f"(camera.depth_max was {before:g} m)")
        self._fit_tracker(src)
        cfg = self.live.config()
        self.engine = Engine(cfg, tracker_process=cfg.server.tracker_process)
        src.prepare = self.engine.track_ahead  # the head is tracked on the read-ahead worker, beside the map's work
        self.playback = Playback(frame_count=None if src.is_live else src.frame_count, fps=src.fps or 30.0,
                                 seekable=src.seekable, loop=self.loop)
        self.finished.clear()
        self.applied.clear()
        with self._lock:
            self._latest = None
        for listener in self.listeners:
            listener.opened(self)
        if old is not None and old is not src:
            old.close()

    def _fit_tracker(self, src: FrameSource) -> None:
        """A simulated subject with a bare head tracked by the helmet tracker would give no pose at all: the face
        tracker follows it instead (said in the events), so that every scene of the source picker plays; the next
        helmet scene gets the helmet tracker back."""
        head = getattr(getattr(getattr(src, "scene", None), "subject", None), "head", None)
        kind = self.live.get("tracker.kind")
        if head == "face" and kind == "helmet" and self.live.get("thermal.pose") == "tracked":
            self.live.set("tracker.kind", "face")
            self._tracker_switched = True
            self.events.add(0.0, "info", "tracker face: the scene's subject wears no helmet")
        elif head == "helmet" and kind == "face" and self._tracker_switched:
            self.live.set("tracker.kind", "helmet")
            self._tracker_switched = False
            self.events.add(0.0, "info", "tracker helmet: the scene's subject wears the helmet")
        else:
            return
        self.live.take_pending()  # the engine about to be built has it

    def first_frame(self) -> Optional[Frame]:
        """The source's first frame, read and the source put back at its start (None: not seekable or no frame),
        e.g. to aim a view before playing. The engine forgets what the read-ahead tracked meanwhile."""
        src = self.source
        if src is None or not src.seekable:
            return None
        try:
            frame = src.read()
            src.seek(0)
        except HPT4MError:
            return None
        self.engine.reset()
        return frame

    # ------------------------------------------------------------ what consumers read

    @property
    def latest(self) -> Optional[Latest]:
        return self._latest

    def now(self) -> float:
        """The source time of the latest frame (0 before any), for event lines."""
        latest = self._latest
        return float(latest.frame.timestamp) if latest is not None else 0.0

    def next_index(self) -> int:
        """The index of the frame after the one last stepped (0 before any)."""
        latest = self._latest
        return latest.frame.index + 1 if latest is not None else 0

    # ------------------------------------------------------------ changes (any thread)

    def set_param(self, path: str, value: Any, *, who: Optional[str] = None, label: str = "") -> Optional[str]:
        """Validate and store a parameter; the engine thread applies engine ones before its next frame. Returns
        the error when rejected (shown next to its control), else None; a change `who` made is logged."""
        try:
            changed = self.live.set(path, value)
        except HPT4MError as e:
            if who is not None:  # a client's refused value is logged too: it may be one the UI never offered
                self.refused(who, f"{label or path} = {value!r}", str(e))
            return str(e)
        if changed and who is not None:
            self.events.add(self.now(), "system", f"{who}: {label or path} = {self.live.get(path)}")
        return None

    def source_choices(self) -> list[str]:
        """What may be opened by name (the configured scenes and recordings), the current source first."""
        cfg = self.live.config()
        choices = source_choices(cfg.server.scenes, SCENES_DIR, _resolve(cfg.server.recordings_dir))
        return choices if self.source_uri in choices else [self.source_uri] + choices

    def refused(self, who: str, what: str, why: str) -> None:
        """Log a change a client asked for and did not get (a viewer's, or a value out of range or never offered)."""
        self.events.add(self.now(), "system", f"{who}: {what} refused: {why}")

    def _not_offered(self, who: Optional[str], what: str, message: str) -> HPT4MError:
        """The error for a choice that was not offered, logged as refused when a client (`who`) asked for it."""
        if who is not None:
            self.refused(who, what, message)
        return HPT4MError(message)

    def switch_source(self, uri: str, *, who: Optional[str] = None) -> None:
        """Open another source (one of source_choices()) on the engine thread; anything else is refused (a browser
        may send any string, whatever the dropdown lists)."""
        if not isinstance(uri, str) or uri not in self.source_choices():
            raise self._not_offered(who, "source", f"{uri!r}: not one of the configured scenes or recordings")
        with self._lock:
            self._requests.append(("source", uri))
        if who is not None:
            self.events.add(self.now(), "system", f"{who}: source = {uri}")

    def model_choices(self) -> list[str]:
        """ONNX classifiers on disk now (static/models, server.models_dir, server.output_dir), the current first."""
        from hpt4m.ooi.classify import resolve_model_path

        s = self.live.config().server
        choices = model_choices(STATIC_DIR / "models", _resolve(s.models_dir), _resolve(s.output_dir))
        current = str(resolve_model_path(self.live.get("ooi.model")).resolve())
        return choices if current in choices else [current] + choices

    def use_model(self, path: str, *, who: Optional[str] = None) -> str:
        """Classify with the ONNX model `path` (one of model_choices()); the engine swaps its classifier. Any other
        path is refused: a model is code-like input (it is loaded and run), so only the listed folders' files."""
        if not isinstance(path, str) or path not in self.model_choices():
            raise self._not_offered(who, "model",
                                    f"{path!r}: not one of the models in static/models, the models or output folder")
        self.live.set("ooi.model", path)
        self.live.set("ooi.classifier", "onnx")
        self.events.add(self.now(), "info", f"classifier: {Path(path).name}")
        return path

    def seek(self, index: int, *, who: Optional[str] = None) -> None:
        """Seek playback; the engine thread replays the map up to the frame."""
        if who is not None:
            self.events.add(self.now(), "system", f"{who}: seek to frame {index}")
        self.playback.seek(index)

    def acknowledge_alert(self, *, who: Optional[str] = None) -> None:
        """The operator has seen the alert: it closes on every page (logged with who acknowledged it)."""
        if self.alert is None:
            return
        self.alert = None
        self.events.add(self.now(), "system", f"{who or 'python'} acknowledged the alert")
        for listener in self.listeners:
            listener.alert_cleared()

    def raise_alert(self, text: str, flagged: tuple = (), missed: tuple = ()) -> None:
        """Open the subject-left alert (the engine's alert event does; flagged: (label, world position) of each
        object left undiscovered; missed: per participant, what they never attended, as lines); it replaces an
        open one, and stays until acknowledged."""
        self.alert = OpenAlert(text, tuple(flagged), tuple(missed))
        for listener in self.listeners:
            listener.alert(text)

    def engine_alert(self, event: Alert, result: FrameResult, *, notify: bool = True) -> None:
        """The engine's subject-left alert `event` on `result`: its line in the events log (the people named by the
        roster) and, unless replaying (notify False: raised once the replay is over), the alert on every page."""
        t, kind, text = event_line(event, self.live.config().people)
        self.events.add(t, kind, text)
        self._last_alert = event
        if notify:  # the modal lists each participant's misses under its line: the line without them
            self._raise_alert(f"{event_line(dataclasses.replace(event, never_attended=()))[2]} (source time {t:.1f} s)",
                              result, event)

    def _raise_alert(self, text: str, result: FrameResult, event: Optional[Alert] = None) -> None:
        """The alert of `event` (the engine's; None: the run's latest one, after a seek's replay) on `result`."""
        event = event if event is not None else self._last_alert
        missed = () if event is None else tuple(never_attended_lines(event, self.live.config().people))
        self.raise_alert(text, tuple((instance_name(i.cls, i.number or i.id), tuple(float(x) for x in i.position_world))
                                     for i in (result.ooi.instances if result.ooi is not None else [])
                                     if i.state == "undiscovered"), missed)

    def reset_map(self) -> str:
        with self._lock:
            self._requests.append(("reset", None))
        self.events.add(self.now(), "system", "map reset")
        return ""

    def start_recording(self) -> Path:
        from hpt4m.sources.recording import RecordingWriter

        cfg = self.live.config()
        out = _resolve(cfg.server.recordings_dir) / timestamped_name("rec")
        writer = RecordingWriter(out, self.source.intrinsics, config=cfg, fps=self.source.fps, source=self.source_uri,
                                 registered=self.source.registered)
        with self._lock:
            self._recorder, self.recording_dir = writer, out
        self.events.add(self.now(), "system", f"recording to {out.name}")
        return out

    def stop_recording(self) -> Path:
        with self._lock:
            writer, out = self._recorder, self.recording_dir
            self._recorder, self.recording_dir = None, None
        if writer is None:
            raise HPT4MError("not recording")
        writer.close()
        self.events.add(self.now(), "system", f"recording saved: {out.name}")
        return out

    # ------------------------------------------------------------ driving it

    def play(self, frames: Optional[int] = None) -> Iterator[Latest]:
        """Step every frame in order on the caller's thread, as fast as the engine goes (no clock, no loop), and
        yield each result; `frames` stops after that many."""
        self.open()
        n = 0
        while frames is None or n < frames:
            self._apply_changes()
            frame = self.source.read()
            if frame is None:
                break
            yield self._publish(frame, self._step(frame))
            n += 1
        self.finished.set()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.tick()
            except HPT4MError as e:
                self.error = str(e)
                self.events.add(self.now(), "error", str(e))
                self._stop.wait(0.5)
            except Exception:  # keep serving; the trace goes to the log and the events panel
                self.error = traceback.format_exc()
                print(self.error)
                self.events.add(self.now(), "error", "engine error (see the terminal)")
                self._stop.wait(0.5)

    def tick(self) -> None:
        """One turn of the engine thread: requests and parameter changes, a reconnect attempt or a seek, then the
        next frame when the playback clock says it is due."""
        with self._lock:
            requests, self._requests = self._requests, []
        for kind, arg in requests:
            if kind == "source":
                self._open(arg)
                self._new_run(f"source {arg}", 0.0)
            elif kind == "reset":
                self.engine.reset_map()
        self._apply_changes()
        if self.disconnected is not None:
            self._try_reconnect()
            return
        pb, src = self.playback, self.source
        seek = pb.take_seek()
        if seek is not None:
            self._replay_to(seek)
            self._frame_at = time.monotonic()
        wait = pb.due()
        if wait > 0:
            self._stop.wait(min(wait, 0.02))
            return
        if not self._frame_ready(src):
            return
        frame = self._read_frame(src)
        if frame is None:
            if src.is_live:
                return
            if pb.at_end():
                src.seek(0)
                self.engine.reset()
                self._new_run("looped to the start", 0.0)
            else:
                self.finished.set()
            return
        pb.consumed()
        if self.events.run == 0:
            self._new_run(f"source {self.source_uri}", frame.timestamp)
        self._publish(frame, self._step(frame))

    def _apply_changes(self) -> None:
        """Parameter changes since the last frame, validated once (LiveParams.set), applied by the engine, which
        says what they rebuilt; the frames read ahead are tracked again after a tracker change."""
        changes = {p: v for p, v in self.live.take_pending().items() if not p.startswith("server.")}
        if not changes:
            return
        effects = self.engine.apply_params(changes)
        for note in effects.notes:
            self.events.add(self.now(), "system", note)
        if effects.retrack:
            self._track_again()
        self.applied.update(changes)

    def _step(self, frame: Frame, *, notify: bool = True) -> FrameResult:
        """One engine step; its OOI events go to the log (every frame's) and, unless replaying, to the listeners."""
        result = self.engine.step(frame)
        for listener in self.listeners:
            listener.stepped(frame, result)
        if notify:
            self._input_notes(frame, result)
        if result.ooi is not None:
            people = self.live.config().people if result.ooi.events else None
            for e in result.ooi.events:
                if isinstance(e, Alert):
                    self.engine_alert(e, result, notify=notify)
                    continue
                t, kind, text = event_line(e, people)
                self.events.add(t, kind, text)
                if notify and kind == "discovery":
                    for listener in self.listeners:
                        listener.discovered(text)
        return result

    def _publish(self, frame: Frame, result: FrameResult, *, record: bool = True) -> Latest:
        """Make one frame's result the latest (and record the frame, unless it is a replayed one)."""
        with self._lock:
            if record and self._recorder is not None:
                self._recorder.write(frame)
            seq = self._latest.seq + 1 if self._latest is not None else 1
            self._latest = latest = Latest(seq, frame, result)
        self.frames_processed += 1
        self._rate.tick()
        self.engine_fps = self._rate.rate()
        return latest

    def _new_run(self, why: str, t: float) -> None:
        self.events.new_run(why, t)  # an open alert stays open: it is closed by acknowledging it
        self._last_alert = None  # the engine's map starts over with the run

    def _track_again(self) -> None:
        """New tracker settings: the frames read ahead were tracked with the old ones (Engine.track_ahead). Read
        them again from the next frame, and track them from no history, as a tracker built afresh would."""
        src, nxt = self.source, self.next_index()
        if src.seekable and (src.frame_count is None or nxt < src.frame_count):
            src.seek(nxt)  # first: it stops the read-ahead, which would track one more frame with the old settings
        self.engine.reset_tracker()

    def _replay_to(self, target: int) -> None:
        """A seek: rebuild the map and the OOI state up to `target` by replaying the frames before it as fast as
        the engine goes (forward from the current frame when ahead of it, else from frame 0); then playback goes
        on from `target`. A newer seek or a stop ends the replay early."""
        src, pb = self.source, self.playback
        here = self.next_index()
        start = here if 0 < here <= target else 0
        if start == 0:
            src.seek(0)  # first: it stops the read-ahead, which tracks frames of the old time
            self.engine.reset()  # the tracker's filter and the map belong to the old time
            self._new_run(f"seek to frame {target} (replayed from frame 0)", target / (src.fps or 30.0))
        # forward, the source is already at `start`; a seek would drop the frames read ahead, which the tracker
        # has already seen, and give them to it a second time
        for listener in self.listeners:
            listener.replay(start, target, start)
        self.replaying, last_note = True, time.monotonic()
        frame, result = None, None
        try:
            for i in range(start, target):
                if self._stop.is_set() or pb.has_seek():
                    break
                frame = src.read()
                if frame is None:
                    break
                result = self._step(frame, notify=False)
                if time.monotonic() - last_note > 0.25:
                    last_note = time.monotonic()
                    self._publish(frame, result, record=False)
                    for listener in self.listeners:
                        listener.replay(start, target, i + 1)
        finally:
            self.replaying = False
            for listener in self.listeners:
                listener.replay(start, target, None)
        if frame is not None:
            self._publish(frame, result, record=False)
        if result is not None and result.ooi is not None and result.ooi.alert:
            alerts = [e for e in self.events.newest_first() if e.kind == "alert" and e.run == self.events.run]
            self._raise_alert(f"{alerts[0].text} (source time {alerts[0].t:.1f} s)" if alerts
                              else "the subject left with objects undiscovered", result)
        self.events.add(target / (src.fps or 30.0), "system", f"seek to frame {target}: map rebuilt from frame {start}")

    # ------------------------------------------------------------ faults

    def _frame_skipped(self, index: int, reason: str) -> None:
        if index in self._skips_shown:  # a looping file skips the same frame every lap: say it once
            return
        self._skips_shown.add(index)
        fps = (self.source.fps if self.source is not None else 0.0) or 30.0
        self.events.add(index / fps, "alert", f"frame {index} skipped: {reason}")
        for listener in self.listeners:
            listener.skipped(index, reason)

    def _notice(self, title: str, body: str, color: str, seconds: Optional[float] = None) -> None:
        for listener in self.listeners:
            listener.notice(title, body, color, seconds)

    def _read_frame(self, src: FrameSource) -> Optional[Frame]:
        """src.read(); a live source that fails starts the reconnection (None meanwhile). A reopened device's
        frames continue the old clock and numbering, so the tracker's filter and the map see one stream."""
        try:
            frame = src.read()
        except SourceError as e:
            if not src.is_live:
                raise
            self._source_lost(str(e))
            return None
        if frame is not None and self._clock is not None:
            if self._shift is None:  # the first frame after a reopen fixes the shift
                self._shift = (self._clock[0] - frame.timestamp, self._clock[1] - frame.index)
            frame.timestamp, frame.index = frame.timestamp + self._shift[0], frame.index + self._shift[1]
        return frame

    def _input_notes(self, frame: Frame, result: FrameResult) -> None:
        """What the engine said of the frame's input (FrameResult.notes) in the events log: a timestamp that went back
        or jumped each time, invalid depth once per run (a 32FC1 bag has it on every frame; each frame counts it)."""
        for note in result.notes:
            if "depth pixels were" in note:
                if self._depth_noted == self.events.run:
                    continue
                self._depth_noted = self.events.run
                note += " (said once; every frame's report counts its own)"
            self.events.add(float(frame.timestamp), "info", f"frame {frame.index}: {note}")

    def _frame_ready(self, src: FrameSource) -> bool:
        """Whether the source has its next frame ready (waiting up to 0.1 s). One that has given none for
        source.stall_after seconds is reported once (`stalled`, an alert event, a notice), and its return too."""
        now = time.monotonic()
        if src.wait_frame(0.1):
            if self.stalled is not None:
                took = time.monotonic() - self._frame_at
                self.stalled = None
                self.events.add(self.now(), "info", f"source resumed after {took:.1f} s without a frame")
                self._notice("Source resumed", f"{self.source_uri}: frames again after {took:.1f} s.", "green", 10.0)
            self._frame_at = time.monotonic()
            return True
        gap, limit = now - self._frame_at, self.live.config().source.stall_after
        if self.stalled is None and gap >= limit:
            self.stalled = f"source stalled: no frame from {self.source_uri} for {gap:.1f} s; waiting for it"
            self.events.add(self.now(), "alert", self.stalled)
            self._notice("Source stalled", f"{self.source_uri} has given no frame for {gap:.1f} s. The map and OOIs "
                         "are kept; playback resumes when frames return.", "orange")
        return False

    def _source_lost(self, reason: str) -> None:
        """A live source failed: keep the engine (map, OOIs) and reopen the device every reconnect_interval."""
        self.disconnected = reason
        self._lost_at = time.monotonic()
        self._retry_at = self._lost_at + self.live.config().server.reconnect_interval
        latest = self._latest
        if latest is not None:
            self._clock = (float(latest.frame.timestamp) + 1.0 / (self.source.fps or 30.0), int(latest.frame.index) + 1)
            self._shift = None
        self.source.close()  # a device may allow one handle at a time
        self.events.add(self.now(), "alert", f"camera disconnected: {reason}; map and OOIs kept, reconnecting")
        self._notice("Camera disconnected", f"{reason}. The map and OOIs are kept; the stream resumes when the "
                     "camera is back.", "red")

    def _try_reconnect(self) -> None:
        now = time.monotonic()
        if now < self._retry_at:
            self._stop.wait(min(self._retry_at - now, 0.05))
            return
        self._retry_at = now + self.live.config().server.reconnect_interval
        try:
            src = self.source.reopen()
        except HPT4MError as e:
            self.disconnected = str(e)  # still away: say the latest reason
            return
        with self._lock:
            self.source = src
        self.disconnected = None
        took = time.monotonic() - self._lost_at
        self.events.add(self.now(), "info", f"camera back after {took:.1f} s: stream resumed")
        self._notice("Camera back", f"{self.source_uri}: the stream resumed after {took:.1f} s.", "green", 10.0)
