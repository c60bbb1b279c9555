"""Occlusion strategies by name: the one place their names are declared.

The config schema (`thermal.occlusion`), `eval thermal --occlusion`, `bench --occlusion` and the thermal
evaluation all read `occlusion_names()`, so a strategy registered here, also at run time, is accepted everywhere.
The built-ins are references, imported when first built: naming them imports no strategy. Registering a name again
follows hpt4m.registry's rule: the same factory is a no-op, another raises ConfigError unless replace=True.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Union

from ...errors import ConfigError
from ...registry import Registry

if TYPE_CHECKING:
    from ...config import CameraConfig, ThermalConfig
    from .base import OcclusionStrategy

OcclusionFactory = Callable[["ThermalConfig", "CameraConfig"], "OcclusionStrategy"]


def _check_factory(name: str, factory: object) -> None:
    if not callable(factory):
        raise ConfigError(f"occlusion option {name!r}: the factory must be callable, got {type(factory).__name__}")


OCCLUSIONS: Registry[OcclusionFactory] = Registry("occlusion option", check_target=_check_factory)
# the built-ins, the default first: occlusion_names() lists them in this order
OCCLUSIONS.register("visibility", "hpt4m.thermal.occlusion.visibility:VisibilityOcclusion")
OCCLUSIONS.register("nearest-blob", "hpt4m.thermal.occlusion.nearest_blob:NearestBlobOcclusion")
OCCLUSIONS.register("none", "hpt4m.thermal.occlusion.none:NoOcclusion")


def register_occlusion(name: str, factory: Union[OcclusionFactory, str], *, replace: bool = False) -> None:
    """Make `factory(thermal_cfg, camera_cfg) -> OcclusionStrategy` (or a "module:attr" reference to it) available
    as thermal.occlusion: NAME."""
    OCCLUSIONS.register(name, factory, replace=replace)


def unregister_occlusion(name: str) -> None:
    """Remove a registered option (e.g. one a test added); an unknown name is a ConfigError listing the options."""
    if name not in OCCLUSIONS:
        raise ConfigError(f"occlusion option {name!r} is not registered; the options are: {', '.join(OCCLUSIONS.names())}")
    OCCLUSIONS.unregister(name)


def occlusion_names() -> tuple[str, ...]:
    """The registered option names, in registration order (the built-ins: visibility, nearest-blob, none)."""
    return OCCLUSIONS.names()


def make_occlusion(name: str, cfg: "ThermalConfig", camera: "CameraConfig") -> "OcclusionStrategy":
    """Build the strategy registered as `name`; an unknown name is a ConfigError listing the options."""
    if name not in OCCLUSIONS:
        raise ConfigError(f"thermal.occlusion: unknown occlusion option {name!r}; "
                          f"the options are: {', '.join(OCCLUSIONS.names()) or 'none registered'}")
    return OCCLUSIONS.get(name)(cfg, camera)
