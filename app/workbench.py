"""The live workbench: owns the viser server, the engine thread and the UI thread.

The engine thread reads the source at its own rate (or the playback speed), steps the engine and keeps only
the latest result; it never waits for the browser. The UI thread takes that latest result and paces browser
updates (server.max_update_hz). GUI callbacks (viser's thread pool) only change parameters through
LiveParams, or call the actions below.
"""

from __future__ import annotations

import socket
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np

from hpt4m_app.state.colouring import blend_colors, draw_overlays
from hpt4m_app.state.decimation import cloud_points
from hpt4m_app.state.events import EventLog, event_line
from hpt4m_app.state.files import model_choices, safe_class_name, source_choices, timestamped_name
from hpt4m_app.state.history import YawHistory, head_yaw_deg
from hpt4m_app.state.pacing import Pacer, RateMeter
from hpt4m_app.state.params import LiveParams
from hpt4m_app.state.roles import Roles
from hpt4m_app.state.playback import Playback
from hpt4m_app.state.views import DEFAULT_T_WORLD_CAMERA, View, default_viewpoint, view_from_result
from hpt4m.config import SCENES_DIR, STATIC_DIR, save_config
from hpt4m.errors import HPT4MError, SourceError
from hpt4m.export.images import write_png
from hpt4m.export.ply import write_ply
from hpt4m.sources import READ_AHEAD, FrameSource, open_source
from hpt4m.sources.depth_range import sensor_depth_max

NO_LOGIN_WARNING = (
    "WARNING: the workbench is shared on the network at {url} and has no login: anyone who can reach this "
    "port can watch the camera and change the engine."
)


def check_port_free(host: str, port: int) -> None:
    """Raise HPT4MError if something already listens on host:port (viser would silently take the next port)."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as e:
            raise HPT4MError(
                f"port {port} on {host} is already in use ({e.strerror}); stop the other program or pass --port N"
            ) from None


def over_background(render: np.ndarray, background: tuple[int, int, int] = (255, 255, 255)) -> np.ndarray:
    """(H, W, 3) RGB of a render: an RGBA one (viser's PNG render is transparent where nothing was drawn)
    composited over the viewer's background instead of losing its alpha (which left that background black)."""
    if render.shape[-1] != 4:
        return render[..., :3]
    a = render[..., 3:4].astype(np.float32) / 255.0
    return (render[..., :3] * a + np.asarray(background, np.float32) * (1.0 - a)).round().astype(np.uint8)


def _make_engine(config: Any) -> Any:
    """The engine, or None while hpt4m.engine does not exist yet (the workbench then shows the raw cloud)."""
    try:
        from hpt4m.engine import Engine
    except ModuleNotFoundError as e:
        if e.name != "hpt4m.engine":
            raise
        return None
    return Engine(config, tracker_process=config.server.tracker_process)


def _resolve(path: str) -> Path:
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path.cwd() / p


class Workbench:
    """One workbench: `start()`, then `url`; `stop()` finishes any recording and frees the port."""

    def __init__(self, config: Any, source: Union[str, FrameSource, None] = None, *,
                 host: Optional[str] = None, port: Optional[int] = None, verbose: bool = False,
                 loop: bool = True) -> None:
        self.live = LiveParams(config)
        cfg = self.live.config()
        self.host = host if host is not None else cfg.server.host
        self.port = port if port is not None else cfg.server.port
        self.verbose = verbose
        self.loop = loop  # False: pause at the source's end and set `finished` (eval --live plays it once)
        self.finished = threading.Event()
        # called on the engine thread with (frame, result) for every frame the engine steps, before the UI sees
        # it (eval --live collects its truth here); keep them short, they pace the engine like the rest
        self.frame_observers: list[Callable[[Any, Any], None]] = []
        self.open_observers: list[Callable[["Workbench"], None]] = []  # called after a source and its engine open
        self._source_arg = source if source is not None else cfg.server.source
        self.source: Optional[FrameSource] = None
        self.source_uri = ""
        self.engine: Any = None
        self.playback: Optional[Playback] = None
        self.applied: dict[str, Any] = {}  # engine parameters applied by the engine thread (last value each)
        self.events = EventLog()
        self.roles = Roles()
        self._alert_notes: dict[int, Any] = {}  # client id -> its open subject-left notification
        self._alert_text: Optional[str] = None  # the open alert, shown to clients that connect later
        self._role_md: dict[int, Any] = {}  # client id -> its Role folder's text
        self._gated: list[Any] = []  # GUI handles only the controlling client may use (greyed out for viewers)
        self.replaying = False
        self.yaw = YawHistory(cfg.server.yaw_window)
        self.engine_fps = 0.0
        self.update_rate = 0.0
        self.updates_sent = 0
        self.frames_processed = 0
        self.recording_dir: Optional[Path] = None
        self.message = None  # the Actions panel's markdown handle
        self._engine_rate = RateMeter()
        self._ui_rate = RateMeter()
        self._lock = threading.Lock()  # guards _latest, _requests, source/engine swaps
        self._latest: Optional[tuple[int, Any, Any]] = None  # (seq, frame, result)
        self._seq = 0
        self._requests: list[tuple[str, Any]] = []  # for the engine thread: ("reset",), ("source", uri)
        self._recorder: Any = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.server: Any = None
        self.scene: Any = None
        self.error: Optional[str] = None
        self.disconnected: Optional[str] = None  # why the live source stopped, while it is away
        self._retry_at = 0.0  # monotonic time of the next reopen attempt
        self._lost_at = 0.0
        self._clock: Optional[tuple[float, int]] = None  # (timestamp, index) a reopened device continues from
        self._shift: Optional[tuple[float, int]] = None  # what its frames get added to do so

    # ------------------------------------------------------------ life cycle

    @property
    def url(self) -> str:
        host = self.server.get_host() if self.server else self.host
        host = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"http://{host}:{self.server.get_port() if self.server else self.port}"

    def start(self) -> "Workbench":
        import viser

        from hpt4m_app.panels import actions, camera, display, engine, playback, status
        from hpt4m_app.scene import SceneView

        self._open(self._source_arg)
        check_port_free(self.host, self.port)
        self.server = viser.ViserServer(host=self.host, port=self.port, verbose=self.verbose)
        if self.port and self.server.get_port() != self.port:  # lost a race for the port after our check
            self.server.stop()
            raise HPT4MError(f"port {self.port} on {self.host} was taken while starting; pass --port N")
        self.server.gui.configure_theme(show_share_button=False, control_width="medium", dark_mode=False,
                                        titlebar_content=None)
        self.scene = SceneView(self.server)
        self.server.on_client_connect(self._greet)
        self._set_initial_camera()
        # the controls first, so Status and Events below them can never push them about
        self.playback_panel = playback.build(self)
        engine.build(self)
        self.status_panel = status.build(self)
        display.build(self)
        actions.build(self)
        self.camera_panel = camera.build(self)
        self.server.on_client_connect(self._client_connected)
        self.server.on_client_disconnect(self._client_left)
        for name, target in (("hpt4m-engine", self._engine_loop), ("hpt4m-ui", self._ui_loop)):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)
        return self

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def stop(self) -> None:
        """Stop both threads, finish a recording, close the source, free the port. Safe to call twice."""
        self._stop.set()
        for t in self._threads:
            t.join(timeout=5.0)
        self._threads.clear()
        if self.recording_dir is not None:
            try:
                self.stop_recording()
            except HPT4MError:
                pass
        if self.server is not None:
            self.server.stop()
            self.server = None
        if self.source is not None:
            self.source.close()
            self.source = None
        if self.engine is not None:
            self.engine.close()

    def __enter__(self) -> "Workbench":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _open(self, source: Union[str, FrameSource]) -> None:
        """Open a source and a fresh engine for it (engine thread, or before it starts)."""
        src = source if isinstance(source, FrameSource) else open_source(str(source))
        self._skips_shown: set[int] = set()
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
        if depth_max is not None and depth_max > self.live.get("camera.depth_max"):
            # the engine keeps what the camera returns, as the evaluations do (hpt4m.sources.depth_range)
            self.live.set("camera.depth_max", depth_max)
            self.events.add(0.0, "info", f"depth range {depth_max:g} m, the sensor's")
        self.engine = _make_engine(self.live.config())
        src.prepare = self.engine.track_ahead  # the head is tracked on the read-ahead worker, beside the map's work
        self.playback = Playback(frame_count=None if src.is_live else src.frame_count, fps=src.fps or 30.0,
                                 seekable=src.seekable, loop=self.loop)
        self.finished.clear()
        for opened in self.open_observers:
            opened(self)
        self.yaw.clear()
        if old is not None and old is not src:
            old.close()
        if self.scene is not None:
            self.scene.invalidate()

    def _set_initial_camera(self) -> None:
        T, frame = DEFAULT_T_WORLD_CAMERA, None
        try:
            if self.source is not None and self.source.seekable:
                frame = self.source.read()
                self.source.seek(0)
                if self.engine is not None:
                    self.engine.reset()  # the read-ahead tracked the first frames: they come again
        except HPT4MError:
            frame = None
        if frame is not None:
            v = view_from_result(frame, None, self.live.config())
            T = v.T_display_world @ v.T_world_camera
        eye, target = default_viewpoint(frame, T)
        self.server.initial_camera.position = tuple(eye)
        self.server.initial_camera.look_at = tuple(target)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)

    # ------------------------------------------------------------ parameters (GUI threads)

    def set_param(self, path: str, value: Any, *, client_id: Optional[int] = None, label: str = "") -> Optional[str]:
        """Validate and store a parameter; the engine thread applies engine ones before its next frame.
        Returns the error when rejected (the caller shows it next to its control), else None; a change made
        from a browser is logged naming the client."""
        try:
            changed = self.live.set(path, value)
        except HPT4MError as e:
            return str(e)
        if changed and client_id is not None:
            self.events.add(self._now(), "system", f"{Roles.name(client_id)}: {label or path} = {self.live.get(path)}")
        return None

    # ------------------------------------------------------------ clients and roles (viser threads)

    def _client_connected(self, client: Any) -> None:
        controls = self.roles.connect(client.client_id)
        self.events.add(self._now(), "system", f"{Roles.name(client.client_id)} connected"
                        + (" (controls)" if controls else " (read-only)"))
        self._grey_out(client)
        with client.gui.add_folder("Role", order=-1000.0):
            self._role_md[client.client_id] = client.gui.add_markdown(self._role_text(client.client_id))
            token = client.gui.add_text("Control token", initial_value="")
            take = client.gui.add_button("Take control")

        @take.on_click
        def _(_) -> None:
            if self.roles.claim(client.client_id, token.value):
                self.events.add(self._now(), "system", f"{Roles.name(client.client_id)} took control with the token")
                self._show_roles()
            else:
                client.add_notification("Wrong token", "The control token is printed where the workbench started.",
                                        color="red", auto_close_seconds=5.0)
        if self._alert_text is not None:
            self._alert_notes[client.client_id] = self._alert_note(client, self._alert_text)

    def _client_left(self, client: Any) -> None:
        new = self.roles.disconnect(client.client_id)
        self._role_md.pop(client.client_id, None)
        self._alert_notes.pop(client.client_id, None)
        self.events.add(self._now(), "system", f"{Roles.name(client.client_id)} left"
                        + (f"; {Roles.name(new)} controls now" if new is not None else ""))
        self._show_roles()

    def _role_text(self, client_id: int) -> str:
        if self.roles.may_control(client_id):
            return f"**You control this trial** ({Roles.name(client_id)})."
        return (f"**Read-only viewer** ({Roles.name(client_id)}): the controls are greyed out; "
                f"{Roles.name(self.roles.controller)} controls. Enter the control token to take over.")

    def _show_roles(self) -> None:
        for cid, md in list(self._role_md.items()):
            md.content = self._role_text(cid)
        for client in self._clients().values():
            self._grey_out(client)

    def gate(self, *handles: Any) -> None:
        """Controls that change the trial: greyed out on viewers' pages (their changes are refused as well)."""
        self._gated.extend(handles)

    def _grey_out(self, client: Any) -> None:
        """Grey the gated controls out on a viewer's page, or back in on the controller's.

        viser's GUI is one for every client, so a handle's own `disabled` would grey everyone's out: the prop is
        sent to this one client's connection instead. Nothing else sets `disabled` on these handles, so no
        broadcast undoes it."""
        from viser._messages import GuiUpdateMessage

        disabled = not self.roles.may_control(client.client_id)
        for handle in self._gated:
            client._websock_connection.queue_message(GuiUpdateMessage(handle._impl.uuid, {"disabled": disabled}))

    def allowed(self, event: Any, what: str) -> bool:
        """A GUI event a client made, and that client controls; a viewer's is refused with a notice (False).
        An event with no client (a value set from Python, echoed) is False too: nothing to apply."""
        if event.client is None:
            return False
        if self.roles.may_control(event.client.client_id):
            return True
        self.refuse(event.client, what)
        return False

    def refuse(self, client: Any, what: str) -> None:
        """A read-only viewer tried to change something: tell that client, and nobody else."""
        client.add_notification("Read-only viewer", f"{what}: only {Roles.name(self.roles.controller)} can change the "
                                "trial. Enter the control token under Role to take over.", color="yellow",
                                auto_close_seconds=5.0)

    # ------------------------------------------------------------ notifications (any thread)

    @staticmethod
    def _alert_note(client: Any, text: str) -> Any:
        return client.add_notification("Subject left: objects undiscovered", text + " (close to acknowledge)",
                                       color="red", with_close_button=True, auto_close_seconds=None)

    def raise_alert(self, text: str) -> None:
        """The subject-left alert: a notification on every client that stays until it is closed there."""
        self._alert_text = text
        for cid, client in self._clients().items():
            old = self._alert_notes.pop(cid, None)
            if old is not None:
                old.remove()
            self._alert_notes[cid] = self._alert_note(client, text)

    def _clear_alert(self) -> None:
        """A new run (loop, seek, source): the old alert belongs to the old run."""
        self._alert_text = None
        for note in self._alert_notes.values():
            try:
                note.remove()
            except Exception:  # a client that has gone: nothing to remove
                pass
        self._alert_notes.clear()

    def _notify(self, title: str, body: str, color: str, seconds: float) -> None:
        for client in self._clients().values():
            client.add_notification(title, body, color=color, auto_close_seconds=seconds)

    def _clients(self) -> dict[int, Any]:
        return dict(self.server.get_clients()) if self.server is not None else {}

    def set_layer(self, name: str, on: bool, *, client_id: Optional[int] = None) -> None:
        """Show or hide a 3D layer, for every client (they share one scene); a client's change is logged."""
        if self.scene.layers.get(name) != bool(on) and client_id is not None:
            self.events.add(self._now(), "system", f"{Roles.name(client_id)}: layer {name} {'on' if on else 'off'}")
        self.scene.layers[name] = bool(on)

    def source_choices(self) -> list[str]:
        cfg = self.live.config()
        choices = source_choices(cfg.server.scenes, SCENES_DIR, _resolve(cfg.server.recordings_dir))
        return choices if self.source_uri in choices else [self.source_uri] + choices

    def model_choices(self) -> list[str]:
        """ONNX classifiers on disk now (static/models, server.models_dir, server.output_dir), the current first."""
        s = self.live.config().server
        choices = model_choices(STATIC_DIR / "models", _resolve(s.models_dir), _resolve(s.output_dir))
        from hpt4m.ooi.classify import resolve_model_path

        current = str(resolve_model_path(self.live.get("ooi.model")).resolve())
        return choices if current in choices else [current] + choices

    def use_model(self, path: str) -> str:
        """Classify with the ONNX model `path` (one of model_choices()); the engine rebuilds its classifier."""
        if path not in self.model_choices():
            raise HPT4MError(f"{path}: not one of the models in static/models, the models or output folder")
        self.live.set("ooi.model", path)
        self.live.set("ooi.classifier", "onnx")
        self.events.add(self._now(), "info", f"classifier: {Path(path).name}")
        return path

    def switch_source(self, uri: str, *, client_id: Optional[int] = None) -> None:
        """Open another source from the picker; only the configured scenes and recordings are allowed."""
        if uri not in self.source_choices():
            raise HPT4MError(f"{uri}: not one of the configured scenes or recordings")
        with self._lock:
            self._requests.append(("source", uri))
        if client_id is not None:
            self.events.add(self._now(), "system", f"{Roles.name(client_id)}: source = {uri}")

    def seek(self, index: int, *, client_id: Optional[int] = None) -> None:
        """Seek playback (the engine thread replays the map up to it)."""
        if client_id is not None:
            self.events.add(self._now(), "system", f"{Roles.name(client_id)}: seek to frame {index}")
        self.playback.seek(index)

    # ------------------------------------------------------------ actions (GUI threads)

    def reset_map(self) -> str:
        with self._lock:
            self._requests.append(("reset", None))
        self.events.add(self._now(), "system", "map reset")
        return ""

    def _now(self) -> float:
        latest = self._latest
        return float(latest[1].timestamp) if latest else 0.0

    def latest_view(self) -> Optional[View]:
        latest = self._latest
        if latest is None:
            return None
        return view_from_result(latest[1], latest[2], self.live.config())

    def save_snapshot(self) -> Path:
        """output_dir/snapshot-TIME/: cloud.ply (thermal colours) and voxels.ply, both in the map's world frame, view.png (the 3D view when a browser is
        connected), color.png (the frame with overlays), params.yaml (loads back with --config)."""
        view = self.latest_view()
        if view is None:
            raise HPT4MError("no frame yet; wait for the source to deliver one")
        cfg = self.live.config()
        out = _resolve(cfg.server.output_dir) / timestamped_name("snapshot")
        out.mkdir(parents=True, exist_ok=True)
        frame = view.frame
        idx = np.flatnonzero(frame.depth.reshape(-1) > 0)
        heat = np.zeros(len(idx), np.float32) if view.pixel_heat is None else view.pixel_heat.reshape(-1)[idx]
        from hpt4m.geometry import transform_points

        points_world = transform_points(view.T_world_camera, cloud_points(frame.depth, frame.intrinsics, idx))
        write_ply(out / "cloud.ply", points_world,
                  blend_colors(frame.color.reshape(-1, 3)[idx], heat, "thermal", cold_threshold=cfg.thermal.cold_threshold),
                  heat)
        if view.map_points is not None and len(view.map_points):
            write_ply(out / "voxels.ply", view.map_points, view.map_colors, view.map_heat)
        boxes = [(i.box_px, i.state, i.label) for i in view.instances if i.box_px is not None]
        write_png(out / "color.png", draw_overlays(view.frame.color, boxes, view.discovered_text))
        clients = list(self.server.get_clients().values()) if self.server else []
        if clients:
            try:
                render = clients[0].get_render(height=720, width=1280, transport_format="png", timeout=20.0)
                write_png(out / "view.png", over_background(render))
            except Exception:  # a client that does not answer in time: the other files still count
                pass
        save_config(cfg, out / "params.yaml")
        return out

    def save_config(self) -> Path:
        cfg = self.live.config()
        out = _resolve(cfg.server.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / f"{timestamped_name('config')}.yaml"
        save_config(cfg, path)
        return path

    def capture_roi(self, class_name: str) -> Path:
        """Save the current ROI crop as training_dir/CLASS/TIME.png for train-ooi."""
        cls = safe_class_name(class_name)
        view = self.latest_view()
        roi = next((r for r in (view.rois if view else []) if r.crop is not None), None)
        if roi is None:
            raise HPT4MError("no ROI crop in the current frame; look at something until it heats up")
        import cv2

        out = _resolve(self.live.config().server.training_dir) / cls
        out.mkdir(parents=True, exist_ok=True)
        path = out / f"{timestamped_name('crop')}.png"
        cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(roi.crop), cv2.COLOR_RGB2BGR))
        return path

    def start_recording(self) -> Path:
        try:
            from hpt4m.sources.recording import RecordingWriter
        except ModuleNotFoundError as e:
            raise HPT4MError(f"recording is not available yet ({e.name} missing)") from None
        cfg = self.live.config()
        out = _resolve(cfg.server.recordings_dir) / timestamped_name("rec")
        writer = RecordingWriter(out, self.source.intrinsics, config=cfg, fps=self.source.fps, source=self.source_uri,
                                 registered=self.source.registered)
        with self._lock:
            self._recorder = writer
            self.recording_dir = out
        self.events.add(self._now(), "system", f"recording to {out.name}")
        return out

    def stop_recording(self) -> Path:
        with self._lock:
            writer, out = self._recorder, self.recording_dir
            self._recorder, self.recording_dir = None, None
        if writer is None:
            raise HPT4MError("not recording")
        writer.close()
        self.events.add(self._now(), "system", f"recording saved: {out.name}")
        return out

    # ------------------------------------------------------------ faults (engine thread)

    def _frame_skipped(self, index: int, reason: str) -> None:
        if index in self._skips_shown:  # a looping file skips the same frame every lap: say it once
            return
        self._skips_shown.add(index)
        fps = (self.source.fps if self.source is not None else 0.0) or 30.0
        self.events.add(index / fps, "alert", f"frame {index} skipped: {reason}")

    def notify(self, title: str, body: str, *, color: str = "blue", auto_close_seconds: Optional[float] = None) -> None:
        """A viser notification on every connected page (a page that connects while the camera is away gets
        its own, from _greet)."""
        for client in list(self.server.get_clients().values()) if self.server else []:
            try:
                client.add_notification(title, body, color=color, auto_close_seconds=auto_close_seconds)
            except Exception:  # a page closing meanwhile
                pass

    def _greet(self, client: Any) -> None:
        if self.disconnected is not None:
            client.add_notification("Camera disconnected", f"{self.disconnected}. The map and OOIs are kept; the "
                                    "stream resumes when the camera is back.", color="red")

    def _source_lost(self, reason: str) -> None:
        """A live source failed: keep the engine (map, OOIs) and reopen the device every reconnect_interval."""
        self.disconnected = reason
        self._lost_at = time.monotonic()
        self._retry_at = self._lost_at + self.live.config().server.reconnect_interval
        latest = self._latest
        if latest is not None:
            self._clock = (float(latest[1].timestamp) + 1.0 / (self.source.fps or 30.0), int(latest[1].index) + 1)
            self._shift = None
        self.source.close()  # a device may allow one handle at a time
        self.events.add(self._now(), "alert", f"camera disconnected: {reason}; map and OOIs kept, reconnecting")
        self.notify("Camera disconnected", f"{reason}. The map and OOIs are kept; the stream resumes when the "
                    "camera is back.", color="red")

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
        self.events.add(self._now(), "info", f"camera back after {took:.1f} s: stream resumed")
        self.notify("Camera back", f"{self.source_uri}: the stream resumed after {took:.1f} s.", color="green",
                    auto_close_seconds=10.0)

    def _read_frame(self, src: FrameSource) -> Any:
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

    # ------------------------------------------------------------ engine thread

    def _engine_loop(self) -> None:
        while not self._stop.is_set():
            try:
                self._engine_tick()
            except HPT4MError as e:
                self.error = str(e)
                self.events.add(self._now(), "error", str(e))
                time.sleep(0.5)
            except Exception:  # keep serving; the trace goes to the log and the events panel
                self.error = traceback.format_exc()
                print(self.error)
                self.events.add(self._now(), "error", "engine error (see the terminal)")
                time.sleep(0.5)

    def _engine_tick(self) -> None:
        with self._lock:
            requests, self._requests = self._requests, []
        for kind, arg in requests:
            if kind == "source":
                self._open(arg)
                self.applied.clear()
                self._new_run(f"source {arg}", 0.0)
            elif kind == "reset" and self.engine is not None:
                self.engine.reset_map()
        # validated once, by LiveParams.set; the engine takes them as they are
        changes = {p: v for p, v in self.live.take_pending().items() if not p.startswith("server.")}
        if changes and self.engine is not None:
            from hpt4m.engine import CLASSIFIER_PARAMS

            self.engine.apply_params(changes)
            rebuild = {p: v for p, v in changes.items() if p.startswith("ooi.") and p not in CLASSIFIER_PARAMS}
            if rebuild:  # the engine swaps a new classifier in itself, keeping the map: no rebuild for that
                self._rebuild_ooi(rebuild)
        if any(p.startswith("tracker.") or p == "thermal.pose" for p in changes) and self.engine is not None:
            self._track_again()
        self.applied.update(changes)
        if self.disconnected is not None:
            self._try_reconnect()
            return
        pb, src = self.playback, self.source
        seek = pb.take_seek()
        if seek is not None:
            self._replay_to(seek)
        wait = pb.due()
        if wait > 0:
            self._stop.wait(min(wait, 0.02))
            return
        frame = self._read_frame(src)
        if frame is None:
            if pb.at_end() and not src.is_live:
                src.seek(0)
                if self.engine is not None:
                    self.engine.reset()
                self._new_run("looped to the start", 0.0)
            else:
                self.finished.set()
            return
        pb.consumed()
        if self.events.run == 0:
            self._new_run(f"source {self.source_uri}", frame.timestamp)
        result = self._step(frame)
        self._publish(frame, result)

    def _step(self, frame: Any, *, notify: bool = True) -> Any:
        """One engine step; its OOI events go to the log (every frame's, not just the frames shown) and, unless
        replaying, raise notifications: the alert stays until acknowledged, a discovery closes by itself."""
        result = self.engine.step(frame) if self.engine is not None else None
        for observe in self.frame_observers:
            observe(frame, result)
        if result is not None and result.ooi is not None:
            for e in result.ooi.events:
                t, kind, text = event_line(e)
                self.events.add(t, kind, text)
                if notify and kind == "alert":
                    self.raise_alert(f"{text} (source time {t:.1f} s)")
                elif notify and kind == "discovery":
                    self._notify("Discovered", text, "green", 4.0)
        return result

    def _next_index(self) -> int:
        """The index of the frame after the one last stepped (0 before any)."""
        latest = self._latest
        return latest[1].index + 1 if latest is not None else 0

    def _track_again(self) -> None:
        """New tracker settings: the frames read ahead were tracked with the old ones (Engine.track_ahead). Read
        them again from the next frame, and track them from no history, as a tracker built afresh would."""
        src, nxt = self.source, self._next_index()
        if src is not None and src.seekable and (src.frame_count is None or nxt < src.frame_count):
            src.seek(nxt)  # first: it stops the read-ahead, which would track one more frame with the new settings
        self.engine.reset_tracker()

    def _new_run(self, why: str, t: float) -> None:
        self._clear_alert()
        self.events.new_run(why, t)

    def _rebuild_ooi(self, changes: dict) -> None:
        """The OOI stage reads its section once: build it again from the new settings (a classifier or model
        change is not one of them: the engine swaps the classifier and keeps the map). The mission starts afresh."""
        from hpt4m.ooi.stage import make_ooi_stage

        eng = self.engine
        with eng._lock:
            old, eng.ooi = eng.ooi, make_ooi_stage(eng.config, eng.thermal)
        if old is not None and hasattr(old, "close"):
            old.close()
        what = ", ".join(f"{p} = {v}" for p, v in changes.items() if p.startswith("ooi."))
        self.events.add(self._now(), "system", f"OOI stage rebuilt ({what}): type and instances start afresh")

    def _replay_to(self, target: int) -> None:
        """A seek: rebuild the map and the OOI state up to `target` by replaying the frames before it as fast as
        the engine goes (forward from the current frame when ahead of it, else from frame 0), with a progress
        notification; then playback goes on from `target`. A newer seek or a stop ends the replay early."""
        src, pb = self.source, self.playback
        here = self._next_index()
        start = here if 0 < here <= target else 0
        if start == 0:
            src.seek(0)  # first: it stops the read-ahead, which tracks frames of the old time
            if self.engine is not None:
                self.engine.reset()  # the tracker's filter and the map belong to the old time
            self._new_run(f"seek to frame {target} (replayed from frame 0)", target / (src.fps or 30.0))
        # forward, the source is already at `start`; a seek would drop the frames read ahead, which the tracker
        # has already seen, and give them to it a second time
        if self.scene is not None:
            self.scene.invalidate()
        notes = {cid: c.add_notification("Seeking", f"replaying frames {start}-{target} to rebuild the map",
                                         loading=True, with_close_button=False) for cid, c in self._clients().items()}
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
                    for n in notes.values():
                        n.body = f"replaying frame {i + 1} of {target} ({100 * (i + 1 - start) // max(1, target - start)}%)"
                    self._publish(frame, result, record=False)
        finally:
            self.replaying = False
            for n in notes.values():
                n.remove()
        if frame is not None:
            self._publish(frame, result, record=False)
        if result is not None and result.ooi is not None and result.ooi.alert:
            alerts = [e for e in self.events.newest_first() if e.kind == "alert" and e.run == self.events.run]
            self.raise_alert(f"{alerts[0].text} (source time {alerts[0].t:.1f} s)" if alerts
                              else "the subject left with objects undiscovered")
        self.events.add(target / (src.fps or 30.0), "system", f"seek to frame {target}: map rebuilt from frame {start}")

    def _publish(self, frame: Any, result: Any, *, record: bool = True) -> None:
        """Hand one frame's result to the UI thread (and the recorder, unless it is a replayed frame)."""
        with self._lock:
            if record and self._recorder is not None:
                self._recorder.write(frame)
            self._seq += 1
            self._latest = (self._seq, frame, result)
        self.frames_processed += 1
        self._engine_rate.tick()
        self.engine_fps = self._engine_rate.rate()

    # ------------------------------------------------------------ UI thread

    def _ui_loop(self) -> None:
        cfg = self.live.config().server
        pacer = Pacer(cfg.max_update_hz)
        slow = Pacer(5.0)  # panels (images, text, plot) need not follow every update
        yield_to_engine = Pacer(1.0)
        last_seq, last_fresh, late = -1, 0.0, 0
        while not self._stop.is_set():
            latest = self._latest
            now = time.monotonic()
            if yield_to_engine.ready(now) and self.playback is not None:
                late = self._adapt_update_rate(pacer, late)
            fresh = latest is not None and latest[0] != last_seq
            stalled = latest is not None and not fresh and now - last_fresh > 0.3  # paused, or a stalled source
            if not (fresh and pacer.ready(now)) and not (stalled and slow.ready(now)):
                self._stop.wait(0.004)
                continue
            try:
                if fresh:
                    last_seq, last_fresh = latest[0], now
                    self._push(latest, slow.ready(now))
                else:  # no new frame (paused): the panels still follow the controls
                    self._refresh_panels(latest)
            except Exception:
                self.error = traceback.format_exc()
                print(self.error)
                self._stop.wait(0.5)

    def _adapt_update_rate(self, pacer: Pacer, late_before: int) -> int:
        """The engine comes first: each second the engine fell behind the source's clock, halve the browser update
        rate (down to 2 Hz); each second it kept up, raise it back towards server.max_update_hz. Sending the cloud
        costs the CPU the engine needs on a small machine. Returns the playback's late count now."""
        late = self.playback.late
        top = self.live.get("server.max_update_hz")
        pacer.max_hz = max(2.0, pacer.max_hz / 2.0) if late > late_before else min(top, pacer.max_hz * 1.25)
        return late

    def _refresh_panels(self, latest: tuple) -> None:
        _, frame, result = latest
        view = view_from_result(frame, result, self.live.config())
        with self.server.atomic():
            self.scene.update_map(view)  # paused: the layer toggles and the slice level still show
            self.playback_panel.update(frame.index)
            self.camera_panel.update(view)
            self.status_panel.update(view, plot=False)

    def _push(self, latest: tuple, panels_too: bool) -> None:
        _, frame, result = latest
        cfg = self.live.config()
        view = view_from_result(frame, result, cfg)
        T_display_camera = view.T_display_world @ view.T_world_camera
        tracked = head_yaw_deg(T_display_camera @ view.pose.T_camera_head) if view.pose is not None else None
        truth = head_yaw_deg(T_display_camera @ view.true_T_camera_head) if view.true_T_camera_head is not None else None
        self.yaw.add(frame.timestamp, tracked, truth)
        s = cfg.server
        with self.server.atomic():
            self.scene.update(view, color_mode=s.color_mode, point_size=s.point_size, decimation=s.decimation,
                              max_points=s.max_points,
                              depth_range=(cfg.camera.depth_min, cfg.camera.depth_max), geometry_hz=s.geometry_hz,
                              map_too=panels_too)
            self.playback_panel.update(frame.index)
            if panels_too:
                self.camera_panel.update(view)
                self.status_panel.update(view)
        self.updates_sent += 1
        self._ui_rate.tick()
        self.update_rate = self._ui_rate.rate()
