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

from typing import Literal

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


def beaufort(wind_mps: float) -> int:
    """Beaufort number 0..6 of a wind speed (m/s). Speeds >= 10.8 m/s are class 6; whether they
    are safe is a separate test against :data:`UNSAFE_WIND_MPS`."""
    b = 0
    for lo in BEAUFORT_LOWER_MPS:
        if wind_mps >= lo:
            b += 1
    return b


def wind_factor(
    wind_mps: float, *, scaling: Scaling = "paper", reference_wind_speed_mps: float = 9.35
) -> float:
    """The factor ``s(w)`` by which the aerodynamic power at the reference wind is multiplied."""
    if scaling == "paper":
        return 2.0 ** (beaufort(wind_mps) - beaufort(reference_wind_speed_mps))
    if scaling == "quadratic":
        r = wind_mps / reference_wind_speed_mps
        return r * r
    raise InputError(f"wind_scaling: expected one of {SCALINGS}, got {scaling!r}", arg="wind_scaling")
