"""Occlusion strategies by name: the one place their names are declared.

The config schema (`thermal.occlusion`), `eval thermal --occlusion`, `bench --occlusion` and the thermal
evaluation all read `occlusion_names()`, so a strategy registered here, also at run time, is accepted everywhere.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

from ...errors import ConfigError

if TYPE_CHECKING:
    from ...config import CameraConfig, ThermalConfig
    from .base import OcclusionStrategy

OcclusionFactory = Callable[["ThermalConfig", "CameraConfig"], "OcclusionStrategy"]

_FACTORIES: dict[str, OcclusionFactory] = {}  # in registration order: the built-ins first, the default first of all


def register_occlusion(name: str, factory: OcclusionFactory, *, replace: bool = False) -> None:
    """Make `factory(thermal_cfg, camera_cfg) -> OcclusionStrategy` available as thermal.occlusion: NAME."""
    if not isinstance(name, str) or not name or name != name.strip():
        raise ConfigError(f"occlusion option name must be a non-empty string without surrounding blanks, got {name!r}")
    if not callable(factory):
        raise ConfigError(f"occlusion option {name!r}: the factory must be callable, got {type(factory).__name__}")
    if name in _FACTORIES and not replace:
        raise ConfigError(f"occlusion option {name!r} is already registered (pass replace=True to override it)")
    _FACTORIES[name] = factory


def unregister_occlusion(name: str) -> None:
    """Remove a registered option (e.g. one a test added)."""
    if name not in _FACTORIES:
        raise ConfigError(f"occlusion option {name!r} is not registered; the options are: {', '.join(_FACTORIES)}")
    del _FACTORIES[name]


def occlusion_names() -> tuple[str, ...]:
    """The registered option names, in registration order (the built-ins: visibility, nearest-blob, none)."""
    return tuple(_FACTORIES)


def make_occlusion(name: str, cfg: "ThermalConfig", camera: "CameraConfig") -> "OcclusionStrategy":
    """Build the strategy registered as `name`; an unknown name is a ConfigError listing the options."""
    factory = _FACTORIES.get(name)
    if factory is None:
        raise ConfigError(f"thermal.occlusion: unknown occlusion option {name!r}; "
                          f"the options are: {', '.join(_FACTORIES) or 'none registered'}")
    return factory(cfg, camera)
