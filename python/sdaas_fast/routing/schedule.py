"""The node time of a charging stop: the optimal makespan of the drones' charge jobs on the
station's pads (:func:`charge_schedule`, run by the core)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import _core
from .._input import as_float64
from ..errors import InputError

__all__ = ["charge_schedule"]


def charge_schedule(jobs: Sequence[float] | np.ndarray, pads: int) -> tuple[float, np.ndarray, np.ndarray, bool]:
    """Node time (s) of charge jobs (s, one per drone; 0 = already full) on ``pads`` identical
    pads: (makespan, pad per drone or -1, charge start per drone (s) or NaN, exact). The makespan
    is optimal for up to 8 non-empty jobs (branch and bound), LPT beyond (``exact`` False).

    >>> charge_schedule([3600, 3000, 2400, 1800, 1200], 3)[0]   # 60,50,40,30,20 min on 3 pads
    4200.0
    """
    if isinstance(pads, bool) or not isinstance(pads, (int, np.integer)) or pads < 1:
        raise InputError(f"pads: expected an integer >= 1, got {pads!r}", arg="pads")
    arr = as_float64("jobs", jobs)  # 1-D real numbers: a 2-D, complex or text array is refused, naming jobs
    return _core.charge_schedule(arr, int(pads))

