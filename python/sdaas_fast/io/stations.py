"""Charging stations from a table (:func:`read_stations`): a CSV file, a pandas DataFrame or a
mapping of columns, one row per station, by node id or by place (lat, lon)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InputError
from ..routing.defaults import DEFAULT_CHARGE_POWER_W, DEFAULT_PADS
from ..routing.stations import Stations
from ..skyway import Skyway
from ..skyway.build import MAX_PADS, lookup
from ..skyway.places import DEFAULT_MAX_SNAP_M, check_max_snap, snap
from .csv import parse_float_column, parse_ids, read_csv_columns

__all__ = ["STATION_COLUMNS", "read_stations"]

STATION_COLUMNS: dict[str, tuple[str, ...]] = {
    "node": ("node", "node_id", "id", "osmid"),
    "lat": ("lat", "latitude", "y"),
    "lon": ("lon", "lng", "longitude", "x"),
    "pads": ("pads", "charging_pads", "n_pads"),
    "power": ("charge_power_w", "charging_power_w", "power_w"),
}
"""Accepted column names per role (first match wins)."""


def _table(source: Any) -> tuple[dict[str, np.ndarray], bool, str]:
    if isinstance(source, (str, os.PathLike)):
        return read_csv_columns(source, "stations", {}, STATION_COLUMNS), True, f"stations file {os.fspath(source)}"
    if hasattr(source, "columns") and hasattr(source, "__getitem__"):
        data = {str(c): np.asarray(source[c].to_numpy()) for c in source.columns}
    elif isinstance(source, Mapping):
        data = {str(k): np.asarray(v) for k, v in source.items()}
    else:
        raise TypeError(f"source: expected a CSV path, a pandas DataFrame or a mapping of columns, got {type(source).__name__}")
    cols = {}
    for key, cands in STATION_COLUMNS.items():
        hit = next((c for c in cands if c in data), None)
        if hit is not None:
            cols[key] = data[hit]
    return cols, False, "stations table"


def read_stations(skyway: Skyway, source: Any, *, pads: int = DEFAULT_PADS,
                  charge_power_w: float = DEFAULT_CHARGE_POWER_W, max_snap_m: float = DEFAULT_MAX_SNAP_M) -> Stations:
    """:class:`~sdaas_fast.Stations` from a table with one row per station.

    Columns: ``node`` (a node id; or ``node_id``, ``id``, ``osmid``) or ``lat`` and ``lon``
    (a place in degrees, snapped to the nearest node; farther than ``max_snap_m`` is an error
    naming the distance); optional ``pads`` (default ``pads``) and ``charge_power_w`` (W per
    pad, default ``charge_power_w``; empty cells take the default). Two rows on one node are an
    error naming both. ``source`` is a CSV path, a pandas DataFrame or a mapping of columns.
    """
    if not isinstance(skyway, Skyway):
        raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
    limit = check_max_snap(max_snap_m)
    cols, text, what = _table(source)
    by_node = "node" in cols
    if not by_node and not ("lat" in cols and "lon" in cols):
        raise InputError(f"{what}: needs a 'node' column (node ids) or 'lat' and 'lon' columns (places)", arg="source")
    n_rows = len(next(iter(cols.values())))

    def floats(key: str, name: str) -> np.ndarray:
        c = cols[key]
        if text:
            return parse_float_column(c, "stations", what.removeprefix("stations file "), name)
        return np.asarray(c, dtype=np.float64)

    if by_node:
        raw = cols["node"]
        if skyway.node_ids.dtype == object:
            q = np.array([str(x) for x in raw.tolist()], dtype=object)
        elif text or raw.dtype.kind not in "iu":
            (q,) = parse_ids(np.asarray(raw).astype(str))
        else:
            q = raw.astype(np.int64)
        try:
            idx = lookup(skyway.node_ids, q, "stations node")
        except (InputError, ValueError, KeyError) as e:
            raise InputError(f"{what}: {e.args[0] if e.args else e}", arg="source") from None
        snaps: list[float] = [0.0] * n_rows
    else:
        lat, lon = floats("lat", "lat"), floats("lon", "lon")
        got = [snap(skyway, la, lo, limit, f"{what}, row {k + 1}") for k, (la, lo) in
               enumerate(zip(lat.tolist(), lon.tolist(), strict=True))]
        idx = np.array([g[0] for g in got], dtype=np.int64)
        snaps = [g[1] for g in got]
    k_pads = floats("pads", "pads") if "pads" in cols else np.full(n_rows, np.nan)
    k_pads = np.where(np.isnan(k_pads), float(pads), k_pads)
    bad = ~((k_pads == np.round(k_pads)) & (k_pads >= 0) & (k_pads <= MAX_PADS))
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(f"{what}: row {i + 1}: pads {float(k_pads[i]):g} must be an integer 0 to {MAX_PADS}", arg="source",
                         index=i)
    power = floats("power", "charge_power_w") if "power" in cols else np.full(n_rows, np.nan)
    power = np.where(np.isnan(power), float(charge_power_w), power)
    bad = ~(np.isfinite(power) & (power > 0))
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(f"{what}: row {i + 1}: charge_power_w {float(power[i]):g} must be a finite power > 0 (W)",
                         arg="source", index=i)
    n = skyway.n_nodes
    p = np.zeros(n, dtype=np.int64)
    w = np.full(n, np.nan)
    first: dict[int, int] = {}
    for k, i in enumerate(idx.tolist()):
        if i in first:
            how = "" if by_node else f" (row {first[i] + 1} snapped {snaps[first[i]]:.0f} m, row {k + 1} {snaps[k]:.0f} m)"
            raise InputError(f"{what}: rows {first[i] + 1} and {k + 1} are both at node {skyway.node_id(i)!r}{how}; "
                             "give one row per station", arg="source", index=k)
        first[i] = k
        p[i] = int(k_pads[k])
        w[i] = float(power[k])
    return Stations(p, w)
