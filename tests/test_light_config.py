"""Loading a config is light, and importing the package does nothing: a fresh interpreter's load_config() (also of a
file naming tracker.kind: face) imports no Open3D, no OpenCV and no tracker module; `import hpt4m` leaves the
environment as it was."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("open3d", "cv2", "onnxruntime", "hpt4m.engine", "hpt4m.tracking.helmet", "hpt4m.tracking.aruco",
         "hpt4m.tracking.face.tracker", "hpt4m.thermal.map")


def _fresh(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_load_config_imports_no_open3d_opencv_or_tracker(tmp_path):
    user = tmp_path / "face.yaml"
    user.write_text("tracker:\n  kind: face\n  face:\n    detector: short\n  helmet:\n    iris: false\n"
                    "thermal:\n  occlusion: nearest-blob\n")
    got = _fresh(f"""
import json, sys
import hpt4m.config
default = hpt4m.config.load_config()
cfg = hpt4m.config.load_config({str(user)!r})
print(json.dumps({{"kind": cfg.tracker.kind, "detector": cfg.tracker.face.detector, "iris": cfg.tracker.helmet.iris,
                  "default_kind": default.tracker.kind, "loaded": [m for m in {HEAVY!r} if m in sys.modules]}}))
""")
    assert got == {"kind": "face", "detector": "short", "iris": False, "default_kind": "helmet", "loaded": []}


def test_the_app_config_is_light_too():
    got = _fresh(f"""
import json, sys
from hpt4m_app.settings import load_app_config
cfg = load_app_config()
print(json.dumps({{"port": cfg.server.port, "loaded": [m for m in {HEAVY!r} + ("viser",) if m in sys.modules]}}))
""")
    assert got == {"port": 8080, "loaded": []}


def test_import_hpt4m_leaves_the_environment_unchanged():
    got = _fresh("""
import json, os
def changed(before):
    return sorted(k for k in set(before) | set(os.environ) if before.get(k) != os.environ.get(k))
before = dict(os.environ)
import hpt4m, hpt4m.config, hpt4m_app, hpt4m_app.cli
imported = changed(before)
hpt4m.Engine  # the lazy names load the engine (OpenCV's own import sets LD_LIBRARY_PATH: not ours to judge)
print(json.dumps({"imported": imported, "threads": [k for k in changed(before) if k.endswith("_NUM_THREADS")]}))
""")
    assert got == {"imported": [], "threads": []}
