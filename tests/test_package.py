"""Package boundaries and the CLI error boundary."""

import subprocess
import sys
from pathlib import Path


def test_engine_imports_no_ui():
    code = "import sys, hpt4m, hpt4m.sources; assert 'viser' not in sys.modules, 'hpt4m imported viser'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_engine_imports_nothing_from_app_nor_training():
    """The engine and its runtime stages (OOI stage included) load no viser, nothing from the workbench (app/),
    and not the OOI training package."""
    code = ("import sys, hpt4m, hpt4m.sources, hpt4m.engine, hpt4m.ooi.stage, hpt4m.evaluation.search\n"
            "bad = [m for m in sys.modules if m == 'viser' or m.startswith(('viser.', 'hpt4m_app', 'hpt4m.ooi.training'))]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_workbench_state_needs_no_browser():
    """hpt4m_app.state (live parameters, playback, views, ...) imports no viser, so its tests run without a browser."""
    code = ("import sys, pkgutil, importlib, hpt4m_app.state\n"
            "for m in pkgutil.iter_modules(hpt4m_app.state.__path__): importlib.import_module('hpt4m_app.state.' + m.name)\n"
            "assert 'viser' not in sys.modules, 'hpt4m_app.state imported viser'\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_errors_are_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "info", str(tmp_path / "missing")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "no such file or folder" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_unknown_scheme():
    r = subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "info", "warp:drive"], capture_output=True, text=True)
    assert r.returncode == 2 and "unknown source scheme" in r.stderr


def test_tests_do_not_shadow_the_project_packages():
    # tests/app, tests/sources and tests/tracking are packages under tests/, so during a test run `hpt4m_app`
    # (the app/ folder), `hpt4m` and their subpackages must still resolve to the project, not to the test folders
    import hpt4m_app
    import hpt4m_app.commands
    import hpt4m.sources
    import hpt4m.tracking

    from tests.paths import REPO

    assert Path(hpt4m_app.__file__).resolve().parent == REPO / "app"
    assert Path(hpt4m_app.commands.__file__).resolve().parent == REPO / "app" / "commands"
    assert Path(hpt4m.sources.__file__).resolve().parent == REPO / "hpt4m" / "sources"
    assert Path(hpt4m.tracking.__file__).resolve().parent == REPO / "hpt4m" / "tracking"


def test_no_engine_function_runs_past_80_lines():
    # a stage reads at once when its steps do: a function over 80 lines is split, or says why next to its def
    # with a comment containing "long:"
    import ast

    from tests.paths import REPO

    too_long = []
    for path in sorted((REPO / "hpt4m").rglob("*.py")):
        text = path.read_text()
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 80:
                if "long:" not in lines[node.lineno - 2]:
                    too_long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name}")
    assert not too_long, "split these: " + ", ".join(too_long)
