"""Head pose tracking behind one interface, with trackers registered by name (config tracker.kind).

    tracker = make_tracker(config.tracker)   # the tracker tracker.kind names
    result = tracker.update(frame)           # TrackResult: pose (HeadPose) or None with result.reason
    tracker.reset()                          # after a seek or a new source

A new tracker is one module that calls, on import,
    register_tracker("NAME", factory, config_cls)   # factory(tracker_cfg) -> Tracker; config_cls: a
                                                    # dataclass of param(...) fields -> tracker.NAME.*
and finds its settings with tracker_cfg.section("NAME") (the shared ones: tracker_cfg.filter, .limits).
The registry is the one place tracker names live: config validation of tracker.kind, the
`eval tracking --tracker` choices and the workbench's tracker choice read tracker_names().

Built-in: helmet (the orange six-ball helmet; modules masks, balls, iris, lift, constellation,
evidence, helmet) and aruco (markers); filter (One-Euro) is shared, debug draws overlays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

from ..config import TrackerConfig
from ..errors import ConfigError
from .base import Tracker

__all__ = ["Tracker", "make_tracker", "register_tracker", "unregister_tracker", "tracker_names", "tracker_config_class"]


@dataclass(frozen=True)
class _Entry:
    factory: Callable[[TrackerConfig], Tracker]
    config_cls: Optional[type]


_TRACKERS: dict[str, _Entry] = {}
BUILTIN_TRACKERS = ("helmet", "aruco")  # modules of this package that register a tracker on import (a built-in
# whose config class is not a TrackerConfig field still gets its section into configs/default.yaml)
_LOADED = False


def register_tracker(name: str, factory: Callable[[TrackerConfig], Tracker], config_cls: Optional[type] = None) -> None:
    """Offer tracker `name`: factory(tracker_cfg) builds it; config_cls (a dataclass with param(...) fields,
    or None) is its section tracker.NAME, validated like every config section. Registering a name again
    replaces it."""
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise ConfigError(f"tracker name {name!r}: use letters, digits, '_' or '-'")
    if name in ("kind", "filter", "limits"):
        raise ConfigError(f"tracker name {name!r} is taken by a shared tracker setting")
    _TRACKERS[name] = _Entry(factory, config_cls)


def unregister_tracker(name: str) -> None:
    """Withdraw tracker `name` (a plugin unloaded, a test's toy tracker); unknown names are ignored."""
    _TRACKERS.pop(name, None)


def _load_builtin() -> None:
    # A flag, not "registry empty": a test may register its own tracker before the built-ins load.
    import importlib

    global _LOADED
    _LOADED = True
    for mod in BUILTIN_TRACKERS:
        importlib.import_module(f"{__name__}.{mod}")


def tracker_names() -> tuple[str, ...]:
    """Every registered tracker name, built-ins first."""
    if not _LOADED:
        _load_builtin()
    return tuple(n for n in BUILTIN_TRACKERS if n in _TRACKERS) + tuple(n for n in _TRACKERS if n not in BUILTIN_TRACKERS)


def tracker_config_class(name: str) -> Optional[type]:
    """The config dataclass tracker `name` registered (None: none, or no such tracker)."""
    if not _LOADED:
        _load_builtin()
    entry = _TRACKERS.get(name)
    return None if entry is None else entry.config_cls


def make_tracker(cfg: TrackerConfig) -> Tracker:
    """The tracker cfg.kind names, built from the tracker config (its own section: cfg.section(kind))."""
    if not _LOADED:
        _load_builtin()
    entry = _TRACKERS.get(cfg.kind)
    if entry is None:
        raise ConfigError(f"tracker.kind: {cfg.kind!r} is not a registered tracker; registered: {', '.join(tracker_names())}")
    return entry.factory(cfg)
