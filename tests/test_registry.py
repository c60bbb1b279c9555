"""The one registry class (hpt4m/registry.py) and its one rule for a second registration of a name, in each of the
four registries: sources, trackers, occlusion options, exporters. Names are listed without importing anything."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hpt4m.errors import ConfigError
from hpt4m.registry import Registry, RegistryError, resolve_ref


def _twice(x):
    return 2 * x


def _thrice(x):
    return 3 * x


def test_a_reference_resolves_on_first_use_and_names_are_listed_without_it():
    reg: Registry = Registry("thing")
    reg.register("json", "json:dumps")
    reg.register("missing", "hpt4m.no_such_module:thing")  # listed, never imported until used
    assert reg.names() == ("json", "missing") and "missing" in reg and len(reg) == 2
    import json

    assert reg.get("json") is json.dumps
    with pytest.raises(ModuleNotFoundError):
        reg.get("missing")
    with pytest.raises(RegistryError, match=r"unknown thing 'nope'; registered: json, missing"):
        reg.get("nope")
    assert issubclass(RegistryError, ConfigError)  # the CLI prints it as one line
    with pytest.raises(RegistryError, match="'package.module:attr'"):
        resolve_ref("json")


def test_the_rule_same_target_is_a_no_op_another_raises_unless_replace():
    reg: Registry = Registry("thing")
    reg.register("f", _twice, probe=_thrice)
    reg.register("f", _twice, probe=_thrice)  # the same: a no-op
    reg.register("f", f"{__name__}:_twice", probe=f"{__name__}:_thrice")  # references to the same objects: a no-op
    with pytest.raises(RegistryError, match=r"thing 'f' is already registered as .*_twice \(pass replace=True"):
        reg.register("f", _thrice, probe=_thrice)
    with pytest.raises(RegistryError, match="already registered"):
        reg.register("f", _twice, probe=_twice)  # another extra is another registration
    reg.register("f", _thrice, replace=True)
    assert reg.get("f") is _thrice and reg.extra("f", "probe") is None and not reg.has_extra("f", "probe")
    reg.register("r", "json:dumps")
    reg.register("r", "json:dumps")
    with pytest.raises(RegistryError, match="already registered as json:dumps"):
        reg.register("r", "json:loads")
    reg.unregister("r")
    with pytest.raises(RegistryError, match="not registered"):
        reg.unregister("r")
    reg.unregister("r", missing_ok=True)
    for bad in ("", " x", None):
        with pytest.raises(RegistryError, match="non-empty string"):
            reg.register(bad, _twice)


def test_sources_follow_the_rule():
    from hpt4m.sources import SCHEMES, register_path_kind, register_scheme
    from hpt4m.sources.synthetic import _is_scene_file, open_scene_file, open_synthetic

    register_scheme("synthetic", open_synthetic)  # the built-in's own opener: a no-op (was: silently added)
    register_path_kind("scene", _is_scene_file, open_scene_file)
    with pytest.raises(ConfigError, match="source scheme 'synthetic' is already registered"):
        register_scheme("synthetic", open_scene_file)
    with pytest.raises(ConfigError, match="source path kind 'scene' is already registered"):
        register_path_kind("scene", lambda p: False, open_scene_file)
    assert SCHEMES.names()[:3] == ("synthetic", "openni2", "realsense")


def test_listing_every_registry_imports_no_implementation():
    code = """
import sys
from hpt4m.sources import SCHEMES, PATH_KINDS
from hpt4m.tracking import tracker_names
from hpt4m.thermal.occlusion.registry import occlusion_names
from hpt4m.export import exporter_names
print(SCHEMES.names(), PATH_KINDS.names(), tracker_names(), occlusion_names(), exporter_names())
heavy = [m for m in sys.modules if m in ("open3d", "cv2", "onnxruntime") or m.startswith(("hpt4m.tracking.helmet",
         "hpt4m.tracking.aruco", "hpt4m.tracking.face.tracker", "hpt4m.sources.synthetic", "hpt4m.export.ply",
         "hpt4m.thermal.map"))]
assert not heavy, heavy
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "'helmet', 'aruco', 'face'" in out.stdout and "'visibility', 'nearest-blob', 'none'" in out.stdout
