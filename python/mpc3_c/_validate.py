"""Argument checks and conversions shared by the wrapper classes.

Every check raises TypeError (wrong kind of value) or ValueError (right kind, wrong value) with a
message that starts with the argument's name. Arrays handed to C are always C-contiguous float64
copies or views made here: a buffer of another dtype never reaches the library.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Optional, Sequence, Tuple

import numpy as np

INT32_MAX = 2**31 - 1


def _describe(value: Any) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


def as_int(value: Any, name: str, minimum: Optional[int] = None, maximum: int = INT32_MAX) -> int:
    """An integer argument (Python int or numpy integer; bool and float are refused)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {_describe(value)}")
    result = int(value)
    if minimum is not None and result < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {result}")
    if result > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {result}")
    return result


def as_bool(value: Any, name: str) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral) and int(value) in (0, 1):
        return bool(value)
    raise TypeError(f"{name} must be a bool, got {_describe(value)}")


def as_scalar(
    value: Any,
    name: str,
    *,
    allow_nan: bool = False,
    allow_inf: bool = False,
    minimum: Optional[float] = None,
    strict_minimum: bool = False,
) -> float:
    """A real scalar argument as a Python float."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a real number, got {_describe(value)}")
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {_describe(value)}")
    result = float(value)
    if math.isnan(result) and not allow_nan:
        raise ValueError(f"{name} must not be NaN")
    if math.isinf(result) and not allow_inf:
        raise ValueError(f"{name} must be finite, got {result}")
    if minimum is not None:
        if strict_minimum and not result > minimum:
            raise ValueError(f"{name} must be > {minimum:g}, got {result:g}")
        if not strict_minimum and not result >= minimum:
            raise ValueError(f"{name} must be >= {minimum:g}, got {result:g}")
    return result


def as_numeric_array(value: Any, name: str) -> np.ndarray:
    """np.asarray with a dtype check: integers and reals only (TypeError otherwise)."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be numeric, got a string")
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nested sequences and the like
        raise TypeError(f"{name} must be a numeric array, could not convert it: {exc}") from None
    kind = array.dtype.kind
    if kind not in "iuf":
        what = {"b": "bool", "c": "complex", "O": "object", "U": "string", "S": "bytes"}.get(
            kind, str(array.dtype)
        )
        raise TypeError(f"{name} must be a real numeric array, got dtype {array.dtype} ({what})")
    return array


def check_finite(
    array: np.ndarray, name: str, *, allow_inf: bool = False, scalar: bool = False
) -> None:
    """NaN is never allowed; ±inf only with allow_inf."""
    bad = np.isnan(array) if allow_inf else ~np.isfinite(array)
    if bad.any():
        index = _first(bad)
        where = "" if scalar or array.ndim == 0 else f" at index {index}"
        value = array[index] if array.ndim else array[()]
        if allow_inf:
            raise ValueError(f"{name} must not be NaN{where}")
        raise ValueError(f"{name} must be finite, got {value}{where}")


def _first(mask: np.ndarray) -> Any:
    index = tuple(int(i) for i in np.argwhere(mask)[0])
    return index[0] if len(index) == 1 else index


def as_float_array(
    value: Any,
    name: str,
    shape: Tuple[int, ...],
    *,
    allow_inf: bool = False,
    shape_text: Optional[str] = None,
) -> np.ndarray:
    """A C-contiguous float64 array of exactly ``shape`` (a copy where needed), checked for NaN/inf.

    A 1-entry shape also accepts a scalar.
    """
    array = as_numeric_array(value, name)
    if array.shape != shape:
        if not (array.ndim == 0 and shape in ((1,), ())):
            want = shape_text or f"shape {shape}"
            raise ValueError(f"{name} must have {want}, got shape {array.shape}")
        array = array.reshape(shape)
    array = np.ascontiguousarray(array, dtype=np.float64)
    check_finite(array, name, allow_inf=allow_inf)
    return array


def per_axis(
    value: Any,
    name: str,
    q: Optional[int],
    *,
    allow_inf: bool = False,
    minimum: Optional[float] = None,
) -> np.ndarray:
    """A per-axis option: a scalar (same for every axis) or q entries; float64, shape (q,).

    With q None (no size known yet) any 1-D length is accepted and returned as given.
    """
    array = as_numeric_array(value, name)
    scalar = array.ndim == 0
    if scalar:
        array = np.full(1 if q is None else q, float(array), dtype=np.float64)
    elif array.ndim != 1 or (q is not None and array.shape[0] != q):
        want = "a scalar or a 1-D sequence" if q is None else f"a scalar or q={q} entries"
        raise ValueError(f"{name} must be {want}, got shape {array.shape}")
    elif array.shape[0] == 0:
        raise ValueError(f"{name} must not be empty")
    array = np.ascontiguousarray(array, dtype=np.float64)
    check_finite(array[:1] if scalar else array, name, allow_inf=allow_inf, scalar=scalar)
    if minimum is not None:
        bad = array < minimum
        if bad.any():
            i = _first(bad)
            where = "" if scalar else f" at index {i}"
            raise ValueError(f"{name} must be >= {minimum:g}, got {array[i]:g}{where}")
    return array


def state_vector(value: Any, name: str, q: int) -> np.ndarray:
    """A per-axis state or target: q finite entries (a scalar when q == 1)."""
    return as_float_array(value, name, (q,), shape_text=f"q={q} entries (one per axis)")


def choice(value: Any, name: str, choices: Sequence[str]) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {', '.join(map(repr, choices))}, got {_describe(value)}")
    key = value.strip().lower()
    if key not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return key
