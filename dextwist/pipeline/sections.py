"""Config sections as frozen dataclasses: one nested :func:`replace`, one reader (:func:`build`), and
the checks every section uses (a :class:`~dextwist.errors.ConfigError` naming the key and the value).

A section's nested sections are the fields whose type is a dataclass (read from the type hints, no
hand-kept map). Each field's value is checked against its type (bool, int, float: finite unless its
default is not, str, tables, 4x4 matrices for ``T_*``) when read and when replaced; ranges are checked
by the section itself (``__post_init__``, with :func:`check_range`). Renamed keys are read under their
old names (:data:`RENAMED`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np

from dextwist.errors import ConfigError

T = TypeVar("T")

# (section path, old key) → (section path, new key): keys that moved, still read under the old name
RENAMED: dict[tuple[str, str], tuple[str, str]] = {
    ("twist.grip", "arm_assist"): ("twist.fingers", "arm_assist"),
    ("twist.grip", "arm_deadband"): ("twist.fingers", "arm_deadband"),
    ("twist.grip", "release_time"): ("twist.fingers", "release_time"),
    ("twist.grip", "resume_from_retreat"): ("twist.fingers", "resume_from_retreat"),
    ("twist.grip", "ratchet_lift"): ("twist.ratchet", "lift"),
    ("twist.grip", "ratchet_dock"): ("twist.ratchet", "dock"),
    ("twist.grip", "ratchet_relief"): ("twist.ratchet", "relief"),
}


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def section_type(cls: type, name: str) -> type | None:
    """The dataclass type of field ``name`` of section ``cls`` (None: not a section)."""
    t = _hints(cls).get(name)
    return t if isinstance(t, type) and dataclasses.is_dataclass(t) else None


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _key(where: str, k: str) -> str:
    return f"{where}.{k}" if where else k


def check_value(cls: type, f: dataclasses.Field, v: Any, where: str) -> Any:
    """``v`` checked against the type of field ``f`` of ``cls`` (``where``: the section's path);
    returns it (4x4 matrices as float arrays)."""
    key = _key(where, f.name)
    t = _hints(cls).get(f.name)
    origin = typing.get_origin(t)
    if t is bool:
        if not isinstance(v, (bool, np.bool_)):
            raise ConfigError(f"{key} must be true or false, got {v!r}")
        return bool(v)
    if t is int:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise ConfigError(f"{key} must be an integer, got {v!r}")
        return v
    if t is float:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ConfigError(f"{key} must be a number, got {v!r}")
        default = _default(f)
        finite_default = isinstance(default, (int, float)) and math.isfinite(default)
        if not math.isfinite(v) and (finite_default or math.isnan(v)):
            raise ConfigError(f"{key} must be finite, got {v!r}")
        return v
    if t is str:
        if not isinstance(v, str):
            raise ConfigError(f"{key} must be a string, got {v!r}")
        return v
    if t is np.ndarray:
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{key} must be a matrix of numbers, got {v!r}") from None
        if f.name.startswith("T_") and arr.shape != (4, 4):
            raise ConfigError(f"{key} must be a 4x4 matrix, got shape {arr.shape}")
        if not np.isfinite(arr).all():
            raise ConfigError(f"{key} must be finite, got {arr.tolist()}")
        return arr
    if origin is dict or t is dict:
        if not isinstance(v, Mapping):
            raise ConfigError(f"{key} must be a table, got {v!r}")
        return dict(v)
    if origin is tuple:
        if not isinstance(v, (list, tuple)):
            raise ConfigError(f"{key} must be a list, got {v!r}")
        return tuple(v)
    return v


def check_range(
    where: str,
    name: str,
    v: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> None:
    """A ConfigError naming ``where.name`` unless ``v`` is a finite number in the interval (open ends
    where said; None: unbounded)."""
    ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)
    if ok and lo is not None:
        ok = v > lo if lo_open else v >= lo
    if ok and hi is not None:
        ok = v < hi if hi_open else v <= hi
    if not ok:
        left = "(" if lo_open or lo is None else "["
        right = ")" if hi_open or hi is None else "]"
        span = f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
        raise ConfigError(f"{_key(where, name)} must be in {span}, got {v!r}")


def check_choice(where: str, name: str, v: Any, choices: tuple[str, ...]) -> None:
    if v not in choices:
        raise ConfigError(f"{_key(where, name)} must be one of {list(choices)}, got {v!r}")


def _unknown(cls: type, keys: set[str], where: str) -> None:
    fields = sorted(f.name for f in dataclasses.fields(cls) if f.name != "source")
    bad = sorted(keys - set(fields))
    if bad:
        section = f"[{where}]" if where else "the top level"
        raise ConfigError(f"unknown key(s) {bad} in {section}; valid keys: {fields}")


def _moved(data: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``data`` with the keys that moved out of this section taken out: {new path: {key: value}}."""
    out: dict[str, Any] = {}
    for k in list(data):
        new = RENAMED.get((where, k))
        if new is not None:
            out.setdefault(new[0], {})[new[1]] = data[k]
    return out


def _expand(changes: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Dotted keys (``"twist.grip.retreat"``) as nested tables; renamed keys moved to their section."""
    out: dict[str, Any] = {}
    for k, v in changes.items():
        head, _, rest = k.partition(".")
        if rest:
            v = {rest: v}
        if isinstance(v, Mapping) and isinstance(out.get(head), dict):
            out[head] = {**out[head], **v}
        else:
            out[head] = dict(v) if isinstance(v, Mapping) else v
    for k in list(out):
        if isinstance(out[k], dict):
            out[k] = _expand(out[k], _key(where, k))
    return out


def _relocate(data: dict[str, Any], where: str = "") -> dict[str, Any]:
    """Renamed keys anywhere in ``data`` (a table at path ``where``) moved to their new sections."""
    moved: list[tuple[str, dict[str, Any]]] = []

    def walk(d: dict[str, Any], path: str) -> None:
        for path_new, kv in _moved(d, path).items():
            moved.append((path_new, kv))
            for k_old in [k for k in d if (path, k) in RENAMED]:
                del d[k_old]
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, _key(path, k))

    walk(data, where)
    for path_new, kv in moved:
        rel = path_new[len(where) + 1 :] if where else path_new
        d = data
        for part in rel.split("."):
            d = d.setdefault(part, {})
        for k, v in kv.items():
            d.setdefault(k, v)
    return data


def replace(obj: T, changes: Mapping[str, Any] | None = None, /, **kw: Any) -> T:
    """A copy of the config section ``obj`` with fields changed. A table for a section field changes
    that section (recursively); dotted keys name nested fields:
    ``replace(cfg, {"twist": {"grip": {"retreat": 0.0}}})`` = ``replace(cfg, {"twist.grip.retreat": 0.0})``.
    Unknown keys and values of the wrong type raise a ConfigError naming them."""
    merged = dict(changes or {})
    merged.update(kw)
    return _replace(obj, _relocate(_expand(merged, ""), ""), "")


def _replace(obj: Any, changes: dict[str, Any], where: str) -> Any:
    cls = type(obj)
    _unknown(cls, set(changes), where)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    for k, v in changes.items():
        sub = section_type(cls, k)
        if sub is not None and isinstance(v, Mapping):
            out[k] = _replace(getattr(obj, k), dict(v), _key(where, k))
        elif sub is not None and not isinstance(v, sub):
            raise ConfigError(f"{_key(where, k)} must be a table, got {v!r}")
        else:
            out[k] = check_value(cls, fields[k], v, where)
    return _construct(lambda: dataclasses.replace(obj, **out), where)


def build(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """A section ``cls`` from a parsed TOML table (missing keys take their defaults)."""
    if where == "":
        data = _relocate(_expand(dict(data), ""), "") if isinstance(data, Mapping) else data
    if not isinstance(data, Mapping):
        raise ConfigError(f"[{where}] must be a table, got {data!r}")
    _unknown(cls, set(data), where)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw: dict[str, Any] = {}
    for k, v in data.items():
        sub = section_type(cls, k)
        kw[k] = build(sub, v, _key(where, k)) if sub is not None else check_value(cls, fields[k], v, where)
    return _construct(lambda: cls(**kw), where)


def _construct(make: Any, where: str) -> Any:
    try:
        return make()
    except ConfigError as e:
        msg = str(e)
        prefix = f"[{where}]: "
        own = where.rsplit(".", 1)[-1] + ": "  # a section's own "name: ..." (not "[name]: name: ...")
        msg = msg[len(own) :] if where and msg.startswith(own) else msg
        plain = not where or msg.startswith(("[", where + ".", where.rsplit(".", 1)[-1] + "."))
        raise ConfigError(msg if plain else prefix + msg) from None
    except (TypeError, ValueError) as e:
        raise ConfigError(f"[{where or 'top level'}]: {e}") from None
