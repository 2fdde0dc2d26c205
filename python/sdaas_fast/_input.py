"""Input checking shared by the Rust-backed, reference and vectorized selections.

Rules: 1-D only; lossless dtype conversion is done, lossy is a TypeError; non-contiguous and
non-native arrays are copied; the value checks that need a scan of the data (finite, >= 0, codes
in range) are done by the Rust core for speed and repeated here by :func:`check_values` for the
pure-Python implementations. Every message names the argument and the first offending index.
"""

from __future__ import annotations

from collections.abc import Sequence
from decimal import Decimal
from typing import Any, TypeVar

import numpy as np

from .errors import InputError

_F64_EXACT_INT = 2**53

T = TypeVar("T", bound=str)


def check_choice(arg: str, value: Any, choices: tuple[T, ...]) -> T:
    """``value`` if it is one of ``choices``; else an :class:`InputError` naming ``arg``."""
    if value not in choices:
        raise InputError(f"{arg}: expected one of {choices}, got {value!r}", arg=arg)
    return value  # type: ignore[no-any-return]


def check_parallel_threshold(value: Any) -> int:
    """``parallel_threshold``: an integer >= 0 (InputError otherwise)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InputError(f"parallel_threshold: expected an integer >= 0, got {value!r}", arg="parallel_threshold")
    return int(value)


def check_threads(value: Any) -> int | None:
    """``threads``: an integer >= 1, or None for all cores (InputError otherwise)."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
        raise InputError(f"threads: expected an integer >= 1 or None, got {value!r}", arg="threads")
    return None if value is None else int(value)


def _array(name: str, x: Any) -> np.ndarray:
    try:
        arr = np.asarray(x)
    except Exception as e:  # ragged lists and the like
        raise TypeError(f"{name}: cannot be read as an array ({e})") from None
    if arr.ndim != 1:
        raise InputError(f"{name}: expected a 1-D array, got {arr.ndim}-D with shape {arr.shape}", arg=name)
    return arr


def as_float64(name: str, x: Any) -> np.ndarray:
    """A C-contiguous float64 copy or view of ``x``; converts ints and narrower floats when exact."""
    arr = _array(name, x)
    kind = arr.dtype.kind
    if kind == "f":
        if arr.dtype.itemsize > 8:
            out = arr.astype(np.float64)
            same = (out.astype(arr.dtype) == arr) | np.isnan(arr)
            if not np.all(same):
                i = int(np.argmin(same))
                raise TypeError(f"{name}[{i}]: {arr[i].item()!r} cannot be converted to float64 without loss")
            return np.ascontiguousarray(out)
        return np.ascontiguousarray(arr, dtype=np.float64)
    if kind in "iu":
        big = np.flatnonzero((arr > _F64_EXACT_INT) | (arr < -_F64_EXACT_INT))
        for i in big.tolist():  # only the few beyond 2**53 need an exact check
            if int(float(arr[i])) != int(arr[i]):
                raise TypeError(f"{name}[{i}]: integer {int(arr[i])} cannot be converted to float64 without loss")
        return np.ascontiguousarray(arr, dtype=np.float64)
    if arr.size == 0 and kind in "OU":  # an empty list
        return np.zeros(0, dtype=np.float64)
    raise TypeError(f"{name}: expected real numbers (float or int dtype), got dtype {arr.dtype}")


def real_array(name: str, x: Any) -> np.ndarray:
    """A float64 array of any shape from real numbers: ints, floats and lists of them. Complex
    numbers (never cast to their real part), bools, text and other objects are a TypeError
    naming ``name``; ragged lists too."""
    if isinstance(x, (str, bytes, dict)) or isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name}: expected real numbers, got {type(x).__name__} {x!r}")
    try:
        arr = np.asarray(x)
    except Exception as e:  # ragged lists and the like
        raise TypeError(f"{name}: cannot be read as an array of numbers ({e})") from None
    kind = arr.dtype.kind
    if kind == "O":
        flat = arr.reshape(-1).tolist()
        for i, v in enumerate(flat):
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise TypeError(f"{name}: expected real numbers, got {type(v).__name__} {v!r} (item {i})")
        try:
            return np.array(flat, dtype=np.float64).reshape(arr.shape)
        except OverflowError:
            raise InputError(f"{name}: a value is too large for float64", arg=name) from None
    if kind not in "iuf" or (kind == "f" and arr.dtype.itemsize > 8):
        if arr.size == 0 and kind in "U":
            return np.zeros(arr.shape, dtype=np.float64)
        raise TypeError(f"{name}: expected real numbers (float or int), got dtype {arr.dtype}")
    return np.array(arr, dtype=np.float64)


def as_codes(name: str, x: Any, names: Sequence[str]) -> np.ndarray:
    """Direction codes as C-contiguous int64. Accepts integer arrays, integral floats, and
    direction names (strings), which are mapped through ``names``."""
    arr = _array(name, x)
    kind = arr.dtype.kind
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if kind in "iu":
        if arr.dtype == np.uint64 and np.any(arr > np.iinfo(np.int64).max):
            i = int(np.argmax(arr > np.iinfo(np.int64).max))
            raise InputError(f"{name}[{i}] = {int(arr[i])}: direction codes must be in 0..{len(names)}", arg=name, index=i)
        return np.ascontiguousarray(arr, dtype=np.int64)
    if kind == "f":
        integral = np.isfinite(arr) & (arr == np.round(arr)) & (np.abs(arr) < 2**62)
        if not np.all(integral):
            i = int(np.argmin(integral))
            raise TypeError(f"{name}[{i}]: {arr[i].item()!r} is not an integer direction code")
        return np.ascontiguousarray(arr, dtype=np.int64)
    if kind in "UO":
        lookup = {n: k for k, n in enumerate(names)}
        out = np.empty(arr.shape[0], dtype=np.int64)
        for i, v in enumerate(arr.tolist()):
            if isinstance(v, str) and v in lookup:
                out[i] = lookup[v]
            elif isinstance(v, (int, np.integer)) and not isinstance(v, bool):
                if not -(2**63) <= int(v) < 2**63:
                    raise InputError(f"{name}[{i}] = {int(v)}: direction codes must be in 0..{len(names)}", arg=name, index=i)
                out[i] = int(v)
            else:
                raise InputError(f"{name}[{i}] = {v!r}: not a direction name in {tuple(names)} nor a code", arg=name, index=i)
        return out
    raise TypeError(f"{name}: expected integer direction codes or names, got dtype {arr.dtype}")


def check_lengths(length_m: np.ndarray, wind_speed: np.ndarray, wind_dir: np.ndarray) -> None:
    n = len(length_m)
    for name, arr in (("wind_speed", wind_speed), ("wind_dir", wind_dir)):
        if len(arr) != n:
            raise InputError(f"{name} has length {len(arr)} but length_m has length {n}; they must match", arg=name)


def check_values(length_m: np.ndarray, wind_speed: np.ndarray, wind_dir: np.ndarray, n_directions: int) -> None:
    """The value checks the Rust core makes, for the pure-Python implementations (same messages)."""
    check_lengths(length_m, wind_speed, wind_dir)
    for name, arr, unit in (("length_m", length_m, "lengths must be finite and >= 0 (m)"),
                            ("wind_speed", wind_speed, "wind speeds must be finite and >= 0 (m/s)")):
        bad = ~(np.isfinite(arr) & (arr >= 0))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"{name}[{i}] = {_rust_float(arr[i])}: {unit}", arg=name, index=i)
    bad = (wind_dir < 0) | (wind_dir >= n_directions)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"wind_dir[{i}] = {int(wind_dir[i])}: direction codes must be in 0..{n_directions} (indices into table.directions)", arg="wind_dir", index=i)


def _rust_float(x: float) -> str:
    """Formats a float the way Rust's Display does, so both paths give the same message."""
    x = float(x)
    if np.isnan(x):
        return "NaN"
    if np.isinf(x):
        return "inf" if x > 0 else "-inf"
    # Rust prints the shortest round-trip digits in positional notation, without a trailing ".0"
    s = format(Decimal(repr(x)), "f")
    return s.rstrip("0").rstrip(".") if "." in s else s
