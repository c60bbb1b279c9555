"""Output writers ("exporters"), looked up by name: `process`, the workbench snapshot and the evaluations write through them.

Built-in exporters (the files `process` writes by default, in this order):
  frames        frames.csv        per-frame pose, tracker reason, map and ROI counts, stage timings
  thermal-ply   thermal.ply       every voxel of the final map with its colour and heat (read back with read_ply)
  rois          rois/             ROI crops every Nth frame (option every, default 30) and at the last frame
  overlay       overlay_last.png  the last frame with the heat and ROI boxes
  config        config.yaml       the resolved configuration
  instances     instances.csv     the OOI instance table (when the OOI stage runs)
  events        events.jsonl      the OOI events (when the OOI stage runs)
  attention     attention.csv     the attention trace the metrics and the report read (+ trial.json, camera_last.png,
                                  thermal_peak.ply)
  summary       summary.json      the run in one object, with every writer's files; closed last
Shipped, on request (--export NAME[=PATH]):
  mcap          trial.mcap        the trial with Foxglove's well-known schemas (foxglove-sdk)
  video         trial.mp4         the camera view with the heat, pose axes, gaze, ROI boxes and OOI labels
  report        report.html       the trial report (closed after summary.json, which it reads)
A new writer is one module with an Exporter subclass (see base.py) decorated with @register_exporter: a shipped
one is listed in _BUILTIN_MODULES below, any other registers when its module is imported (e.g. from a test).
`process --export NAME[=PATH]` runs it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Iterable, Mapping, Optional, Union

from ..errors import ConfigError
from .base import ExportContext, Exporter

__all__ = ["ExportContext", "Exporter", "DEFAULT_EXPORTERS", "register_exporter", "exporter_names", "get_exporter",
           "make_exporters", "close_exporters", "parse_export_spec"]

DEFAULT_EXPORTERS = ("frames", "thermal-ply", "rois", "overlay", "config", "instances", "events", "attention",
                     "summary")

_EXPORTERS: dict[str, type[Exporter]] = {}
# The modules of the shipped writers, imported on first use; a new shipped writer adds its module here. (A writer
# with an optional dependency imports it in __init__ and raises DependencyError, so the others still load.)
_BUILTIN_MODULES = ("frames_csv", "ply", "roi_crops", "overlay_png", "config_yaml", "instances_csv", "events_jsonl",
                    "summary_json", "trace", "mcap", "video", "report_html")
_LOADED = False


def register_exporter(cls: type[Exporter]) -> type[Exporter]:
    """Offer `cls` under cls.name (usable as a class decorator). Another class under a taken name is a ConfigError."""
    if not (isinstance(cls, type) and issubclass(cls, Exporter)) or not cls.name:
        raise ConfigError(f"{cls!r}: an exporter is an Exporter subclass with a non-empty `name`")
    old = _EXPORTERS.get(cls.name)
    same = old is not None and (old.__module__, old.__qualname__) == (cls.__module__, cls.__qualname__)
    if old is not None and not same:  # the same class again (a re-imported module) replaces itself
        raise ConfigError(f"exporter name {cls.name!r} is taken by {old.__module__}.{old.__qualname__}")
    _EXPORTERS[cls.name] = cls
    return cls


def _load_builtin() -> None:
    # Imported on first use, not with the package: the writers pull in OpenCV and the thermal map. (A flag, not
    # "registry empty": importing one writer module directly registers only that writer.)
    import importlib

    global _LOADED
    _LOADED = True
    for mod in _BUILTIN_MODULES:
        importlib.import_module(f"{__name__}.{mod}")  # each module registers its writer on import


def exporter_names() -> list[str]:
    """Every registered exporter: the built-ins in their default order, then the others by name."""
    if not _LOADED:
        _load_builtin()
    return [n for n in DEFAULT_EXPORTERS if n in _EXPORTERS] + sorted(set(_EXPORTERS) - set(DEFAULT_EXPORTERS))


def get_exporter(name: str) -> type[Exporter]:
    if not _LOADED:
        _load_builtin()
    if name not in _EXPORTERS:
        raise ConfigError(f"unknown exporter {name!r}; known: {', '.join(exporter_names())}")
    return _EXPORTERS[name]


def parse_export_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """'NAME' or 'NAME=PATH' (the --export syntax) -> (name, options); PATH becomes options["path"]."""
    name, sep, path = spec.partition("=")
    name = name.strip()
    if not name or (sep and not path.strip()):
        raise ConfigError(f"--export {spec!r}: expected NAME or NAME=PATH")
    get_exporter(name)  # an unknown name fails here, before the run starts
    return name, ({"path": path.strip()} if sep else {})


def make_exporters(names: Iterable[str], ctx: Union[ExportContext, Callable[[str], ExportContext]],
                   options: Optional[Mapping[str, Mapping[str, Any]]] = None) -> list[Exporter]:
    """Build the named exporters in order (a name given twice is built once). Each gets its own context: `ctx`
    with options[name] as its options, or ctx_factory(name) when `ctx` is a callable. Writers that close last
    (the summary) are moved to the end."""
    options = options or {}
    built: list[Exporter] = []
    for name in dict.fromkeys(names):
        cls = get_exporter(name)
        base = ctx(name) if callable(ctx) else ctx
        own = {**base.options, **options.get(name, {})}
        built.append(cls(dataclasses.replace(base, options=own)))
    return [e for e in built if not e.closes_last] + [e for e in built if e.closes_last]


def close_exporters(exporters: Iterable[Exporter], summary: Optional[dict] = None) -> dict:
    """Close each exporter in order, gathering the files they wrote into summary["files"]; returns the summary.
    Writers with closes_last see the files of all the others."""
    summary = {"files": []} if summary is None else summary
    summary.setdefault("files", [])
    exporters = list(exporters)
    for e in [e for e in exporters if not e.closes_last] + [e for e in exporters if e.closes_last]:
        summary["files"] = summary.get("files", []) + [f for f in e.close(summary) if f not in summary.get("files", [])]
    return summary
