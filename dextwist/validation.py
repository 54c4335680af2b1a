"""Checks at the API's edge: raw user values (numbers, arrays, choices) to typed values, or a typed
error (:mod:`dextwist.errors`) that names the field and the value it got.

Every public entry point that takes data from outside (``HandFrame``, ``Recording``, the dataset readers,
the role files) converts its inputs with these helpers, so a wrong type or shape never surfaces as a
numpy ``TypeError``/``ValueError`` deep inside, and the message always says which field was wrong.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np

from dextwist.errors import DexTwistError, InputError

ErrorType = type[DexTwistError]


def describe(value: object, limit: int = 60) -> str:
    """A short description of ``value`` for an error message: its repr (cut to ``limit`` characters)
    and, for arrays and sequences, its type, dtype and shape."""
    if isinstance(value, np.ndarray):
        if value.size <= 6:
            return f"{value.tolist()!r} ({value.dtype} array of shape {value.shape})"
        return f"a {value.dtype} array of shape {value.shape}"
    r = repr(value)
    if len(r) > limit:
        r = r[: limit - 3] + "..."
    return f"{r} ({type(value).__name__})"


def _prefix(where: str) -> str:
    return f"{where}: " if where else ""


def as_number(
    value: object,
    field: str,
    *,
    error: ErrorType = InputError,
    where: str = "",
    finite: bool = True,
    unit: str = "",
) -> float:
    """``value`` as a float: a real number (Python, numpy scalar or 0-d array; not a bool, string or
    None), finite unless ``finite=False``."""
    if type(value) is float:  # the common case, fast
        if finite and not math.isfinite(value):
            raise error(f"{_prefix(where)}{field} must be finite, got {value!r}")
        return value
    v = value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        u = f" ({unit})" if unit else ""
        raise error(f"{_prefix(where)}{field} must be a number{u}, got {describe(value)}")
    x = float(v)
    if finite and not math.isfinite(x):
        raise error(f"{_prefix(where)}{field} must be finite, got {x!r}")
    return x


def as_array(
    value: object,
    field: str,
    shape: Sequence[int | None] | None,
    *,
    error: ErrorType = InputError,
    where: str = "",
    shape_error: ErrorType | None = None,
    shape_hint: str = "",
) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``None`` entries: any length; ``shape=None``: any
    shape); NaN and inf pass (they mark missing data). Strings, objects, ragged nesting and booleans are
    refused with ``error``, a wrong shape with ``shape_error`` (default ``error``); ``shape_hint``
    replaces the shape in the message (e.g. ``(T, 25, 3)``)."""
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, fast
        a = value
    elif value is None:
        raise error(f"{_prefix(where)}{field} must be an array of numbers, got None")
    else:
        a = _float_array(value, field, error, where)
    if shape is None:
        return a
    want = tuple(shape)
    if a.shape == want:
        return a
    if a.ndim != len(want) or any(w is not None and w != s for w, s in zip(want, a.shape)):
        hint = shape_hint or str(tuple("N" if w is None else w for w in want)).replace("'", "")
        raise (shape_error or error)(f"{_prefix(where)}{field} must have shape {hint}, got {a.shape}")
    return a


def check_confidence(c: np.ndarray, *, error: ErrorType = InputError, where: str = "") -> np.ndarray:
    """``c`` (any shape), tracking confidences, unless one lies outside [0, 1] (NaN passes: the
    keypoint counts as missing): a scale of 0–100, or a distance, would otherwise pass every
    threshold."""
    bad = np.flatnonzero(~np.isnan(c) & ((c < 0.0) | (c > 1.0)))
    if bad.size:
        k = np.unravel_index(int(bad[0]), c.shape)
        at = ", ".join(map(str, k))
        raise error(
            f"{_prefix(where)}confidence must lie in [0, 1] (NaN: missing), got {float(c[k])!r} at "
            f"[{at}] ({bad.size} value(s) outside)"
        )
    return c


def _float_array(value: object, field: str, error: ErrorType, where: str) -> np.ndarray:
    """``value`` (not None) as a float array; strings, objects, booleans and ragged nesting refused."""
    try:
        a = np.asarray(value)
    except (ValueError, TypeError):  # ragged nesting
        raise error(
            f"{_prefix(where)}{field} must be an array of numbers, got {describe(value)}: ragged"
        ) from None
    if a.dtype == object:
        try:
            a = np.asarray(value, dtype=float)
        except (ValueError, TypeError):
            raise error(
                f"{_prefix(where)}{field} must be an array of numbers, got {describe(value)} "
                "(ragged, or not all numbers)"
            ) from None
    if a.dtype.kind not in "iuf":
        what = {"U": "strings", "S": "bytes", "b": "booleans", "c": "complex numbers"}.get(
            a.dtype.kind, str(a.dtype)
        )
        raise error(f"{_prefix(where)}{field} must be an array of numbers, got {what}: {describe(value)}")
    return a.astype(float, copy=False)


def as_choice(
    value: object, field: str, choices: Sequence[str], *, error: ErrorType = InputError, where: str = ""
) -> str:
    """``value`` when it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise error(f"{_prefix(where)}{field} must be one of {tuple(choices)}, got {describe(value)}")
    return value
