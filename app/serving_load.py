"""How fast the workbench's engine runs while it serves clients, and how many frames of the source it drops.

`bench_serving(config, source, clients=N, kind="headless"|"browser", seconds=S)` starts the workbench (exactly as
`hpt4m serve`: port 0 on 127.0.0.1, looping), attaches N clients, and measures over S seconds:
- the engine's rate (frames stepped / wall second) and the UI's browser updates per second;
- drops at the playback speed: a finite source is never skipped, so the frames the engine fell behind the
  source's clock (fps x speed x elapsed - frames stepped) are its drops; a live camera would lose exactly those;
  with a CameraFeed the frames go through a RealSense software camera, and its drops are the frames pushed
  that the engine never stepped;
- per client: websocket messages and bytes received (headless), or that the page is up (browser);
- CPU time per stepped frame: the engine thread's, the read-ahead thread's (which also tracks the head: see
  Engine.track_ahead) and the whole server process's. These move with the machine's load less than the rates do,
  but they move: on this 2-core virtual machine the same run has measured 1.5x apart at different hours.
A headless client is viser's own protocol read off a websocket and decoded, nothing drawn, in a process of its
own as a viewer's browser is: what a client that only receives costs the server. A browser client is headless
Chromium with software WebGL on this machine, so it also takes CPU from the engine.
"""

from __future__ import annotations

import json
import select
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Optional

from hpt4m.errors import HPT4MError
from hpt4m.sources import FrameSource


@dataclass
class ClientStats:
    messages: int = 0
    bytes: int = 0
    cloud_updates: int = 0  # updates of the cloud's colours or points
    error: str = ""


class HeadlessClient:
    """A websocket client that speaks viser's protocol and only receives: it decodes every message and draws nothing.

    It runs in a process of its own (`python -m hpt4m_app.serving_load URL CLOUD_NODE`), as a viewer's browser would, so
    its decoding takes no GIL from the server's threads. Commands on its stdin: `count` (count what arrives from
    now: the replay on connecting is not counted), `stop` (print the counts as one JSON line, and exit); it prints
    `receiving` at its first message (viser lists only clients that send).
    """

    def __init__(self, url: str, cloud_node: str) -> None:
        self.url, self.cloud_node = url.replace("http://", "ws://"), cloud_node
        self.stats = ClientStats()
        self._proc: Optional[subprocess.Popen] = None

    def start(self) -> None:
        self._proc = subprocess.Popen([sys.executable, "-m", "hpt4m_app.serving_load", self.url, self.cloud_node],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)

    def wait_receiving(self, timeout: float) -> bool:
        """True once the client got its first message; False after `timeout` s or when it ended (stats.error)."""
        line = self._line_from(self._proc, timeout)
        if line == "receiving":
            return True
        self._take_stats(line)
        return False

    def start_counting(self) -> None:
        self._send_to(self._proc, "count")

    def _take_stats(self, line: Optional[str]) -> None:
        """The client's last line, its counts as JSON, into stats (nothing if it printed none)."""
        if line is not None and line.startswith("{"):
            self.stats = ClientStats(**json.loads(line))

    def stop(self) -> ClientStats:
        """Stop the client; returns what it counted (stats also keeps it)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return self.stats
        if proc.poll() is None:
            self._send_to(proc, "stop")
        self._take_stats(self._line_from(proc, 10.0))
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        proc.stdin.close()
        proc.stdout.close()
        return self.stats

    @staticmethod
    def _send_to(proc: subprocess.Popen, command: str) -> None:
        try:
            proc.stdin.write(command + "\n")
            proc.stdin.flush()
        except (BrokenPipeError, OSError):  # it ended: its last line says why
            pass

    @staticmethod
    def _line_from(proc: subprocess.Popen, timeout: float) -> Optional[str]:
        ready, _, _ = select.select([proc.stdout], [], [], timeout)
        line = proc.stdout.readline() if ready else ""
        return line.strip() or None


# The first message a browser's viser page sends: its camera (viser's wire format, msgpack of the message's fields)
VIEWER_CAMERA = {"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, -4.0, 2.0],
                 "fov": 1.3, "near": 0.01, "far": 100.0, "image_height": 640, "image_width": 960,
                 "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0]}


def _client_main(url: str, cloud_node: str) -> None:
    """The headless client's process: receive and decode until `stop` comes on stdin (see HeadlessClient)."""
    from importlib.metadata import version

    import msgspec
    import zstandard
    from websockets.sync.client import connect

    stats, counting, told = ClientStats(), False, False
    dctx = zstandard.ZstdDecompressor()
    try:
        with connect(url, subprotocols=[f"viser-v{version('viser')}"], max_size=None, open_timeout=30) as ws:
            # viser counts a page as connected (on_client_connect: its Role folder and panels are built, as for a
            # browser) once its first camera pose arrives: send the one a browser sends on load
            ws.send(msgspec.msgpack.encode(VIEWER_CAMERA))
            while True:
                if select.select([sys.stdin], [], [], 0)[0]:
                    command = sys.stdin.readline().strip()
                    if command in ("stop", ""):
                        break
                    counting = command == "count"
                try:
                    raw = ws.recv(timeout=0.1)
                except TimeoutError:
                    continue
                n_inner = int.from_bytes(raw[0:8], "little")
                n_comp = int.from_bytes(raw[8:16], "little")
                body = msgspec.msgpack.decode(dctx.decompress(raw[16:16 + n_comp], max_output_size=n_inner))
                if not told:
                    print("receiving", flush=True)
                    told = True
                if not counting:
                    continue
                stats.bytes += len(raw)
                for m in body["messages"]:
                    stats.messages += 1
                    if m.get("type") == "SceneNodeUpdateMessage" and m.get("name") == cloud_node:
                        stats.cloud_updates += 1
    except Exception as e:  # reported with the figures
        stats.error = f"{type(e).__name__}: {e}"
    print(json.dumps(asdict(stats)), flush=True)


class PreloadedSource(FrameSource):
    """The first `n` frames of a source, decoded once and held in memory, played as the workbench plays a file.

    A live camera hands over decoded frames; a recording costs a PNG decode (about 16 ms of CPU a 640x480
    frame here) and the simulator a render. Preloaded, the figures are the engine's and the server's alone.
    """

    kind = "preloaded"
    seekable = True

    def __init__(self, src: FrameSource, n: int) -> None:
        super().__init__()
        self.frames = []
        while len(self.frames) < n:
            f = src.read()
            if f is None:
                break
            self.frames.append(f)
        src.close()
        if not self.frames:
            raise HPT4MError(f"{src.uri}: no frame to preload")
        self.uri = f"{src.uri} (first {len(self.frames)} frames, in memory)"
        self.intrinsics, self.fps, self.frame_count = src.intrinsics, src.fps, len(self.frames)
        self.registered, self.has_truth = src.registered, src.has_truth
        self._next = 0

    def _read(self) -> Any:
        if self._next >= len(self.frames):
            return None
        self._next += 1
        return replace(self.frames[self._next - 1])  # a shallow copy: the workbench may renumber a frame

    def _seek(self, index: int) -> None:
        self._next = index


class CameraFeed:
    """Frames played live through a RealSense `software_device` at the source's rate, as a camera streams them.

    The workbench opens `realsense:SERIAL` and reads it as it reads a camera: through the SDK's syncer, read
    ahead as devices are (FrameSource.read_ahead), and a frame it does not take in time is lost, not waited for.
    Its drops are the frames pushed that it never stepped. The frames loop; pushing one costs this process
    about a millisecond (the depth quantised to millimetres, two copies into the SDK), as a camera's driver does.
    """

    def __init__(self, frames: list, fps: float, serial: str = "HPT4M-BENCH") -> None:
        from hpt4m.sources.realsense import SoftwareCamera

        self.frames, self.fps = frames, float(fps)
        self.camera = SoftwareCamera(frames[0].intrinsics, serial=serial, fps=int(round(fps)))
        self.uri = f"realsense:{serial}"
        self.pushed = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="hpt4m-camera-feed", daemon=True)

    def start(self) -> None:
        """Stream from now on; call once the workbench has opened the camera."""
        if not self.camera.wait_until_opened():
            raise HPT4MError(f"{self.uri}: the workbench did not open the software camera")
        self._thread.start()

    def _run(self) -> None:
        t0 = time.monotonic()
        while not self._stop.is_set():
            f = self.frames[self.pushed % len(self.frames)]
            self.camera.push(f.color, f.depth, self.pushed / self.fps)  # the device clock starts at 0
            self.pushed += 1
            self._stop.wait(max(0.0, t0 + self.pushed / self.fps - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.camera.close()


@dataclass
class ServingFigures:
    clients: int
    kind: str
    seconds: float
    frames: int  # frames the engine stepped in the window
    due: int  # frames the source's clock brought in the window (fps x speed x seconds)
    updates: int  # browser updates the UI thread sent
    source_fps: float
    per_client: list[dict] = field(default_factory=list)
    cpu_ms: dict = field(default_factory=dict)  # CPU ms per stepped frame: engine thread, read-ahead, process

    @property
    def engine_fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    @property
    def dropped(self) -> int:
        return max(0, self.due - self.frames)

    def to_dict(self) -> dict:
        return {"clients": self.clients, "kind": self.kind, "seconds": round(self.seconds, 2), "frames": self.frames,
                "due": self.due, "dropped": self.dropped, "dropped_share": round(self.dropped / max(self.due, 1), 4),
                "engine_fps": round(self.engine_fps, 2), "source_fps": self.source_fps,
                "updates_per_s": round(self.updates / max(self.seconds, 1e-6), 2), "per_client": self.per_client,
                "cpu_ms_per_frame": self.cpu_ms}

    def line(self) -> str:
        return (f"{self.clients} {self.kind} client(s): engine {self.engine_fps:.1f} fps of a {self.source_fps:g} fps "
                f"source, {self.dropped}/{self.due} frames dropped ({100 * self.dropped / max(self.due, 1):.0f}%), "
                f"{self.updates / max(self.seconds, 1e-6):.1f} browser updates/s; CPU per frame: "
                + ", ".join(f"{k} {v:.1f} ms" for k, v in self.cpu_ms.items()))


class CpuClocks:
    """CPU seconds of named threads (by their pthread CPU clocks) and of the whole process."""

    def __init__(self, threads: dict[str, threading.Thread]) -> None:
        self.clocks = {name: time.pthread_getcpuclockid(t.ident) for name, t in threads.items() if t.ident}

    def read(self) -> dict[str, float]:
        out = {}
        for name, clock in self.clocks.items():
            try:
                out[name] = time.clock_gettime(clock)
            except OSError:  # the thread ended (a seek or a loop restarts the read-ahead)
                out[name] = float("nan")
        out["process"] = time.process_time()
        return out


def _cpu_threads(wb: Any) -> dict[str, threading.Thread]:
    """The engine and UI threads, and the read-ahead worker when there is one."""
    threads = {t.name.removeprefix("hpt4m-"): t for t in wb.threads}
    ahead = wb.session.source.read_ahead_thread
    if ahead is not None:
        threads["read-ahead"] = ahead
    return threads


def _attach(wb: Any, clients: int, kind: str, stack: list) -> list:
    """Start `clients` clients of `kind`; returns the headless ones (the browsers are only kept open)."""
    if kind == "headless":
        out = [HeadlessClient(wb.url, wb.scene.cloud.name) for _ in range(clients)]
        for c in out:
            c.start()
        for c in out:
            stack.append(c.stop)  # also when a later one fails to connect
        for c in out:
            if not c.wait_receiving(300.0):
                raise HPT4MError(f"a headless client received nothing in 300 s ({c.stats.error or 'no error'})")
        return out
    from playwright.sync_api import sync_playwright

    from hpt4m_app.browser import CHROMIUM, CHROMIUM_ARGS

    pw = sync_playwright().start()
    stack.append(pw.stop)
    browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    stack.append(browser.close)
    for k in range(clients):
        page = browser.new_page(viewport={"width": 960, "height": 640})
        page.goto(wb.url, timeout=300_000)
        _wait_clients(wb, k + 1)
    return []


def _wait_clients(wb: Any, n: int, timeout: float = 300.0) -> None:
    """Until the server has `n` clients connected (their websockets open: the page loaded and runs)."""
    end = time.monotonic() + timeout
    while len(wb.server.get_clients()) < n:
        if time.monotonic() > end:
            raise HPT4MError(f"only {len(wb.server.get_clients())} of {n} clients connected after {timeout:g} s")
        time.sleep(0.2)


def bench_serving(config: Any, source: Any, *, clients: int = 1, kind: str = "headless", seconds: float = 10.0,
                  warmup: float = 3.0, feed: Optional[CameraFeed] = None) -> ServingFigures:
    """Serve `source` (URI or FrameSource) with `clients` clients of `kind` and measure for `seconds`; with a
    `feed`, serve its camera instead (source is then ignored) and count drops against the frames it pushed."""
    from hpt4m_app.workbench import Workbench

    if kind not in ("headless", "browser"):
        raise HPT4MError(f"client kind must be headless or browser, got {kind!r}")
    wb = Workbench(config, feed.uri if feed is not None else source, host="127.0.0.1", port=0).start()
    stack: list = []
    headless: list = []
    try:
        if feed is not None:
            feed.start()
            stack.append(feed.stop)
        headless = _attach(wb, clients, kind, stack)
        time.sleep(warmup)  # connected, the replay sent, the engine at its pace
        for c in headless:
            c.start_counting()
        clocks = CpuClocks(_cpu_threads(wb))
        pushed = (lambda: feed.pushed) if feed is not None else (lambda: 0)
        session = wb.session
        f0, u0, c0, p0, t0 = session.frames_processed, wb.updates_sent, clocks.read(), pushed(), time.monotonic()
        time.sleep(seconds)
        f1, u1, c1, p1, t1 = session.frames_processed, wb.updates_sent, clocks.read(), pushed(), time.monotonic()
        pb = session.playback
        fps = float(pb.fps)
        due = p1 - p0 if feed is not None else int(round(fps * pb.speed * (t1 - t0)))
        fig = ServingFigures(clients, kind if feed is None else f"{kind}, live camera", t1 - t0, f1 - f0, due,
                             u1 - u0, fps)
        fig.cpu_ms = {k: round(1000 * (c1[k] - c0[k]) / max(fig.frames, 1), 2) for k in c0
                      if c1[k] == c1[k]}  # not a thread that ended in the window (NaN)
        for c in headless:
            s = c.stop()
            fig.per_client.append({"messages": s.messages, "mb": round(s.bytes / 1e6, 2),
                                   "cloud_updates_per_s": round(s.cloud_updates / fig.seconds, 2), "error": s.error})
        return fig
    finally:
        for close in reversed(stack):  # the clients, the browser
            close()
        wb.stop()


if __name__ == "__main__":
    _client_main(sys.argv[1], sys.argv[2])
