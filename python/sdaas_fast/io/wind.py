"""Measured wind from a table (:func:`read_wind`): a CSV file, a pandas DataFrame or a mapping of
columns, keyed by ``(u, v)`` node ids, by ``road``, or by row order; a speed plus a compass
bearing or a relative direction code. Every service must be covered, or the error names what is
missing."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .._input import as_float64
from ..errors import InputError
from ..skyway import Skyway
from ..skyway.build import lookup
from ..wind.measured import measured_wind
from .csv import parse_float_column, parse_ids, read_csv_columns

if TYPE_CHECKING:  # pragma: no cover
    from ..wind.service import ServiceWind

__all__ = ["WIND_COLUMNS", "WindKey", "read_wind", "read_wind_csv"]

WindKey = Literal["uv", "road", "order"]
"""How the rows of a wind table map to services."""

WIND_COLUMNS: dict[str, tuple[str, ...]] = {
    "speed": ("speed_mps", "wind_speed_mps", "speed"),
    "direction": ("direction", "wind_dir", "direction_code"),
    "from": ("from_bearing_deg", "wind_from_deg", "from_deg", "bearing_deg"),
    "u": ("u",),
    "v": ("v",),
    "road": ("road",),
}
"""Accepted column names (first match wins) per role."""

_SHOW = 3


def _columns(source: Any, arg: str, names: dict[str, tuple[str, ...]]) -> tuple[dict[str, np.ndarray], bool, str]:
    """The columns of the table (string arrays from a CSV, as given from a DataFrame or a
    mapping), whether they are text, and how to name the table in errors."""
    if isinstance(source, (str, os.PathLike)):
        want = {"speed": names["speed"]}
        optional = {k: v for k, v in names.items() if k != "speed"}
        return read_csv_columns(source, "wind", want, optional), True, f"wind file {os.fspath(source)}"
    if hasattr(source, "columns") and hasattr(source, "__getitem__"):  # a pandas DataFrame
        header = [str(c) for c in source.columns]
        data = {str(c): np.asarray(source[c].to_numpy()) for c in source.columns}
    elif isinstance(source, Mapping):
        header = [str(c) for c in source]
        data = {str(k): np.asarray(v) for k, v in source.items()}
    else:
        raise TypeError(f"{arg}: expected a CSV path, a pandas DataFrame or a mapping of columns, got "
                        f"{type(source).__name__}")
    cols: dict[str, np.ndarray] = {}
    for key, cands in names.items():
        hit = next((c for c in cands if c in data), None)
        if hit is not None:
            cols[key] = data[hit]
        elif key == "speed":
            raise InputError(f"wind table: missing column {cands[0]!r} (or {', '.join(map(repr, cands[1:]))}); "
                             f"columns are {header}", arg=arg)
    lens = {k: len(v) for k, v in cols.items()}
    if len(set(lens.values())) > 1:
        raise InputError(f"wind table: columns have different lengths {lens}", arg=arg)
    return cols, False, "wind table"


def _floats(col: np.ndarray, text: bool, what: str, name: str, arg: str) -> np.ndarray:
    if text:
        return parse_float_column(col, "wind", what.removeprefix("wind file "), name)
    try:
        return as_float64(name, col)
    except TypeError as e:
        raise TypeError(f"{what}: column {name!r}: {e}") from None


def _ids(sky: Skyway, col_u: np.ndarray, col_v: np.ndarray, text: bool) -> tuple[np.ndarray, np.ndarray]:
    if sky.node_ids.dtype == object:
        cu = np.array([str(x) for x in col_u.tolist()], dtype=object)
        cv = np.array([str(x) for x in col_v.tolist()], dtype=object)
        return cu, cv
    if text or col_u.dtype.kind not in "iu" or col_v.dtype.kind not in "iu":
        eu, ev = parse_ids(np.asarray(col_u).astype(str), np.asarray(col_v).astype(str))
        return eu, ev
    return col_u.astype(np.int64), col_v.astype(np.int64)


def _direction_codes(col: np.ndarray, text: bool, what: str, arg: str) -> Any:
    """Direction names or codes as given; numbers beyond 0..2 get the hint that they look like
    compass bearings."""
    vals = np.char.strip(col.astype(str)) if text else col
    num: np.ndarray | None = None
    if text:
        try:
            num = vals.astype(np.float64) if vals.size and not np.any(np.char.isalpha(vals)) else None
        except ValueError:
            num = None
    elif col.dtype.kind in "iuf":
        num = col.astype(np.float64)
    if num is not None:
        bad = ~np.isin(num, (0.0, 1.0, 2.0))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"{what}: column 'direction', row {i + 1}: {np.asarray(vals)[i].tolist()!r} is not a direction code 0..2 "
                             "(front, right, left). If the column holds compass bearings (degrees the wind comes "
                             "from), name it 'from_bearing_deg' (or pass from_bearing_deg='direction')",
                             arg=arg, index=i)
        return num.astype(np.int64)
    return np.array(vals.tolist(), dtype=object)


def _fmt_services(sky: Skyway, svc: np.ndarray) -> str:
    ids = sky.node_ids
    shown = ", ".join(f"({ids[sky.u[s]]}, {ids[sky.v[s]]})" for s in svc[:_SHOW].tolist())
    return shown + (", ..." if svc.size > _SHOW else "")


def read_wind(skyway: Skyway, source: Any, *, speed: str | None = None, direction: str | None = None,
              from_bearing_deg: str | None = None, key: WindKey | None = None, _arg: str = "source") -> ServiceWind:
    """Measured wind per service from a table.

    ``source`` is a CSV path (plain or gzipped), a pandas DataFrame, or a mapping of column name
    to array. Columns:

    * the speed (m/s): ``speed_mps`` (or ``wind_speed_mps``, ``speed``);
    * exactly one of ``from_bearing_deg`` (or ``wind_from_deg``: the compass bearing the wind
      comes from, degrees; needs coordinates) and ``direction`` (or ``wind_dir``: the relative
      direction per service, ``front``/``right``/``left`` or a code 0..2);
    * the key: ``u``, ``v`` node ids (a row per directed service; with bearings a row per road
      in either direction is enough, since an absolute wind holds both ways), or ``road`` (road
      index 0..n_roads-1; bearings only), or none (one row per service, or with bearings per
      road, in the skyway's order).

    ``speed``, ``direction``, ``from_bearing_deg`` name other columns; ``key`` forces the keying
    (``"uv"``, ``"road"`` or ``"order"``). Every service must get a wind: the error names the
    services missing and the rows that match nothing.
    """
    if not isinstance(skyway, Skyway):
        raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
    if key is not None and key not in ("uv", "road", "order"):
        raise InputError(f"key: expected 'uv', 'road', 'order' or None, got {key!r}", arg="key")
    names = dict(WIND_COLUMNS)
    for role, given in (("speed", speed), ("direction", direction), ("from", from_bearing_deg)):
        if given is not None:
            if not isinstance(given, str):
                raise TypeError(f"{'from_bearing_deg' if role == 'from' else role}: expected a column name, got {given!r}")
            names[role] = (given,)
    if direction is not None and from_bearing_deg is None:
        names.pop("from")
    if from_bearing_deg is not None and direction is None:
        names.pop("direction")
    arg = _arg
    cols, text, what = _columns(source, arg, names)
    if ("direction" in cols) == ("from" in cols):
        raise InputError(f"{what}: needs exactly one of the columns 'direction' (front/right/left or 0..2) or "
                         f"'from_bearing_deg' (compass degrees), found {'both' if 'direction' in cols else 'neither'}",
                         arg=arg)
    absolute = "from" in cols
    spd = _floats(cols["speed"], text, what, "speed_mps", arg)
    value = _floats(cols["from"], text, what, "from_bearing_deg", arg) if absolute else None
    dirs = None if absolute else _direction_codes(cols["direction"], text, what, arg)
    sky = skyway
    n, nr = sky.n_services, sky.n_roads
    if key is None:
        key = "uv" if ("u" in cols and "v" in cols) else "road" if "road" in cols else "order"
    if key == "uv" and not ("u" in cols and "v" in cols):
        raise InputError(f"{what}: key='uv' needs the columns 'u' and 'v'", arg=arg)
    if key == "road" and "road" not in cols:
        raise InputError(f"{what}: key='road' needs the column 'road'", arg=arg)
    if key == "order":
        rows = spd.shape[0]
        if rows == nr and rows != n and not absolute:
            raise InputError(f"{what}: has {rows} rows, one per road, but relative directions are per service (front "
                             f"one way is the back the other way): give {n} rows, or from_bearing_deg", arg=arg)
        if rows not in (n, nr):
            raise InputError(f"{what}: has {rows} rows but the network has {n} services (add u,v columns to key rows "
                             "by node ids, or a road column)", arg=arg)
        if absolute:
            return measured_wind(sky, spd, from_bearing_deg=value)
        return measured_wind(sky, spd, direction=dirs)
    if key == "road":
        if not absolute:
            raise InputError(f"{what}: rows keyed by road need from_bearing_deg; relative directions are per service "
                             "(key them by u,v)", arg=arg)
        rd = _floats(cols["road"], text, what, "road", arg)
        bad = ~((rd == np.round(rd)) & (rd >= 0) & (rd < nr))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"{what}: row {i + 1}: road {rd[i]!r} is not a road index 0..{nr - 1}", arg=arg, index=i)
        road = rd.astype(np.int64)
        svc_rows = [2 * road, 2 * road + 1]
        svc = np.concatenate(svc_rows)
        row_of = np.concatenate([np.arange(road.size), np.arange(road.size)])
    else:
        eu, ev = _ids(sky, cols["u"], cols["v"], text)
        try:
            iu = lookup(sky.node_ids, eu, "wind u")
            iv = lookup(sky.node_ids, ev, "wind v")
        except (InputError, ValueError, KeyError) as e:
            raise InputError(f"{what}: {e.args[0] if e.args else e}", arg=arg) from None
        m = max(sky.n_nodes, 1)
        k_svc = sky.u * m + sky.v
        order = np.argsort(k_svc)
        q = iu * m + iv
        pos = np.minimum(np.searchsorted(k_svc[order], q), max(n - 1, 0))
        found = k_svc[order][pos] == q if n else np.zeros(q.size, bool)
        if not np.all(found):
            i = int(np.argmax(~found))
            raise InputError(f"{what}: row {i + 1} ({cols['u'][i]}, {cols['v'][i]}) is not a service of the network",
                             arg=arg, index=i)
        svc = order[pos]
        row_of = np.arange(svc.size)
    counts = np.bincount(svc, minlength=n)
    if np.any(counts > 1):
        s = int(np.argmax(counts > 1))
        rows = (np.flatnonzero(svc == s) % max(spd.size, 1)) + 1
        raise InputError(f"{what}: service {s} ({sky.node_ids[sky.u[s]]}, {sky.node_ids[sky.v[s]]}) has {counts[s]} "
                         f"rows (rows {', '.join(map(str, rows.tolist()))})", arg=arg)
    src_row = np.full(n, -1, dtype=np.int64)
    src_row[svc] = row_of
    if absolute and key == "uv":  # an absolute wind holds both ways: fill a road's other direction
        partner = np.arange(n) ^ 1
        fill = (src_row < 0) & (src_row[partner] >= 0)
        src_row[fill] = src_row[partner[fill]]
    miss = np.flatnonzero(src_row < 0)
    if miss.size:
        hint = "" if absolute else " (relative directions are per service: give both directions of a road)"
        raise InputError(f"{what}: no wind for {miss.size} of {n} services, e.g. {_fmt_services(sky, miss)}{hint}",
                         arg=arg)
    if absolute:
        assert value is not None
        return measured_wind(sky, spd[src_row], from_bearing_deg=value[src_row])
    assert dirs is not None
    return measured_wind(sky, spd[src_row], direction=dirs[src_row])


def read_wind_csv(sky: Skyway, path: str | os.PathLike[str]) -> ServiceWind:
    """Measured wind from a CSV file: :func:`read_wind` with a path (errors name ``path``)."""
    return read_wind(sky, path, _arg="path")
