"""Live parameters: the schema's metadata of one tunable, and the one lock-protected place where changes go."""

from __future__ import annotations

import copy
import dataclasses
import threading
from dataclasses import dataclass
from typing import Any, Callable, Optional

from hpt4m.config import field_choices, get_path, resolve_path, set_path

from hpt4m_app.settings import AppConfig


@dataclass(frozen=True)
class ParamSpec:
    """One tunable as the config schema declares it."""

    path: str  # "thermal.heat_rate"
    doc: str
    unit: str
    min: Any
    max: Any
    choices: Optional[tuple]
    default: Any


def param_spec(path: str, config: Any = None) -> ParamSpec:
    """Metadata of config field `path` ("section.name", any depth), read from the dataclass field's param(...)."""
    obj, name = resolve_path(config if config is not None else AppConfig(), path)
    f = next(f for f in dataclasses.fields(obj) if f.name == name)
    m = f.metadata
    return ParamSpec(path, m.get("doc", ""), m.get("unit", ""), m.get("min"), m.get("max"), field_choices(f),
                     getattr(obj, name))


class LiveParams:
    """The one lock-protected place where live parameter changes go.

    GUI callbacks (any thread) call set(); the engine thread calls take_pending() each frame and applies
    what changed before the next frame; listeners (the panels of every client) hear each accepted change.
    Values are validated here, once (config.set_path), so a bad value never reaches the engine, which
    applies them as they are (Engine.apply_params).
    """

    def __init__(self, config: Any) -> None:
        self._config = copy.deepcopy(config)
        self._lock = threading.Lock()
        self._pending: dict[str, Any] = {}
        self._listeners: list[Callable[[str, Any], None]] = []
        self.version = 0

    def get(self, path: str) -> Any:
        with self._lock:
            return get_path(self._config, path)

    def set(self, path: str, value: Any) -> bool:
        """Validate and store; returns True when the value changed. Raises ConfigError when out of range."""
        with self._lock:
            old = get_path(self._config, path)
            value = set_path(self._config, path, value)
            if value == old:
                return False
            self._pending[path] = value
            self.version += 1
            listeners = list(self._listeners)
        for cb in listeners:
            cb(path, value)
        return True

    def take_pending(self) -> dict[str, Any]:
        """Changes since the last call (path -> value), emptied."""
        with self._lock:
            out, self._pending = self._pending, {}
            return out

    def on_change(self, cb: Callable[[str, Any], None]) -> Callable[[], None]:
        """Call cb(path, value) after every accepted change; returns the function that stops it (a page gone)."""
        with self._lock:
            self._listeners.append(cb)

        def remove() -> None:
            with self._lock:
                if cb in self._listeners:
                    self._listeners.remove(cb)
        return remove

    def config(self) -> Any:
        """A copy of the whole current configuration."""
        with self._lock:
            return copy.deepcopy(self._config)
