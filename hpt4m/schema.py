"""The config schema's machinery: fields with docs and ranges, checks, dotted paths, building from YAML, and the YAML
generator. The sections themselves are hpt4m/config.py (the engine) and hpt4m_app/settings.py (the workbench).

A field is declared with `param(...)`, which records its doc, unit and allowed range, so that a bad file fails with
the file, the key and what is allowed. A schema dataclass may have two hooks, both used by the tracker section:
`moved_place(key, value)` (where an old key lives now) and `_unknown_key(key, value, where)` (a key that is not a
field: the section of a tracker registered at run time); and `extra_sections()` (such sections, for saving).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types as _pytypes
import typing
from dataclasses import field
from pathlib import Path
from typing import Any, Optional, Union

import yaml

from .errors import ConfigError

__all__ = ["param", "field_choices", "check_field", "resolve_path", "get_path", "set_path", "build_section", "read_yaml",
           "to_dict", "save_config", "yaml_text"]


def param(default: Any, doc: str, *, min: Any = None, max: Any = None, choices: Any = None, unit: str = "") -> Any:
    """A config field with its documentation and allowed values.

    choices: the allowed values, or a function giving them (read when checked: a registry's names).
    """
    if choices and not callable(choices):
        choices = tuple(choices)
    meta = {"doc": doc, "min": min, "max": max, "choices": choices or None, "unit": unit}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


def field_choices(f: "dataclasses.Field") -> Optional[tuple]:
    """The allowed values of a config field (None: any), calling a choices function of param(...)."""
    choices = f.metadata.get("choices") if f.metadata else None
    return tuple(choices()) if callable(choices) else choices



def _check_value(value: Any, tp: Any, where: str) -> Any:
    """Coerce/validate one YAML value against a type annotation; raise ConfigError naming `where`."""
    origin = typing.get_origin(tp)
    if origin in (Union, _pytypes.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _check_value(value, a, where)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(errors[0] if errors else f"{where}: bad value {value!r}")
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        if not math.isfinite(value):  # NaN passes every range check (it compares false), inf only sometimes
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if origin is list or tp is list:
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        (item_tp,) = typing.get_args(tp) or (Any,)
        return [_check_value(v, item_tp, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict or tp is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, where)
    return value


def check_field(cls: type, name: str, value: Any, where: str = "") -> Any:
    """Validate `value` for field `name` of dataclass `cls` (type, range, choices); return it coerced.

    Used by the loader and by set_path (a parameter set at run time).
    """
    where = where or f"{cls.__name__}.{name}"
    moved = getattr(cls, "moved_place", None)  # an old key of a reorganised section: say where it went
    if moved is not None and moved(name, value):
        raise ConfigError(f"{where}: this key moved to {moved(name, value)}")
    hints = typing.get_type_hints(cls)
    f = {f.name: f for f in dataclasses.fields(cls)}.get(name)
    if f is None:
        allowed = ", ".join(x.name for x in dataclasses.fields(cls))
        raise ConfigError(f"{where}: unknown key; allowed keys are: {allowed}")
    value = _check_value(value, hints[name], where)
    m = f.metadata
    if value is not None and m:
        unit = f" {m['unit']}" if m.get("unit") else ""
        choices = field_choices(f)
        if choices is not None and value not in choices:
            raise ConfigError(f"{where}: {value!r} is not one of {', '.join(map(str, choices))}")
        if m.get("min") is not None and value < m["min"]:
            raise ConfigError(f"{where}: {value}{unit} is below the minimum {m['min']}{unit} (allowed {m['min']}..{m.get('max')})")
        if m.get("max") is not None and value > m["max"]:
            raise ConfigError(f"{where}: {value}{unit} is above the maximum {m['max']}{unit} (allowed {m.get('min')}..{m['max']})")
    return value


def resolve_path(cfg: Any, path: str, value: Any = None) -> tuple[Any, str]:
    """The dataclass that holds the last name of dotted `path` ("thermal.heat_rate", "tracker.helmet.iris"),
    and that name; any depth. ConfigError names what exists where the path goes wrong (and where an old key
    moved, which may depend on the `value` being set)."""
    *parents, name = path.split(".")
    if not parents or not all(parents) or not name:
        raise ConfigError(f"{path}: expected SECTION.KEY, e.g. thermal.heat_rate")
    obj, where = cfg, ""
    for p in parents:
        if hasattr(obj, "section_names"):  # a section whose sub-sections are registered at run time (tracker)
            sections = list(obj.section_names())
        else:
            sections = [f.name for f in dataclasses.fields(obj) if dataclasses.is_dataclass(getattr(obj, f.name))]
        if p not in sections:
            raise ConfigError(f"{path}: unknown section '{p}'; {where or 'the top level'} has sections: "
                              f"{', '.join(sections) or '(none)'}")
        obj, where = obj.section(p) if hasattr(obj, "section_names") else getattr(obj, p), f"{where}.{p}" if where else p
    keys = [f.name for f in dataclasses.fields(obj)]
    moved = getattr(type(obj), "moved_place", None)  # an old key of a reorganised section: say where it went
    if moved is not None and moved(name, value):
        raise ConfigError(f"{path}: this key moved to {moved(name, value)}")
    if name not in keys:
        raise ConfigError(f"{path}: unknown key; {where} has keys: {', '.join(keys)}")
    if dataclasses.is_dataclass(getattr(obj, name)):
        raise ConfigError(f"{path}: a section, not a parameter; name one of its keys ({path}.KEY)")
    return obj, name


def get_path(cfg: Any, path: str) -> Any:
    """The value of parameter `path` ("thermal.heat_rate") in config `cfg`."""
    obj, name = resolve_path(cfg, path)
    return getattr(obj, name)


def set_path(cfg: Any, path: str, value: Any, *, check: bool = True) -> Any:
    """Set parameter `path` in `cfg`, validated like the config files (check_field); returns the value coerced.

    check=False only for a value a set_path call has already validated and coerced (the workbench validates
    a slider change once, in its LiveParams, and hands the result to the engine).
    """
    obj, name = resolve_path(cfg, path, value)
    if check:
        value = check_field(type(obj), name, value, path)
    setattr(obj, name, value)
    return value


def _build(cls: type, data: Any, where: str, base: Any = None) -> Any:
    """Build dataclass `cls` from a mapping, starting from `base` (or defaults), rejecting unknown keys."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where or 'top level'}: expected a mapping of keys, got {type(data).__name__} {data!r}")
    obj = base if base is not None else cls()
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key, value in data.items():
        key_where = f"{where}.{key}" if where else str(key)
        moved = getattr(cls, "moved_place", None)  # an old key of a reorganised section: say where it went
        if moved is not None and moved(key, value):
            raise ConfigError(f"{key_where}: this key moved to {moved(key, value)}")
        if key not in names and hasattr(obj, "_unknown_key"):
            # a section with keys beyond its fields (tracker: the sections of registered trackers)
            obj._unknown_key(key, value, key_where)
            continue
        if key not in names:
            raise ConfigError(f"{key_where}: unknown key; allowed keys are: {', '.join(sorted(names))}")
        tp = hints[key]
        if dataclasses.is_dataclass(tp) and isinstance(value, dict):
            setattr(obj, key, _build(tp, value, key_where, base=getattr(obj, key)))
        else:
            setattr(obj, key, check_field(cls, key, value, key_where))
    return obj


def _read_yaml(path: Path) -> Any:
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ConfigError(f"{path}: config file not found") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read config file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {e.start} is {e.object[e.start:e.start + 1]!r}); "
                          "a config is YAML text") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"{path}: malformed YAML{at}: {problem}") from None


def build_section(cls: type, data: Any, where: str = "") -> Any:
    """Build any schema dataclass (e.g. a simulator scene) from parsed YAML data, with the same checks."""
    return _build(cls, data, where)


def read_yaml(path: Union[str, Path]) -> Any:
    """yaml.safe_load of a file, with ConfigError naming the file on any problem."""
    return _read_yaml(Path(path))


def to_dict(obj: Any) -> Any:
    """Plain-data (YAML-safe) view of a config dataclass."""
    if dataclasses.is_dataclass(obj):
        out = {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
        if hasattr(obj, "extra_sections"):  # and the sections of registered trackers: a saved config is whole
            out.update({name: to_dict(sec) for name, sec in obj.extra_sections().items()})
        return out
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def save_config(cfg: Any, path: Union[str, Path]) -> None:
    """Write the resolved config as plain YAML (no Python tags); load_config(path) reads it back."""
    Path(path).write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))




def yaml_text(root: Any, header: list[str]) -> str:
    """A config file generated from the schema instance `root` (its defaults): every key, with its doc, unit and
    range as comments, under the comment lines `header`. Sections that are not fields (extra_sections(builtin_only=True):
    the built-in trackers, whose config classes live beside them) follow the fields of their parent."""
    lines = [*header, ""]

    def emit(obj: Any, indent: int) -> None:
        pad = "  " * indent
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if dataclasses.is_dataclass(v):
                lines.append(f"{pad}{f.name}:  # {type(v).__doc__.strip().splitlines()[0]}")
                emit(v, indent + 1)
                if indent == 0:
                    lines.append("")
                continue
            m = f.metadata
            rng = ""
            if field_choices(f):
                rng = f" [{' | '.join(map(str, field_choices(f)))}]"
            elif m.get("min") is not None or m.get("max") is not None:
                rng = f" [{m.get('min')}..{m.get('max')}]"
            unit = f" ({m['unit']})" if m.get("unit") else ""
            dumped = yaml.safe_dump({f.name: to_dict(v)}, default_flow_style=True, width=10_000).strip()[1:-1]
            lines.append(f"{pad}{dumped}  # {m.get('doc', '')}{unit}{rng}")
        if hasattr(obj, "extra_sections"):
            for name, sec in obj.extra_sections(builtin_only=True).items():
                lines.append(f"{pad}{name}:  # {type(sec).__doc__.strip().splitlines()[0]}")
                emit(sec, indent + 1)

    emit(root, 0)
    return "\n".join(lines).rstrip() + "\n"
