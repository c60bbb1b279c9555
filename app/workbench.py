"""The live workbench: the viser server, one page per client, and the UI thread, on a Session.

The session's engine thread reads the source and keeps only the latest result; it never waits for the browser.
The UI thread takes that latest result and paces browser updates (server.max_update_hz). Every client gets its
own GUI (hpt4m_app.panels, built on viser's per-client client.gui), greyed out on a viewer's page; the 3D scene
is one for all. GUI callbacks only change parameters through the session, or call its actions.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time
import traceback
from typing import Any, Optional, Union

import numpy as np

from hpt4m.errors import HPT4MError
from hpt4m.sources import FrameSource
from hpt4m_app.actions import latest_view
from hpt4m_app.gate import LOOPBACK_HOSTS
from hpt4m_app.notices import PageNotices
from hpt4m_app.panels import ClientPanels
from hpt4m_app.session import Session, SessionListener
from hpt4m_app.state.history import YawHistory, head_yaw_deg
from hpt4m_app.state.pacing import Pacer, RateMeter
from hpt4m_app.state.roles import Roles
from hpt4m_app.state.views import DEFAULT_T_WORLD_CAMERA, View, default_viewpoint, view_from_result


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


class Workbench(SessionListener):
    """One workbench: `start()`, then `url`; `stop()` finishes any recording and frees the port."""

    def __init__(self, config: Any, source: Union[str, FrameSource, None] = None, *, host: Optional[str] = None,
                 port: Optional[int] = None, verbose: bool = False, loop: bool = True,
                 source_options: Optional[dict] = None, public_view: Optional[bool] = None) -> None:
        self.session = Session(config, source, loop=loop, source_options=source_options)
        self.session.listeners.append(self)
        cfg = self.session.live.config()
        self.host = host if host is not None else cfg.server.host
        self.port = port if port is not None else cfg.server.port
        self.verbose = verbose
        # the LAN rules (hpt4m_app.gate, state.roles) off loopback, or when the config asks for them anywhere
        self.lan = cfg.server.network_rules == "lan" or self.host not in LOOPBACK_HOSTS
        self.public_view = cfg.server.public_view if public_view is None else bool(public_view)
        self.roles = Roles(lan=self.lan)
        self.gate: Any = None  # hpt4m_app.gate.Gate: the listener on host:port in front of viser (127.0.0.1)
        self.yaw = YawHistory(cfg.server.yaw_window)
        self.update_rate = 0.0
        self.updates_sent = 0
        self.error: Optional[str] = None  # the UI thread's last error
        self.server: Any = None
        self.scene: Any = None
        self.pages: dict[int, ClientPanels] = {}  # client id -> its page's panels
        self.notices = PageNotices(self.session, lambda: dict(self.server.get_clients()) if self.server else {},
                                   self._acknowledge)
        self.session.listeners.append(self.notices)
        self._ui_rate = RateMeter()
        self._ui_thread: Optional[threading.Thread] = None
        # hpt4m_app.bridges.Bridge: started once the session is open, before its engine thread; closed first
        self.bridges: list = []

    # ------------------------------------------------------------ life cycle

    @property
    def url(self) -> str:
        """The page's address (the gate's) for a browser on this machine."""
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else ("::1" if self.host == "::" else self.host)
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.gate.port if self.gate else self.port}"

    def share_urls(self) -> dict[str, str]:
        """The addresses to hand out: {"control": .., "view": ..}, with their tokens (the address others reach:
        this machine's name when bound to every interface)."""
        host = socket.gethostname() if self.host in ("0.0.0.0", "", "::") else self.host
        base = f"http://{f'[{host}]' if ':' in host else host}:{self.gate.port if self.gate else self.port}/"
        return {"control": f"{base}?token={self.roles.token}",
                "view": base if self.public_view else f"{base}?token={self.roles.view_token}"}

    @property
    def stopped(self) -> bool:
        return self.session.stopped

    @property
    def threads(self) -> list[threading.Thread]:
        """The engine and UI threads (benchmarks clock their CPU time)."""
        return [t for t in (self.session.thread, self._ui_thread) if t is not None]

    def start(self) -> "Workbench":
        import viser

        from hpt4m_app.gate import Gate
        from hpt4m_app.scene import SceneView

        self.session.open()
        check_port_free(self.host, self.port)
        # viser on loopback, on a port of its own; the gate on host:port decides who reaches it (hpt4m_app.gate)
        # (its banner names that internal port, which is not the page's address: kept off the terminal; nothing else
        # prints meanwhile, the engine and UI threads start later)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server = viser.ViserServer(host="127.0.0.1", port=0, verbose=self.verbose)
        s = self.session.live.config().server
        self.gate = Gate(self.host, self.port, self.server.get_port(), grant=self.roles.grant, lan=self.lan,
                         public_view=self.public_view, max_clients=s.max_clients, on_event=self._gate_event)
        try:
            self.gate.start()
        except BaseException:
            self.gate = None
            self.stop()
            raise
        self.server.gui.configure_theme(show_share_button=False, control_width="medium", dark_mode=False,
                                        titlebar_content=None)
        self.scene = SceneView(self.server)
        self._set_initial_camera()
        self.server.on_client_connect(self._client_connected)
        self.server.on_client_disconnect(self._client_left)
        try:  # before the engine thread: a bridge hears every frame
            for bridge in self.bridges:
                bridge.start(self.session)
        except BaseException:
            self.stop()  # a bridge that cannot start (a port in use) stops the workbench: nothing left running
            raise
        self.session.start()
        self._ui_thread = threading.Thread(target=self._ui_loop, name="hpt4m-ui", daemon=True)
        self._ui_thread.start()
        return self

    def stop(self) -> None:
        """Stop the session (engine thread, recording, source) and the UI thread, free the port. Safe twice."""
        for bridge in self.bridges:
            bridge.close()
        self.session.stop()
        if self._ui_thread is not None:
            self._ui_thread.join(timeout=5.0)
            self._ui_thread = None
        if self.gate is not None:
            self.gate.stop()
            self.gate = None
        if self.server is not None:
            self.server.stop()
            self.server = None

    def __enter__(self) -> "Workbench":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _set_initial_camera(self) -> None:
        frame, T = self.session.first_frame(), DEFAULT_T_WORLD_CAMERA
        if frame is not None:
            v = view_from_result(frame, None, self.session.live.config())
            T = v.T_display_world @ v.T_world_camera
        eye, target = default_viewpoint(frame, T)
        self.server.initial_camera.position = tuple(eye)
        self.server.initial_camera.look_at = tuple(target)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)

    def latest_view(self) -> Optional[View]:
        return latest_view(self.session)

    # ------------------------------------------------------------ clients and roles (viser threads)

    def _gate_event(self, text: str) -> None:
        self.session.events.add(self.session.now(), "system", text)

    def _client_connected(self, client: Any) -> None:
        gated, grant = self.gate.take_admission(client.client_id) if self.gate is not None else (False, None)
        before = self.roles.controller
        controls = self.roles.connect(client.client_id, grant)
        how = {"control": ", control token", "view": ", view token", "public": ", public view"}.get(grant or "", "")
        if not gated:  # a process on this machine at viser's internal port: no token could come with it
            how = ", not through the gate"
        self.session.events.add(self.session.now(), "system", f"{self.who(client.client_id)} connected"
                                + (f" (controls{how})" if controls else f" (read-only{how})"))
        if controls:
            self._show_roles()  # the other pages say who controls now
        demoted = self.server.get_clients().get(before) if controls and before not in (None, client.client_id) else None
        if demoted is not None:  # a control token in the new page's link took control from this one
            demoted.add_notification("Control handed over", f"{self.who(client.client_id)} came with the control "
                                     "token; your page is read-only now.", color="yellow", auto_close_seconds=10.0)
        page = ClientPanels(self, client)
        page.set_control(controls, self.role_text(client.client_id))
        self.pages[client.client_id] = page
        self.notices.greet(client)

    def _client_left(self, client: Any) -> None:
        new = self.roles.disconnect(client.client_id)
        page = self.pages.pop(client.client_id, None)
        if page is not None:
            page.close()
        self.notices.forget(client.client_id)
        self.session.events.add(self.session.now(), "system", f"{self.who(client.client_id)} left"
                                + (f"; {self.who(new)} controls now" if new is not None else ""))
        self._show_roles()

    def who(self, client_id: Optional[int]) -> str:
        return Roles.name(client_id)

    def role_text(self, client_id: int) -> str:
        if self.roles.may_control(client_id):
            return f"**You control this trial** ({self.who(client_id)})."
        if self.roles.controller is None:
            return (f"**Read-only viewer** ({self.who(client_id)}): nobody controls this trial. Enter the control "
                    "token to take control.")
        return (f"**Read-only viewer** ({self.who(client_id)}): the controls are greyed out; "
                f"{self.who(self.roles.controller)} controls. Enter the control token to take over.")

    def _show_roles(self) -> None:
        for cid, page in list(self.pages.items()):
            page.set_control(self.roles.may_control(cid), self.role_text(cid))

    def claim(self, client: Any, token: str) -> bool:
        before = self.roles.controller
        if not self.roles.claim(client.client_id, token):
            self.session.events.add(self.session.now(), "system", f"{self.who(client.client_id)}: wrong control token")
            return False
        self.session.events.add(self.session.now(), "system", f"{self.who(client.client_id)} took control with the token")
        self._show_roles()
        demoted = self.server.get_clients().get(before) if before not in (None, client.client_id) else None
        if demoted is not None:
            demoted.add_notification("Control handed over", f"{self.who(client.client_id)} took control with the token; "
                                     "your page is read-only now.", color="yellow", auto_close_seconds=10.0)
        return True

    def reset_view(self, client: Any) -> None:
        init = self.server.initial_camera
        client.camera.position, client.camera.look_at, client.camera.up_direction = init.position, init.look_at, init.up

    def _acknowledge(self, client: Any) -> None:
        """The alert's Acknowledge button: the controller closes the alert for everyone; a viewer only on its page."""
        if self.roles.may_control(client.client_id):
            self.session.acknowledge_alert(who=self.who(client.client_id))
        else:
            self.notices.close_alert(client.client_id)

    def allowed(self, event: Any, what: str) -> bool:
        """A GUI event a client made, and that client controls; a viewer's is refused with a notice to that client
        (False). An event with no client (a value set from Python, echoed) is False too: nothing to apply."""
        if event.client is None:
            return False
        if self.roles.may_control(event.client.client_id):
            return True
        event.client.add_notification("Read-only viewer", f"{what}: only {self.who(self.roles.controller)} can change "
                                      "the trial. Enter the control token under Role to take over.", color="yellow",
                                      auto_close_seconds=5.0)
        return False

    def set_layer(self, name: str, on: bool, *, client_id: Optional[int] = None) -> None:
        """Show or hide a 3D layer for every client (they share one scene); a client's change is logged."""
        if self.scene.layers.get(name) != bool(on) and client_id is not None:
            self.session.events.add(self.session.now(), "system", f"{self.who(client_id)}: layer {name} "
                                    f"{'on' if on else 'off'}")
        self.scene.layers[name] = bool(on)
        for page in list(self.pages.values()):
            page.show_layer(name, bool(on))

    def show_person(self, person: int, on: bool, *, client_id: Optional[int] = None) -> None:
        """Draw or hide one person's heat layer on every page (one scene for all, as the layers); a display choice:
        the engine's map and results are untouched. A client's change is logged."""
        person = int(person)
        if (person not in self.scene.hidden_people) != bool(on) and client_id is not None:
            self.session.events.add(self.session.now(), "system", f"{self.who(client_id)}: heat of "
                                    f"{self.session.live.config().people.name(person)} {'shown' if on else 'hidden'}")
        if on:
            self.scene.hidden_people.discard(person)
        else:
            self.scene.hidden_people.add(person)
        for page in list(self.pages.values()):
            page.people.show_person(person, bool(on))

    def render(self) -> np.ndarray:
        clients = list(self.server.get_clients().values()) if self.server else []
        if not clients:
            raise HPT4MError("no browser is connected to render the 3D view")
        return clients[0].get_render(height=720, width=1280, transport_format="png", timeout=20.0)

    # ------------------------------------------------------------ what the session tells (engine thread)

    def opened(self, session: Session) -> None:
        self.yaw.clear()
        if self.scene is not None:
            self.scene.invalidate()

    def replay(self, start: int, target: int, at: Optional[int]) -> None:
        if at == start and self.scene is not None:  # the map is rebuilt from `start`: draw it afresh
            self.scene.invalidate()

    # ------------------------------------------------------------ UI thread

    def _ui_loop(self) -> None:
        cfg = self.session.live.config().server
        pacer = Pacer(cfg.max_update_hz)
        slow = Pacer(5.0)  # panels (images, text, plot) need not follow every update
        yield_to_engine = Pacer(1.0)
        last_seq, last_fresh, late = -1, 0.0, 0
        while not self.stopped:
            latest = self.session.latest
            now = time.monotonic()
            if yield_to_engine.ready(now):
                late = self._adapt_update_rate(pacer, late)
            fresh = latest is not None and latest.seq != last_seq
            stalled = latest is not None and not fresh and now - last_fresh > 0.3  # paused, or a stalled source
            if not (fresh and pacer.ready(now)) and not (stalled and slow.ready(now)):
                self.session.wait(0.004)
                continue
            try:
                if fresh:
                    last_seq, last_fresh = latest.seq, now
                    self._push(latest, slow.ready(now))
                else:  # no new frame (paused): the panels still follow the controls
                    self._refresh_panels(latest)
            except Exception:
                self.error = traceback.format_exc()
                print(self.error)
                self.session.wait(0.5)

    def _flagged(self) -> tuple:
        """What the open alert left undiscovered (drawn pulsing until it is acknowledged)."""
        alert = self.session.alert
        return alert.flagged if alert is not None else ()

    def _adapt_update_rate(self, pacer: Pacer, late_before: int) -> int:
        """The engine comes first: each second the engine fell behind the source's clock, halve the browser update
        rate (down to 2 Hz); each second it kept up, raise it back towards server.max_update_hz. Sending the cloud
        costs the CPU the engine needs on a small machine. Returns the playback's late count now."""
        late = self.session.playback.late
        top = self.session.live.get("server.max_update_hz")
        pacer.max_hz = max(2.0, pacer.max_hz / 2.0) if late > late_before else min(top, pacer.max_hz * 1.25)
        return late

    def _refresh_panels(self, latest: Any) -> None:
        cfg = self.session.live.config()
        view = view_from_result(latest.frame, latest.result, cfg)
        self.scene.heat_color = cfg.server.heat_color
        with self.server.atomic():
            self.scene.update_map(view, self._flagged())  # paused: the layer toggles and the slice level still show
            for page in list(self.pages.values()):
                page.update(view, latest.frame.index, panels_too=True, plot=False)

    def _push(self, latest: Any, panels_too: bool) -> None:
        frame, cfg = latest.frame, self.session.live.config()
        view = view_from_result(frame, latest.result, cfg)
        T_display_camera = view.T_display_world @ view.T_world_camera
        tracked = head_yaw_deg(T_display_camera @ view.pose.T_camera_head) if view.pose is not None else None
        truth = head_yaw_deg(T_display_camera @ view.true_T_camera_head) if view.true_T_camera_head is not None else None
        self.yaw.add(frame.timestamp, tracked, truth)
        s = cfg.server
        self.scene.heat_color = s.heat_color
        with self.server.atomic():
            self.scene.update(view, color_mode=s.color_mode, point_size=s.point_size, decimation=s.decimation,
                              max_points=s.max_points, depth_range=(cfg.camera.depth_min, cfg.camera.depth_max),
                              geometry_hz=s.geometry_hz, map_too=panels_too, flagged=self._flagged())
            for page in list(self.pages.values()):
                page.update(view, frame.index, panels_too=panels_too)
        self.updates_sent += 1
        self._ui_rate.tick()
        self.update_rate = self._ui_rate.rate()
