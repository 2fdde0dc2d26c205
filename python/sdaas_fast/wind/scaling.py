"""Wind speed classes and the wind factor ``s(w)`` that scales the aerodynamic power.

The formation table is measured at one reference wind speed (the paper: Beaufort 5, 9.35 m/s).
The whole aerodynamic term (drag and upwash/downwash) is multiplied by ``s(w)``:

* ``"paper"``: the paper's rule, the term doubles per Beaufort number, ``s = 2**(B - B_ref)``.
  The paper calls classes 0 and 1 "minimal"; we continue the same halving (B1 = 1/16,
  B0 = 1/32 of B5).
* ``"quadratic"``: physical and continuous, ``s = (w / w_ref)**2``.

Wind at or above 13.8 m/s is unsafe: such a service is never selected.

These plain-Python functions are the reference; the Rust core implements the same rule.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ..errors import InputError

__all__ = ["BEAUFORT_LOWER_MPS", "BEAUFORT_UPPER_MPS", "SCALINGS", "Scaling", "UNSAFE_WIND_MPS", "WindScaling", "beaufort",
           "wind_factor"]

UNSAFE_WIND_MPS = 13.8
"""Wind at or above this speed (m/s) is unsafe for the swarm."""

BEAUFORT_LOWER_MPS = (0.5, 1.6, 3.4, 5.5, 8.0, 10.8)
"""Lower bounds (m/s) of Beaufort classes 1 to 6. Classes are half-open intervals without gaps:
0 [0, 0.5), 1 [0.5, 1.6), 2 [1.6, 3.4), 3 [3.4, 5.5), 4 [5.5, 8.0), 5 [8.0, 10.8), 6 [10.8, 13.8)."""

BEAUFORT_UPPER_MPS = (*BEAUFORT_LOWER_MPS, UNSAFE_WIND_MPS)
"""Upper (exclusive) bounds (m/s) of Beaufort classes 0 to 6."""

Scaling = Literal["paper", "quadratic"]
"""Wind scaling rule of the aerodynamic term."""
WindScaling = Scaling
SCALINGS: tuple[Scaling, ...] = ("paper", "quadratic")


def _speed(arg: str, x: Any, *, positive: bool = False) -> float:
    """A wind speed (m/s): a real number (not bool, complex or text), finite and >= 0 (> 0 with
    ``positive``)."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{arg}: expected a real number (m/s), got {type(x).__name__} {x!r}")
    try:
        v = float(x)
    except OverflowError:  # an int beyond float range
        v = math.inf
    if not (math.isfinite(v) and (v > 0 if positive else v >= 0)):
        raise InputError(f"{arg}: wind speeds must be finite and {'>' if positive else '>='} 0 (m/s), got {x!r}", arg=arg)
    return v


def beaufort(wind_mps: float) -> int:
    """Beaufort number 0..6 of a wind speed (m/s). Speeds >= 10.8 m/s are class 6; whether they
    are safe is a separate test against :data:`UNSAFE_WIND_MPS`. NaN, infinite and negative
    speeds are an :class:`InputError`; non-real values a TypeError."""
    wind_mps = _speed("wind_mps", wind_mps)
    b = 0
    for lo in BEAUFORT_LOWER_MPS:
        if wind_mps >= lo:
            b += 1
    return b


def wind_factor(
    wind_mps: float, *, scaling: Scaling = "paper", reference_wind_speed_mps: float = 9.35
) -> float:
    """The factor ``s(w)`` by which the aerodynamic power at the reference wind is multiplied.
    ``wind_mps`` must be finite and >= 0, ``reference_wind_speed_mps`` finite and > 0."""
    wind_mps = _speed("wind_mps", wind_mps)
    reference_wind_speed_mps = _speed("reference_wind_speed_mps", reference_wind_speed_mps, positive=True)
    if scaling == "paper":
        return 2.0 ** (beaufort(wind_mps) - beaufort(reference_wind_speed_mps))
    if scaling == "quadratic":
        r = wind_mps / reference_wind_speed_mps
        factor = r * r
        if not math.isfinite(factor):
            raise InputError(f"wind_mps = {wind_mps!r}: the quadratic wind factor (w / {reference_wind_speed_mps!r})^2 "
                             "overflows; wind at or above 13.8 m/s is unsafe anyway", arg="wind_mps")
        return factor
    raise InputError(f"wind_scaling: expected one of {SCALINGS}, got {scaling!r}", arg="wind_scaling")
