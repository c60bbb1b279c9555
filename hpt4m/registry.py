"""Registries of named plugins (sources, trackers, occlusion options, exporters): a table of names, not a pile of imports.

    TRACKERS = Registry("tracker")
    TRACKERS.register("helmet", "hpt4m.tracking.helmet:HelmetTracker", config="hpt4m.tracking.helmet_config:HelmetTrackerConfig")
    TRACKERS.names()            # ("helmet", ...): imports nothing
    TRACKERS.get("helmet")      # imports hpt4m.tracking.helmet, once, and returns HelmetTracker
    TRACKERS.extra("helmet", "config")   # imports only the light config module

An entry is a target and optional named extras (a tracker's config class, a path kind's probe). Each may be the
object itself or a "module:attr" reference, resolved on first use; listing names or checking a config imports
nothing.

The rule for a second registration of a name, the same in every registry:
  - the same target (and extras) again is a no-op: the object a reference names, or the same class defined again by
    a re-imported module, counts as the same (a built-in module may register itself on import);
  - a different target raises RegistryError (a ConfigError, so the CLI prints one line) unless replace=True.
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Generic, Iterator, Optional, TypeVar

from .errors import ConfigError

T = TypeVar("T")

__all__ = ["Registry", "RegistryError", "resolve_ref"]


class RegistryError(ConfigError):
    """A name registered twice with different targets, an unknown name, or a bad name."""


def resolve_ref(ref: str) -> Any:
    """The object a "package.module:attr" (attr may be dotted) reference names; imports the module."""
    module, sep, attr = ref.partition(":")
    if not sep or not module or not attr:
        raise RegistryError(f"{ref!r}: a reference is 'package.module:attr'")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _ref_of(obj: Any) -> Optional[str]:
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    return f"{module}:{qualname}" if module and qualname and "<" not in qualname else None


def _same(old: Any, new: Any) -> bool:
    """Whether two targets (objects or "module:attr" references) name the same thing, without importing anything."""
    if old is new:
        return True
    if isinstance(old, str) and isinstance(new, str):
        return old == new
    if isinstance(new, str):
        old, new = new, old
    if isinstance(old, str):  # a reference and an object
        if _ref_of(new) == old:
            return True
        module, _, attr = old.partition(":")
        mod = sys.modules.get(module)  # already imported (its module is registering itself): compare the object
        return mod is not None and "." not in attr and getattr(mod, attr, None) is new
    ref = _ref_of(old)  # the same class or function defined again (a re-imported module)
    return ref is not None and ref == _ref_of(new)


@dataclass
class _Entry:
    target: Any
    extras: dict[str, Any] = field(default_factory=dict)


class Registry(Generic[T]):
    """Named targets of one kind, in registration order; references resolved on first use.

    what: the kind of thing, for messages ("tracker", "occlusion option"). check_name(name) may raise to refuse a
    name (reserved words, odd characters); check_target(name, target) to refuse a target that is not a reference.
    """

    def __init__(self, what: str, *, check_name: Optional[Callable[[str], None]] = None,
                 check_target: Optional[Callable[[str, Any], None]] = None) -> None:
        self.what = what
        self._check_name = check_name
        self._check_target = check_target
        self._entries: dict[str, _Entry] = {}

    # ------------------------------------------------------------ registering

    def register(self, name: str, target: Any, *, replace: bool = False, **extras: Any) -> None:
        """Offer `target` (an object or a "module:attr" reference) as `name`, with named extras (objects or
        references). The same target again is a no-op; a different one raises RegistryError unless replace=True."""
        if not isinstance(name, str) or not name or name != name.strip():
            raise RegistryError(f"{self.what} name must be a non-empty string without surrounding blanks, got {name!r}")
        if self._check_name is not None:
            self._check_name(name)
        if self._check_target is not None and not isinstance(target, str):
            self._check_target(name, target)
        old = self._entries.get(name)
        if old is not None and not replace:
            if _same(old.target, target) and set(old.extras) == set(extras) and all(
                    _same(old.extras[k], v) for k, v in extras.items()):
                return
            raise RegistryError(f"{self.what} {name!r} is already registered as {self._describe(old.target)} "
                                f"(pass replace=True to override it)")
        self._entries[name] = _Entry(target, dict(extras))

    def unregister(self, name: str, *, missing_ok: bool = False) -> None:
        """Withdraw `name` (a plugin unloaded, a test's toy); an unknown name raises unless missing_ok."""
        if name not in self._entries:
            if missing_ok:
                return
            raise RegistryError(f"{self.what} {name!r} is not registered; registered: {', '.join(self.names()) or 'none'}")
        del self._entries[name]

    # ------------------------------------------------------------ looking up (names import nothing)

    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order (the built-ins first)."""
        return tuple(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, name: str) -> T:
        """The target registered as `name`, imported on first use; RegistryError listing the names if unknown."""
        entry = self._entry(name)
        if isinstance(entry.target, str):
            entry.target = resolve_ref(entry.target)
        return entry.target

    def extra(self, name: str, key: str, default: Any = None) -> Any:
        """Extra `key` of `name` (e.g. a tracker's config class), resolving only that one; default if it has none."""
        entry = self._entry(name)
        value = entry.extras.get(key, default)
        if isinstance(value, str) and key in entry.extras:
            value = entry.extras[key] = resolve_ref(value)
        return value

    def has_extra(self, name: str, key: str) -> bool:
        """Whether `name` is registered with a (non-None) extra `key`; imports nothing."""
        entry = self._entries.get(name)
        return entry is not None and entry.extras.get(key) is not None

    def _entry(self, name: str) -> _Entry:
        entry = self._entries.get(name)
        if entry is None:
            raise RegistryError(f"unknown {self.what} {name!r}; registered: {', '.join(self.names()) or 'none'}")
        return entry

    @staticmethod
    def _describe(target: Any) -> str:
        return target if isinstance(target, str) else (_ref_of(target) or repr(target))
