"""The gate in front of the workbench (hpt4m_app.gate), with real connections: plain HTTP requests and a raw
websocket client of viser's protocol (tests/faults/viser_wire.py) at a real workbench.

Under the LAN rules (server.network_rules: lan, on 127.0.0.1 so that no test listens on a real interface; one
test binds 0.0.0.0 and connects through 127.0.0.1): no token sees no scene data and cannot control; the view token
views read-only; the control token controls; the (max_clients+1)-th client gets the "full" page. On loopback the
old rule holds (the first client controls), and max_clients too.
"""

from __future__ import annotations

import http.client
import time
from urllib.parse import urlencode

import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus

from hpt4m_app.state.roles import Roles
from tests.app.conftest import running_workbench, wait_for
from tests.faults.viser_wire import RawViserClient
from tests.helpers import stop_serve

MAX = 3  # the LAN workbench's max_clients


def get(port: int, path: str = "/", headers: dict | None = None) -> tuple[int, dict, str]:
    """GET path from the workbench at 127.0.0.1:port (no redirect followed): status, headers, body text."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        conn.request("GET", path, headers=headers or {})
        r = conn.getresponse()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, r.read().decode("utf-8", "replace")
    finally:
        conn.close()


def refused_ws(port: int, token: str | None = None, origin: str | None = None) -> int:
    """The HTTP status with which the gate refuses a websocket (AssertionError when it lets it in)."""
    import viser
    from websockets.sync.client import connect

    query = "" if token is None else "/?" + urlencode({"token": token})
    try:
        connect(f"ws://127.0.0.1:{port}{query}", subprotocols=[f"viser-v{viser.__version__}"], origin=origin,
                open_timeout=30).close()
    except InvalidStatus as e:
        return e.response.status_code
    raise AssertionError("the websocket was let in")


def point_clouds(c: RawViserClient) -> list[dict]:
    """The scene's point clouds the client received (the camera's cloud, the heat map)."""
    return [m for m in c.messages if isinstance(m, dict) and m.get("type") == "PointCloudMessage"]


def read_only_notices(c: RawViserClient) -> int:
    return sum(1 for m in c.messages
               if m.get("type") == "NotificationShowMessage" and m["props"].get("title") == "Read-only viewer")


def system_events(wb) -> list[str]:
    return [e.text for e in wb.session.events.newest_first(system=True)]


@pytest.fixture(scope="module")
def lan(tmp_path_factory):
    with running_workbench(tmp_path_factory.mktemp("lan"), network_rules="lan", max_clients=MAX) as wb:
        yield wb


def test_lan_rules_no_token_gets_the_token_page_and_no_scene(lan):
    assert lan.lan and lan.roles.lan and len(lan.roles.token) >= 22  # 128-bit tokens off loopback
    status, _, body = get(lan.gate.port)
    assert status == 401 and "A token is needed" in body and "<form" in body
    assert "viser" not in body.lower()  # not viser's page: its client never loads
    assert refused_ws(lan.gate.port) == 401
    assert lan.server.get_clients() == {}  # nothing reached viser


def test_a_wrong_token_is_refused_logged_once_and_never_echoed(lan, capfd):
    wrong = "not-the-token-Zq81"
    before = lan.gate.refused.get("token", 0)
    status, headers, body = get(lan.gate.port, f"/?token={wrong}")
    assert status == 401 and "not right" in body and wrong not in body
    assert "max-age=0" in headers.get("set-cookie", "").lower()  # a stale cookie is forgotten
    assert refused_ws(lan.gate.port, wrong) == 401
    assert refused_ws(lan.gate.port, "ünïcode-token") == 401  # not ASCII: refused, no error
    assert lan.gate.refused["token"] == before + 3
    events = [t for t in system_events(lan) if "wrong token" in t]
    assert events and all(wrong not in t and "127.0.0.1" in t for t in events)
    assert len(events) == 1  # three tries within REFUSAL_LOG_EVERY: one event
    out, err = capfd.readouterr()
    assert wrong not in out + err
    assert lan.server.get_clients() == {}


def test_the_view_token_views_read_only_and_its_changes_are_refused(lan):
    live = lan.session.live
    mode = live.get("thermal.mode")
    with RawViserClient(lan.gate.port, token=lan.roles.view_token) as viewer:
        viewer.wait_for_control("Map mode")
        wait_for(lambda: len(lan.server.get_clients()) == 1, 30, "the viewer to register")
        cid = next(iter(lan.server.get_clients()))
        wait_for(lambda: f"{Roles.name(cid)} connected (read-only, view token)" in system_events(lan), 30,
                 "the workbench to hear of the viewer")
        assert not lan.roles.may_control(cid) and lan.roles.controller is None  # LAN: nobody controls yet
        wait_for(lambda: (viewer.pump(0.2), point_clouds(viewer))[1], 30, "scene data for the viewer")
        viewer.send_update("Map mode", "accumulated")
        wait_for(lambda: (viewer.pump(0.1), read_only_notices(viewer))[1], 30, "the viewer's refusal")
        lan.session.wait(0.3)
        assert live.get("thermal.mode") == mode
    wait_for(lambda: lan.server.get_clients() == {} and lan.gate.clients == 0, 30, "the viewer to leave")


def test_the_control_token_controls_and_control_stays_with_token_holders(lan):
    live = lan.session.live
    with RawViserClient(lan.gate.port, token=lan.roles.view_token) as viewer:
        viewer.wait_for_control("Map mode")
        with RawViserClient(lan.gate.port, token=lan.roles.token) as operator:
            operator.wait_for_control("Map mode")
            # (viser lists a client before it calls the workbench's connect callback: wait for the role)
            wait_for(lambda: lan.roles.controller is not None, 30, "the operator to register and control")
            op = lan.roles.controller
            assert f"{Roles.name(op)} connected (controls, control token)" in system_events(lan)
            assert len(lan.server.get_clients()) == 2
            operator.send_update("Map mode", "instant")
            wait_for(lambda: (operator.pump(0.1), live.get("thermal.mode") == "instant")[1], 30, "the change")
            assert read_only_notices(operator) == 0
        wait_for(lambda: f"{Roles.name(op)} left" in system_events(lan), 30, "the operator to leave")
        assert lan.roles.controller is None  # LAN: control never falls to a viewer
        viewer.send_update("Map mode", "thermal")
        wait_for(lambda: (viewer.pump(0.1), read_only_notices(viewer))[1], 30, "the viewer still refused")
        assert live.get("thermal.mode") == "instant"
    # (after the workbench has dropped the viewer's page: an update queued to a closed connection warns)
    wait_for(lambda: lan.gate.clients == 0 and not lan.pages, 30, "the viewer's page to go")
    lan.session.set_param("thermal.mode", "thermal")


def test_a_browser_signs_in_by_cookie_and_the_token_leaves_the_address(lan):
    status, headers, _ = get(lan.gate.port, f"/?token={lan.roles.view_token}&darkMode")
    assert status == 303 and headers["location"] == "/?darkMode="
    cookie = headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    name_value = cookie.split(";")[0]
    status, _, body = get(lan.gate.port, "/", {"Cookie": name_value})
    assert status == 200 and "viser" in body.lower()  # viser's page, through the gate
    # another port's cookie does not count (cookies are per host, not per port)
    assert get(lan.gate.port, "/", {"Cookie": "hpt4m-token-1=" + lan.roles.view_token})[0] == 401


def test_a_websocket_from_another_sites_page_is_refused(lan):
    status = refused_ws(lan.gate.port, lan.roles.token, origin="http://evil.example")
    assert status == 403 and lan.server.get_clients() == {}


@pytest.mark.slow  # connects max_clients raw clients twice: ~30 s; the default suite keeps to its 10 minutes
def test_past_max_clients_the_next_gets_the_full_page(lan):
    clients = [RawViserClient(lan.gate.port, token=lan.roles.view_token) for _ in range(MAX)]
    try:
        wait_for(lambda: len(lan.server.get_clients()) == MAX, 60, "max_clients clients")
        status, headers, body = get(lan.gate.port, "/", {"Cookie": f"{lan.gate.cookie_name}={lan.roles.view_token}"})
        assert status == 503 and "The workbench is full" in body and f"{MAX} of {MAX} viewers are connected" in body
        assert headers["retry-after"] == "30"
        assert refused_ws(lan.gate.port, lan.roles.token) == 503  # the control token too: the limit is for all
        clients.pop().close()
        wait_for(lambda: lan.gate.clients == MAX - 1, 30, "a place to free up")
        clients.append(RawViserClient(lan.gate.port, token=lan.roles.view_token))
        wait_for(lambda: len(lan.server.get_clients()) == MAX, 60, "the freed place taken")
    finally:
        for c in clients:
            c.close()
    wait_for(lambda: lan.gate.clients == 0, 30, "every client gone")


def test_public_view_lets_anyone_watch_but_not_control(tmp_path):
    with running_workbench(tmp_path, network_rules="lan", public_view=True) as wb:
        assert get(wb.gate.port)[0] == 200
        with RawViserClient(wb.gate.port) as anyone:
            anyone.wait_for_control("Map mode")
            wait_for(lambda: any("connected (read-only, public view)" in t for t in system_events(wb)), 30,
                     "the client")
            assert wb.roles.controller is None
            anyone.send_update("Map mode", "accumulated")
            wait_for(lambda: (anyone.pump(0.1), read_only_notices(anyone))[1], 30, "its refusal")
            assert wb.session.live.get("thermal.mode") == "thermal"


def test_loopback_keeps_the_first_client_controls_and_max_clients(tmp_path):
    with running_workbench(tmp_path, max_clients=1) as wb:
        assert not wb.lan
        assert get(wb.gate.port)[0] == 200  # no token needed on loopback
        with RawViserClient(wb.gate.port) as first:
            first.wait_for_control("Map mode")
            wait_for(lambda: wb.roles.controller is not None, 30, "the first client to control")
            assert list(wb.server.get_clients()) == [wb.roles.controller]
            status, _, body = get(wb.gate.port)
            assert status == 503 and "The workbench is full" in body and "1 of 1 viewers are connected" in body
            assert refused_ws(wb.gate.port) == 503


def test_bound_to_every_interface_the_lan_rules_apply(tmp_path):
    """0.0.0.0 (reached here through 127.0.0.1 only): the LAN rules without asking for them."""
    with running_workbench(tmp_path, host="0.0.0.0", max_clients=2) as wb:
        assert wb.lan and wb.url.startswith("http://127.0.0.1:")
        assert refused_ws(wb.gate.port) == 401
        assert wb.share_urls()["control"].endswith(f"?token={wb.roles.token}")
        with RawViserClient(wb.gate.port, token=wb.roles.token) as operator:
            operator.wait_for_control("Map mode")
            wait_for(lambda: wb.roles.controller is not None, 30, "the operator to control")
            operator.send_update("Map mode", "accumulated")
            wait_for(lambda: (operator.pump(0.1), wb.session.live.get("thermal.mode") == "accumulated")[1], 30,
                     "the operator's change")


def test_a_client_that_never_registers_is_closed_and_takes_no_later_grant(tmp_path, monkeypatch):
    """A websocket that sends no camera message registers no viser client: the gate closes it after
    ADMIT_TIMEOUT_S, and the next client (with the control token) gets its own grant."""
    import viser
    from websockets.sync.client import connect

    from hpt4m_app import gate

    monkeypatch.setattr(gate, "ADMIT_TIMEOUT_S", 1.0)
    with running_workbench(tmp_path, network_rules="lan") as wb:
        silent = connect(f"ws://127.0.0.1:{wb.gate.port}/?token={wb.roles.view_token}",
                         subprotocols=[f"viser-v{viser.__version__}"], max_size=None, open_timeout=30)
        t0 = time.monotonic()
        with pytest.raises(ConnectionClosed):  # closed by the gate, once its buffered replay is read
            while time.monotonic() - t0 < 30:
                silent.recv(timeout=30)
        wait_for(lambda: wb.gate.clients == 0, 30, "the silent client's place to free up")
        with RawViserClient(wb.gate.port, token=wb.roles.token) as operator:
            operator.wait_for_control("Map mode")
            wait_for(lambda: wb.roles.controller is not None, 30, "the operator to control")


def test_a_process_on_this_machine_at_vipers_own_port_gets_no_control_on_the_lan(lan):
    """viser's internal port on 127.0.0.1 has no gate (docs/hardening.md, Limits): such a client, which no token
    could come with, is logged as not through the gate and never controls under the LAN rules."""
    with RawViserClient(lan.server.get_port()) as local:
        local.wait_for_control("Map mode")
        wait_for(lambda: any(t.endswith("connected (read-only, not through the gate)") for t in system_events(lan)),
                 30, "the direct client to register")
        assert lan.roles.controller is None
        local.send_update("Map mode", "accumulated")
        wait_for(lambda: (local.pump(0.1), read_only_notices(local))[1], 30, "its refusal")
        assert lan.session.live.get("thermal.mode") == "thermal"


def test_serve_prints_the_links_and_the_printed_control_link_signs_in(tmp_path):
    """`hpt4m --config lan.yaml serve` (LAN rules on 127.0.0.1) as a user runs it: it prints the control and view
    links; the printed control link signs a browser in (303 and the cookie), the bare address asks for a token."""
    import re
    import signal
    import socket
    import subprocess
    import sys

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    (tmp_path / "lan.yaml").write_text("server:\n  network_rules: lan\n  max_clients: 3\n")
    proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "--config", str(tmp_path / "lan.yaml"), "serve",
                             "synthetic:two-balls", "--port", str(port)], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        lines: list[str] = []
        while not any("at most 3 pages" in ln for ln in lines):
            line = proc.stdout.readline()
            assert line, "serve ended early:\n" + "".join(lines)
            lines.append(line)
        text = "".join(lines)
        control = re.search(r"control link \(operator\): http://[^/]+:(\d+)/\?token=(\S+)", text)
        view = re.search(r"view link \(read-only\): +http://[^/]+:(\d+)/\?token=(\S+)", text)
        assert control and view and control.group(1) == view.group(1) == str(port)
        assert control.group(2) != view.group(2) and len(control.group(2)) >= 22
        assert get(port)[0] == 401
        status, headers, _ = get(port, f"/?token={control.group(2)}")
        assert status == 303 and headers["set-cookie"].startswith(f"hpt4m-token-{port}={control.group(2)};")
    finally:
        out = stop_serve(proc)
    assert proc.returncode == 0 and "stopping" in out
    assert control.group(2) not in out  # printed once at start-up, never again (the events and log lines)


def test_connections_that_never_finish_their_head_are_bounded_and_the_page_still_opens(lan):
    """A slow-header flood: MAX_HEADS_WAITING connections that send half a request head hold their places for
    HEAD_TIMEOUT_S at most; one more is closed at once; the next whole request still gets its answer."""
    import socket

    from hpt4m_app import gate

    socks = []
    try:
        for _ in range(gate.MAX_HEADS_WAITING):
            s = socket.create_connection(("127.0.0.1", lan.gate.port), timeout=10)
            s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\n")  # never the blank line
            socks.append(s)
        wait_for(lambda: lan.gate.heads_waiting == gate.MAX_HEADS_WAITING, 30, "every half head to be waiting")
        extra = socket.create_connection(("127.0.0.1", lan.gate.port), timeout=10)
        try:
            extra.sendall(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
            try:
                answer = extra.recv(100)
            except ConnectionResetError:  # closed with the request unread: a reset
                answer = b""
            assert answer == b""  # closed at once, unanswered
            assert lan.gate.refused["too many waiting"] >= 1
        finally:
            extra.close()
    finally:
        for s in socks:
            s.close()
    wait_for(lambda: lan.gate.heads_waiting == 0, 30, "the half heads to be dropped")
    assert get(lan.gate.port)[0] == 401  # the gate still answers


def test_serve_started_with_ctrl_c_ignored_still_stops_on_it(tmp_path):
    """A serve whose parent ignores SIGINT (a script's background job; the test suite's own process was seen to,
    after some library left it so) inherits the ignored disposition, and Python then installs no
    KeyboardInterrupt: serve restores it, so "Ctrl-C to stop" holds."""
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.cli", "serve", "synthetic:two-balls", "--port", "0"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    first = proc.stdout.readline()
    assert "Ctrl-C to stop" in first, first
    from pathlib import Path

    status = Path(f"/proc/{proc.pid}/status").read_text().splitlines()
    ignored = next(int(ln.split()[1], 16) for ln in status if ln.startswith("SigIgn:"))
    out = stop_serve(proc)
    assert not ignored & (1 << (signal.SIGINT - 1))  # serve took SIGINT back at start-up
    assert proc.returncode == 0 and "stopping" in out
