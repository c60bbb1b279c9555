"""Where the shipped files are: configs/ (the defaults and the scenes) and static/ (models, their cards and
licences, the simulator's face textures).

Both are package data, `hpt4m.configs` and `hpt4m.static` (setup.py), read through importlib.resources: in a
checkout with the editable install they are the repository's folders, in an installed wheel the copies inside
site-packages/hpt4m/. Nothing here depends on the working folder or on where the checkout lies. (Each folder has
an __init__.py: setuptools' editable install finds no namespace package nested in a regular one.)
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from .errors import HPT4MError


def package_data_dir(package: str) -> Path:
    """The folder of a data package, as a filesystem path (the wheel installs unzipped)."""
    try:
        return Path(str(files(package)))
    except ModuleNotFoundError:
        raise HPT4MError(f"{package}: the shipped files are missing from this installation; reinstall hpt4m") from None


CONFIG_DIR = package_data_dir("hpt4m.configs")
DEFAULT_CONFIG = CONFIG_DIR / "default.yaml"
SCENES_DIR = CONFIG_DIR / "scenes"
STATIC_DIR = package_data_dir("hpt4m.static")
