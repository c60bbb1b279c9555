"""OpenNI2 through Debian's libopenni2-0: the Dummy device and .oni files recorded from it.

Each case runs in a child process: the OpenNI2 library can crash at interpreter exit after recording,
and a crash must not take the test runner with it.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not Path("/usr/lib/x86_64-linux-gnu/libOpenNI2.so.0").exists()
                                and not list(Path("/usr/lib").glob("*/libOpenNI2.so.0")),
                                reason="libopenni2-0 is not installed")


def py(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=timeout)


def test_dummy_device_frames_then_stop_mid_stream():
    r = py("""
import os
from hpt4m.sources import open_source
from hpt4m.errors import SourceError
s = open_source('openni2:Dummy')
a, b = s.read(), s.read()
print(s.kind, s.is_live, a.color.shape, a.depth.dtype, float(a.depth.max()), b.timestamp > a.timestamp, b.index)
s.stop()
try:
    s.read()
except SourceError as e:
    print('STOPPED', e)
s.close()
os._exit(0)
""")
    assert r.returncode == 0, r.stderr
    first, stopped = r.stdout.strip().splitlines()
    assert first == "openni2 True (240, 320, 3) float32 2.0 True 1"
    assert stopped.startswith("STOPPED") and "stopped" in stopped


def test_info_cli_on_dummy_device():
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", "openni2:Dummy", "--json"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    info = json.loads(r.stdout)
    assert info["kind"] == "openni2" and info["resolution"] == "320x240" and info["frames"] == "live"


def test_unknown_device_is_named():
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", "openni2:NoSuchDevice"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot open the OpenNI2 device" in r.stderr


def test_recorded_oni_opens_with_frame_count(tmp_path):
    oni = tmp_path / "dummy.oni"
    r = py(f"""
import os
from pathlib import Path
from hpt4m.sources.openni2 import record_oni
record_oni('Dummy', Path({str(oni)!r}), 8)
os._exit(0)
""")
    assert r.returncode == 0, r.stderr
    assert oni.read_bytes()[:4] == b"NI10"
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", str(oni), "--json"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    info = json.loads(r.stdout)
    assert info["kind"] == "oni" and info["seekable"] is True and info["resolution"] == "320x240"
    assert 6 <= info["frames"] <= 8  # the recorder may miss the first frame of a stream


def test_corrupt_oni_refused(tmp_path):
    bad = tmp_path / "bad.oni"
    bad.write_bytes(b"garbage" * 10)
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", str(bad)], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not an OpenNI2 recording" in r.stderr
