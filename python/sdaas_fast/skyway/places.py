"""Places given as (lat, lon): checks, the nearest node and the snap distance limit.

A place is a pair of real numbers ``(lat, lon)`` in degrees (WGS84). :func:`nearest` gives the
nearest node by great-circle (haversine) distance; :func:`snap` also refuses a place farther
than ``max_snap_m`` from every node, so that a place in another city is never routed from
the nearest node of this one without a word.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .._geo import haversine_m
from ..errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from .network import Skyway

__all__ = ["DEFAULT_MAX_SNAP_M", "check_max_snap", "check_point", "is_point", "nearest", "snap"]

DEFAULT_MAX_SNAP_M = 500.0
"""A place farther than this from every node (m) is refused rather than snapped."""


def is_point(x: Any) -> bool:
    """``x`` is a place: a tuple or list of two real numbers (node ids are single values)."""
    return (isinstance(x, (tuple, list)) and len(x) == 2
            and all(isinstance(c, (int, float, np.integer, np.floating)) and not isinstance(c, (bool, np.bool_))
                    for c in x))


def check_point(lat: Any, lon: Any, arg: str = "point") -> tuple[float, float]:
    """(lat, lon) as floats: real, finite, latitude in [-90, 90], longitude in [-180, 180]."""
    out = []
    for name, val, lim in (("lat", lat, 90.0), ("lon", lon, 180.0)):
        if isinstance(val, (bool, np.bool_)) or not isinstance(val, (int, float, np.integer, np.floating)):
            raise TypeError(f"{arg}: {name} must be a real number (degrees), got {val!r}")
        f = float(val)
        if not math.isfinite(f) or abs(f) > lim:
            raise InputError(f"{arg}: {name} = {val!r} is not a valid {'latitude' if name == 'lat' else 'longitude'} "
                             f"(degrees in [-{lim:g}, {lim:g}])", arg=arg)
        out.append(f)
    return out[0], out[1]


def check_max_snap(max_snap_m: Any) -> float:
    """``max_snap_m`` as a float: a number >= 0 (m), or ``math.inf`` for no limit."""
    if isinstance(max_snap_m, (bool, np.bool_)) or not isinstance(max_snap_m, (int, float, np.integer, np.floating)):
        raise TypeError(f"max_snap_m: expected a number of metres, got {max_snap_m!r}")
    f = float(max_snap_m)
    if f != f or f < 0:
        raise InputError(f"max_snap_m: expected a distance >= 0 (m; inf for no limit), got {max_snap_m!r}",
                         arg="max_snap_m")
    return f


def nearest(sky: Skyway, lat: Any, lon: Any, arg: str = "point") -> tuple[int, float]:
    """(node index, distance in m) of the node nearest to (lat, lon)."""
    la, lo = check_point(lat, lon, arg)
    if not sky.has_coordinates:
        raise InputError(f"{arg}: ({la:g}, {lo:g}) is a place, but this network has no node coordinates; "
                         "give a node id instead", arg=arg)
    if sky.n_nodes == 0:
        raise InputError(f"{arg}: the network has no nodes", arg=arg)
    d = haversine_m(la, lo, sky.lat, sky.lon)
    i = int(np.argmin(d))
    return i, float(d[i])


def snap(sky: Skyway, lat: Any, lon: Any, max_snap_m: float, arg: str = "point") -> tuple[int, float]:
    """:func:`nearest`, refused with an :class:`InputError` naming the distance when the nearest
    node is farther than ``max_snap_m``."""
    i, d = nearest(sky, lat, lon, arg)
    if d > max_snap_m:
        raise InputError(f"{arg}: ({float(lat):g}, {float(lon):g}) is {_fmt_m(d)} from the nearest node "
                         f"({sky.node_id(i)!r}), farther than max_snap_m = {max_snap_m:g} m; is it on this "
                         "network? (raise max_snap_m to snap it anyway)", arg=arg)
    return i, d


def _fmt_m(d: float) -> str:
    return f"{d / 1000:,.1f} km" if d >= 10_000 else f"{d:,.0f} m"
