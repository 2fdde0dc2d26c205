"""Measured wind per directed service (:func:`measured_wind`): speeds (m/s) with a relative
direction, or with an absolute from-bearing (degrees) projected on each service's heading."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._input import as_float64
from ..errors import InputError
from .service import DIRECTIONS, ServiceWind, components, readonly
from .synth import n_services, relative_wind, require_headings

if TYPE_CHECKING:  # pragma: no cover
    from ..skyway import Skyway

__all__ = ["measured_wind"]


def _per_service(name: str, x: Any, skyway: Skyway | None, n: int) -> np.ndarray:
    """A float array per service; per-road arrays (one value per road) are given to both
    directions when a skyway is known."""
    arr = as_float64(name, x)  # 1-D real numbers only: complex, bool, text are a TypeError
    if skyway is not None and arr.shape[0] == skyway.n_roads and skyway.n_roads != n:
        arr = arr[skyway.road]
    if arr.shape[0] != n:
        extra = f" or {skyway.n_roads} (one per road)" if skyway is not None else ""
        raise InputError(f"{name}: expected {n} values (one per service){extra}, got {arr.shape[0]}", arg=name)
    bad = ~np.isfinite(arr)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(f"{name}[{i}] = {arr[i]}: must be finite", arg=name, index=i)
    return arr


def measured_wind(
    skyway_or_n: Skyway | int,
    speed_mps: Any,
    *,
    direction: Any = None,
    from_bearing_deg: Any = None,
) -> ServiceWind:
    """Wind the user measured, per service.

    Give ``speed_mps`` (m/s, >= 0) and exactly one of:

    * ``direction``: relative direction per service, codes 0..2 into (front, right, left) or names;
    * ``from_bearing_deg``: meteorological from-bearing per service (degrees), projected on each
      service's heading like the field mode (needs a Skyway with coordinates). With a Skyway,
      per-road arrays (one value per road) are accepted for ``speed_mps`` and ``from_bearing_deg``
      and apply to both directions.
    """
    sky = None if isinstance(skyway_or_n, (int, np.integer)) else skyway_or_n
    n = n_services(skyway_or_n)
    if (direction is None) == (from_bearing_deg is None):
        raise InputError("measured_wind: give exactly one of direction= (relative) or from_bearing_deg= (absolute)",
                         arg="direction, from_bearing_deg")
    speed = _per_service("speed_mps", speed_mps, sky, n)
    if np.any(speed < 0):
        i = int(np.argmax(speed < 0))
        raise InputError(f"speed_mps[{i}] = {speed[i]}: wind speeds must be >= 0 (m/s)", arg="speed_mps", index=i)
    if direction is not None:
        d = np.asarray(direction)
        if d.ndim != 1 or d.shape[0] != n:
            raise InputError(f"direction: expected {n} values (one per service), got shape {d.shape}", arg="direction")
        if d.dtype.kind in "UO":
            lookup: dict[Any, int] = {name: k for k, name in enumerate(DIRECTIONS)}
            lookup.update({str(k): k for k in range(3)})  # codes that numpy turned into text
            vals = d.tolist()
            bad = [i for i, v in enumerate(vals) if v not in lookup and not (isinstance(v, int) and 0 <= v < 3)]
            if bad:
                raise InputError(f"direction[{bad[0]}] = {vals[bad[0]]!r}: expected one of {DIRECTIONS} or a code 0..2",
                                 arg="direction", index=bad[0])
            codes = np.array([lookup.get(v, v) for v in vals], dtype=np.int8)
        elif d.dtype.kind in "iu" or (d.dtype.kind == "f" and np.all(d == np.round(d))):
            out_of_range = (d < 0) | (d > 2)
            if np.any(out_of_range):
                i = int(np.argmax(out_of_range))
                raise InputError(f"direction[{i}] = {d[i]}: expected a code 0..2 into {DIRECTIONS}", arg="direction", index=i)
            codes = d.astype(np.int8)
        else:
            raise TypeError(f"direction: expected codes 0..2 or names in {DIRECTIONS}, got dtype {d.dtype}")
        head, cross = components(speed, codes)
        speed = speed.copy()
        readonly(speed, codes, head, cross)
        return ServiceWind(speed, codes, head, cross, "measured", None, {"relative": True})
    if sky is None:
        raise TypeError("measured_wind: from_bearing_deg needs a Skyway (for the service headings), not a count")
    bearing = np.mod(_per_service("from_bearing_deg", from_bearing_deg, sky, n), 360.0)
    require_headings(sky, "measured_wind")
    codes, head, cross = relative_wind(speed, bearing, sky.heading_deg)
    speed = speed.copy()
    readonly(speed, bearing, codes, head, cross)
    return ServiceWind(speed, codes, head, cross, "measured", bearing, {"relative": False})
