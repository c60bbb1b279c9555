"""Package attributes that import their module on first use (PEP 562 module __getattr__), so that importing a
package loads nothing heavy: `hpt4m.config.load_config()` loads no Open3D, no OpenCV and no tracker."""

from __future__ import annotations

import importlib
from typing import Any, Callable


def lazy_attributes(package: str, where: dict[str, str], namespace: dict[str, Any]) -> tuple[Callable[[str], Any],
                                                                                            Callable[[], list[str]]]:
    """The (__getattr__, __dir__) pair of a module whose names `where` maps to the module, relative to `package`,
    that defines each; a name is imported once, then kept in `namespace` (the module's globals())."""
    def __getattr__(name: str) -> Any:
        if name in where:
            value = getattr(importlib.import_module(f"{package}.{where[name]}"), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {namespace.get('__name__', package)!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
