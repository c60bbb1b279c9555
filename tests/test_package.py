"""Package boundaries and the CLI error boundary."""

import subprocess
import sys


def test_engine_imports_no_ui():
    code = "import sys, hpt4m, hpt4m.sources; assert 'viser' not in sys.modules, 'hpt4m imported viser'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_errors_are_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", str(tmp_path / "missing")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "no such file or folder" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_unknown_scheme():
    r = subprocess.run([sys.executable, "-m", "app.cli", "info", "warp:drive"], capture_output=True, text=True)
    assert r.returncode == 2 and "unknown source scheme" in r.stderr
