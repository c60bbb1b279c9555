"""Delivery benchmark: colour updates per second a real websocket client receives at 100k points,
while the engine keeps its own rate. Software WebGL draws slower than this, so delivery is what is measured."""

from __future__ import annotations

import threading
import time

import msgspec
import pytest
import zstandard

from .conftest import running_workbench, wait_for

N_POINTS = 100_000


def _count_color_updates(url: str, node: str, seconds: float, stats: dict) -> None:
    """Connect as viser's browser client does and count colour updates of the cloud node received."""
    import viser
    from websockets.sync.client import connect

    dctx = zstandard.ZstdDecompressor()
    ws_url = url.replace("http://", "ws://")
    with connect(ws_url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None, open_timeout=20) as ws:
        t0, give_up = None, time.monotonic() + 3 * seconds + 20
        while time.monotonic() < give_up:
            raw = ws.recv(timeout=10)
            n_inner = int.from_bytes(raw[0:8], "little")
            n_comp = int.from_bytes(raw[8:16], "little")
            body = msgspec.msgpack.decode(dctx.decompress(raw[16:16 + n_comp], max_output_size=n_inner))
            for m in body["messages"]:
                if m.get("type") == "SceneNodeUpdateMessage" and m.get("name") == node \
                        and "colors" in m.get("updates", {}):
                    now = time.monotonic()
                    if t0 is None:
                        t0 = now  # start counting at the first live update (the replay is not a rate)
                        continue
                    stats["updates"] += 1
                    stats["bytes"] += len(raw)
            if t0 is not None and time.monotonic() - t0 >= seconds:
                stats["seconds"] = time.monotonic() - t0
                return


@pytest.mark.slow
def test_color_updates_delivered_at_100k_points(tmp_path):
    # 480 x 320 pixels, every one shown (decimation 1): two thirds have depth, about 100k points
    with running_workbench(tmp_path, width=480, height=320, decimation=1) as wb:
        wait_for(lambda: wb.scene.points_shown >= N_POINTS, 30, "a ~100k-point cloud")
        time.sleep(1.0)
        fps_before = wb.session.engine_fps
        stats = {"updates": 0, "bytes": 0, "seconds": 0.0}
        t = threading.Thread(target=_count_color_updates, args=(wb.url, wb.scene.cloud.name, 5.0, stats))
        t.start()
        t.join(60)
        rate = stats["updates"] / max(stats["seconds"], 1e-6)
        print(f"\nworkbench bench: {wb.scene.points_shown} points, {rate:.1f} colour updates/s delivered "
              f"({stats['bytes'] / max(stats['seconds'], 1e-6) / 1e6:.1f} MB/s), engine {wb.session.engine_fps:.1f} fps "
              f"while serving ({fps_before:.1f} before the client), source {wb.session.source.fps:.0f} fps")
        # The figure (target >= 20/s) is reported, not asserted: a timed assertion would test the machine's load.
        # What must hold is that colour updates keep streaming to a live client at 100k points.
        assert stats["seconds"] > 0 and stats["updates"] >= 5, f"only {stats['updates']} colour updates arrived"
