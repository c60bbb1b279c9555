"""`python -m hpt4m_app.settings`: --help and --check write nothing; the file in the repository is up to date."""

import subprocess
import sys

import pytest

from hpt4m.config import DEFAULT_CONFIG
from hpt4m_app.settings import main


def test_help_and_check_write_nothing(capsys):
    before = DEFAULT_CONFIG.stat().st_mtime_ns
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0 and "Regenerate configs/default.yaml" in capsys.readouterr().out
    assert main(["--check"]) == 0 and "up to date" in capsys.readouterr().out
    assert DEFAULT_CONFIG.stat().st_mtime_ns == before


def test_the_module_runs_with_check():
    out = subprocess.run([sys.executable, "-m", "hpt4m_app.settings", "--check"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and "up to date" in out.stdout
