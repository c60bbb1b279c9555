"""Package boundaries and the CLI error boundary."""

import subprocess
import sys
from pathlib import Path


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


def test_tests_do_not_shadow_the_project_packages():
    # tests/app, tests/sources and tests/tracking are packages under tests/, so during a test run `app`,
    # `hpt4m` and their subpackages must still resolve to the project, not to the test folders
    import app
    import app.commands
    import hpt4m.sources
    import hpt4m.tracking

    from tests.paths import REPO

    assert Path(app.__file__).resolve().parent == REPO / "app"
    assert Path(app.commands.__file__).resolve().parent == REPO / "app" / "commands"
    assert Path(hpt4m.sources.__file__).resolve().parent == REPO / "hpt4m" / "sources"
    assert Path(hpt4m.tracking.__file__).resolve().parent == REPO / "hpt4m" / "tracking"
