"""Geometry on the sphere: haversine lengths and initial bearings (degrees, metres)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["EARTH_RADIUS_M", "bearing_deg", "haversine_m", "hilbert_order"]

EARTH_RADIUS_M = 6_371_008.8
"""Mean Earth radius (m), IUGG R1, used for haversine lengths and local projections."""


def haversine_m(lat1: Any, lon1: Any, lat2: Any, lon2: Any) -> np.ndarray:
    """Great-circle distance (m) between points given in degrees (Earth radius 6,371,008.8 m)."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    dphi = p2 - p1
    dl = np.radians(np.asarray(lon2, dtype=np.float64) - np.asarray(lon1, dtype=np.float64))
    a = np.sin(dphi / 2.0) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(dl / 2.0) ** 2
    return np.asarray(2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0))), dtype=np.float64)


def bearing_deg(lat1: Any, lon1: Any, lat2: Any, lon2: Any) -> np.ndarray:
    """Initial great-circle bearing (degrees clockwise from north, in [0, 360)) from point 1 to
    point 2 (degrees). NaN where the two points coincide."""
    la1, lo1 = np.asarray(lat1, dtype=np.float64), np.asarray(lon1, dtype=np.float64)
    la2, lo2 = np.asarray(lat2, dtype=np.float64), np.asarray(lon2, dtype=np.float64)
    p1, p2 = np.radians(la1), np.radians(la2)
    dl = np.radians(lo2 - lo1)
    y = np.sin(dl) * np.cos(p2)
    x = np.cos(p1) * np.sin(p2) - np.sin(p1) * np.cos(p2) * np.cos(dl)
    b = np.mod(np.degrees(np.arctan2(y, x)), 360.0)
    b = np.where(b >= 360.0, 0.0, b)
    return np.asarray(np.where((la1 == la2) & (lo1 == lo2), np.nan, b), dtype=np.float64)


def hilbert_order(lat: Any, lon: Any, *, bits: int = 16) -> np.ndarray | None:
    """The points (degrees) in the order of a Hilbert curve over a ``2**bits`` grid on their
    bounding box (longitudes scaled by the cosine of the mean latitude, so that cells are
    square on the ground): indices such that points close on the map are mostly close in the
    order. Ties keep the given order. None when a coordinate is not finite or there are none."""
    la = np.asarray(lat, dtype=np.float64)
    lo = np.asarray(lon, dtype=np.float64)
    if la.size == 0 or la.shape != lo.shape or not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))):
        return None
    x = (lo - lo.min()) * np.cos(np.radians(0.5 * (la.min() + la.max())))
    y = la - la.min()
    side = max(float(x.max()), float(y.max()))
    cells = (1 << bits) - 1
    scale = cells / side if side > 0 else 0.0
    xi = np.minimum((x * scale).astype(np.int64), cells)
    yi = np.minimum((y * scale).astype(np.int64), cells)
    d = np.zeros(la.shape, dtype=np.int64)
    s = 1 << (bits - 1)
    while s > 0:
        rx = (xi & s) > 0
        ry = (yi & s) > 0
        d += s * s * ((3 * rx.astype(np.int64)) ^ ry.astype(np.int64))
        # rotate the quadrant (xy2d of the Hilbert curve)
        flip = ~ry & rx
        xi = np.where(flip, s - 1 - xi, xi)
        yi = np.where(flip, s - 1 - yi, yi)
        xi, yi = np.where(ry, xi, yi), np.where(ry, yi, xi)
        s >>= 1
    return np.argsort(d, kind="stable").astype(np.int64)
