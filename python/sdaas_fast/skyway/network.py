"""Skyway networks: directed services in arrays, built from networkx, osmnx, GraphML or CSV.

A :class:`Skyway` holds nodes (ids, WGS84 coordinates, optional charging pads) and *roads*
(undirected segments). A drone swarm can fly a road both ways, so every road gives two directed
services: service ``2k`` flies road ``k`` from ``road_u`` to ``road_v``, service ``2k + 1`` back.
Per service it stores the endpoints, length (m) and heading (initial great-circle bearing from u
to v, degrees clockwise from north), and a CSR adjacency (services grouped by their start node)
for routing. It carries its wind per service (:mod:`sdaas_fast.wind_synth`) and runs the core
selection on it (:meth:`Skyway.select`).

Input policy (see ``docs/skyway.md``):

* Lengths are taken from the data (edge ``length``, CSV ``length_m``); a missing length is the
  haversine distance between the endpoints (Earth radius 6,371,008.8 m). Non-numeric, negative
  or infinite lengths are a ``ValueError`` naming the edge.
* Self-loops are dropped; parallel edges between the same two nodes are merged, keeping the
  shortest. Both are warned about (:class:`SkywayWarning`, with how many and which) and recorded
  in :attr:`Skyway.dropped`. Zero-length segments are kept (they cost no energy) and warned
  about; their indices are in :attr:`Skyway.zero_length_roads`.
* In a directed input graph, the edges ``u->v`` and ``v->u`` are the two directions of one road
  and each service keeps its own direction's length; a one-way road is flown back at the same
  length.
* A disconnected network is kept whole, with a warning; :attr:`Skyway.component` labels the
  nodes (0 = the largest component) and :meth:`Skyway.largest_component` extracts it.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .wind_synth import ServiceWind

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    from .select import SelectionResult

__all__ = ["EARTH_RADIUS_M", "Skyway", "SkywayWarning", "bearing_deg", "haversine_m"]

EARTH_RADIUS_M = 6_371_008.8
"""Mean Earth radius (m), IUGG R1, used for haversine lengths and local projections."""

PADS_KEYS = ("pads", "charging_pads", "n_pads")
POWER_KEYS = ("charge_power_w", "charging_power_w")
_SHOW = 5  # how many dropped items a warning lists

Progress = Callable[[int], None]


class SkywayWarning(UserWarning):
    """Input was changed on the way in (items dropped or merged) or is unusual (disconnected,
    zero-length segments). The message says how many and which."""


# ----------------------------------------------------------------------------- geometry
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


# ----------------------------------------------------------------------------- helpers
def _fmt_items(items: Sequence[Any], total: int | None = None, k: int = _SHOW) -> str:
    """The first ``k`` items, and '...' when there are more (``total``, default ``len(items)``)."""
    shown = ", ".join(repr(x) if not isinstance(x, tuple) else "(" + ", ".join(map(_fmt_scalar, x)) + ")" for x in items[:k])
    return shown + (", ..." if (len(items) if total is None else total) > k else "")


def _fmt_scalar(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:g} m"
    return repr(x)


_PKG_DIR = str(Path(__file__).resolve().parent)


def _warn(msg: str) -> None:
    """Warns, attributing the warning to the first caller outside this package."""
    level = 2
    frame = sys._getframe(1)
    while frame is not None and str(Path(frame.f_code.co_filename).resolve().parent) == _PKG_DIR:
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    warnings.warn(msg, SkywayWarning, stacklevel=level)


def _id_kind(x: Any) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "bool"
    if isinstance(x, (int, np.integer)):
        return "int"
    if isinstance(x, str):
        return "str"
    return type(x).__name__


def _ids_array(ids: Sequence[Any], arg: str) -> np.ndarray:
    """Node ids as an int64 array (all ints) or an object array (all str, or all of one other
    hashable type such as tuples). Mixed types are a TypeError: they would be ambiguous in files."""
    kinds: dict[str, list[Any]] = {}
    for x in ids:
        kinds.setdefault(_id_kind(x), []).append(x)
        if len(kinds) > 1:
            break
    if len(kinds) > 1:
        # full count only on the error path
        kinds = {}
        for x in ids:
            kinds.setdefault(_id_kind(x), []).append(x)
        desc = "; ".join(f"{len(v)} {k} (e.g. {v[0]!r})" for k, v in kinds.items())
        raise TypeError(
            f"{arg}: node ids of mixed types ({desc}); they would be ambiguous in files. Relabel the graph "
            f"first, e.g. networkx.relabel_nodes(G, str) or networkx.convert_node_labels_to_integers(G)"
        )
    if not kinds or "int" in kinds:
        try:
            return np.array(list(ids), dtype=np.int64)
        except OverflowError:
            out = np.empty(len(ids), dtype=object)
            out[:] = list(ids)
            return out
    out = np.empty(len(ids), dtype=object)
    out[:] = list(ids)
    return out


def _floats(arg: str, values: Sequence[Any], labels: Callable[[int], str]) -> np.ndarray:
    """Numbers (or numeric strings) to float64; None and '' are missing (NaN). Anything else is a
    ValueError naming the item."""
    try:
        return np.array([np.nan if v is None or (isinstance(v, str) and v.strip() == "") else v for v in values],
                        dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        pass
    for i, v in enumerate(values):
        if v is None or (isinstance(v, str) and v.strip() == ""):
            continue
        try:
            if isinstance(v, bool):
                raise TypeError
            float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{arg}: {labels(i)} has a non-numeric value {v!r}") from None
    raise ValueError(f"{arg}: could not read the values as numbers")  # pragma: no cover


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Connected component label per node (vectorized hooking and pointer jumping), relabelled so
    that 0 is the largest component (ties: the one with the smallest node index)."""
    labels = np.arange(n, dtype=np.int64)
    if n == 0:
        return labels
    if u.size:
        while True:
            lu, lv = labels[u], labels[v]
            m = np.minimum(lu, lv)
            new = labels.copy()
            np.minimum.at(new, lu, m)
            np.minimum.at(new, lv, m)
            while True:
                nxt = new[new]
                if np.array_equal(nxt, new):
                    break
                new = nxt
            if np.array_equal(new, labels):
                break
            labels = new
    roots, inv, sizes = np.unique(labels, return_inverse=True, return_counts=True)
    order = np.lexsort((roots, -sizes))
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return np.asarray(rank[inv], dtype=np.int64)


# ----------------------------------------------------------------------------- CSV reading
def _open_text(path: str | os.PathLike[str]) -> io.TextIOBase:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file")
    if p.is_dir():
        raise IsADirectoryError(f"{p}: is a folder, expected a CSV file")
    with open(p, "rb") as fb:
        magic = fb.read(2)
    if magic == b"\x1f\x8b":
        return io.TextIOWrapper(gzip.open(p, "rb"), encoding="utf-8", newline="")
    return open(p, encoding="utf-8", newline="")  # noqa: SIM115


def _read_csv_columns(path: str | os.PathLike[str], what: str, want: Mapping[str, Sequence[str]],
                      optional: Mapping[str, Sequence[str]]) -> dict[str, np.ndarray]:
    """Reads the named columns of a CSV (optionally gzipped) as string arrays, in C (numpy's
    loadtxt), with no Python loop per row. ``want`` maps a key to accepted header names."""
    with _open_text(path) as f:
        header_line = f.readline()
        if not header_line.strip():
            raise ValueError(f"{what} file {path}: empty, expected a header line")
        header = [h.strip().lstrip("\ufeff") for h in next(csv.reader([header_line]))]
        cols: dict[str, int] = {}
        for key, names in [*want.items(), *optional.items()]:
            for nm in names:
                if nm in header:
                    cols[key] = header.index(nm)
                    break
            else:
                if key in want:
                    raise ValueError(
                        f"{what} file {path}: missing column {names[0]!r}"
                        + (f" (or {', '.join(map(repr, names[1:]))})" if len(names) > 1 else "")
                        + f"; columns are {header}"
                    )
        keys = list(cols)
        text = f.read()
    if not text.strip():
        return {k: np.zeros(0, dtype="U1") for k in keys}
    try:
        data = np.loadtxt(io.StringIO(text), delimiter=",", dtype=str, comments=None, quotechar='"',
                          usecols=[cols[k] for k in keys], ndmin=2)
    except ValueError as e:
        raise ValueError(f"{what} file {path}: cannot be read as CSV ({e})") from None
    return {k: np.char.strip(data[:, j]) for j, k in enumerate(keys)}


def _parse_float_column(arr: np.ndarray, what: str, path: Any, column: str) -> np.ndarray:
    missing = arr == ""
    filled = np.where(missing, "nan", arr)
    try:
        out = filled.astype(np.float64)
    except ValueError:
        for i, s in enumerate(filled.tolist()):  # error path only
            try:
                float(s)
            except ValueError:
                raise ValueError(f"{what} file {path}: column {column!r}, row {i + 1}: {s!r} is not a number") from None
        raise  # pragma: no cover
    return np.asarray(out, dtype=np.float64)


def _parse_ids(*arrs: np.ndarray) -> list[np.ndarray]:
    """Integer ids when every value in every array is an integer, else strings."""
    try:
        return [a.astype(np.int64) for a in arrs]
    except (ValueError, OverflowError):
        out = []
        for a in arrs:
            o = np.empty(a.shape[0], dtype=object)
            o[:] = a.tolist()
            out.append(o)
        return out


# ----------------------------------------------------------------------------- the class
class Skyway:
    """A skyway network as arrays of directed services.

    Build one with :meth:`from_networkx`, :meth:`from_csv`, :meth:`read_graphml`,
    :meth:`from_arrays` or :mod:`sdaas_fast.datasets`. Attributes (numpy arrays, read-only):

    Nodes (``n_nodes``): ``node_ids`` (int64, or object for str ids), ``lat``, ``lon`` (degrees;
    NaN when the input has no coordinates), ``pads`` (charging pads, 0 = no station),
    ``charge_power_w`` (W per pad, NaN where unknown), ``component`` (0 = largest).

    Roads (``n_roads``): ``road_u``, ``road_v`` (node indices), ``highway`` (or None).

    Services (``n_services = 2 n_roads``): ``u``, ``v`` (node indices), ``length_m`` (m),
    ``heading_deg`` (degrees clockwise from north; NaN without coordinates), ``road``.

    CSR adjacency: the services leaving node ``i`` are ``csr_services[indptr[i]:indptr[i + 1]]``.
    """

    def __init__(
        self,
        *,
        node_ids: np.ndarray,
        lat: np.ndarray,
        lon: np.ndarray,
        road_u: np.ndarray,
        road_v: np.ndarray,
        length_fwd: np.ndarray,
        length_rev: np.ndarray,
        pads: np.ndarray | None = None,
        charge_power_w: np.ndarray | None = None,
        highway: np.ndarray | None = None,
        dropped: dict[str, list[tuple[Any, ...]]] | None = None,
        name: str = "",
        warn: bool = True,
    ) -> None:
        """Low-level constructor from checked, deduplicated road arrays (use the ``from_*``
        constructors instead)."""
        n = node_ids.shape[0]
        r = road_u.shape[0]
        self.name = name
        self.node_ids = node_ids
        self.lat = np.asarray(lat, dtype=np.float64)
        self.lon = np.asarray(lon, dtype=np.float64)
        self.has_coordinates = bool(n > 0 and np.all(np.isfinite(self.lat)) and np.all(np.isfinite(self.lon)))
        self.pads = np.zeros(n, dtype=np.int64) if pads is None else np.asarray(pads, dtype=np.int64)
        self.charge_power_w = np.full(n, np.nan) if charge_power_w is None else np.asarray(charge_power_w, dtype=np.float64)
        self.road_u = np.asarray(road_u, dtype=np.int64)
        self.road_v = np.asarray(road_v, dtype=np.int64)
        self.highway = highway
        # services: 2k = road k forward, 2k + 1 = backward
        self.u = np.empty(2 * r, dtype=np.int64)
        self.v = np.empty(2 * r, dtype=np.int64)
        self.u[0::2], self.u[1::2] = self.road_u, self.road_v
        self.v[0::2], self.v[1::2] = self.road_v, self.road_u
        self.length_m = np.empty(2 * r, dtype=np.float64)
        self.length_m[0::2], self.length_m[1::2] = length_fwd, length_rev
        self.road = np.repeat(np.arange(r, dtype=np.int64), 2)
        if self.has_coordinates:
            self.heading_deg = bearing_deg(self.lat[self.u], self.lon[self.u], self.lat[self.v], self.lon[self.v])
        else:
            self.heading_deg = np.full(2 * r, np.nan)
        order = np.argsort(self.u, kind="stable")
        self.csr_services = order.astype(np.int64)
        self.indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(self.u, minlength=n), out=self.indptr[1:])
        self.component = _components(n, self.road_u, self.road_v)
        self.n_components = int(self.component.max()) + 1 if n else 0
        self.dropped: dict[str, list[tuple[Any, ...]]] = dict(dropped or {})
        zero = (self.length_m[0::2] == 0) | (self.length_m[1::2] == 0)
        self.zero_length_roads = np.flatnonzero(zero)
        for a in (self.node_ids, self.lat, self.lon, self.pads, self.charge_power_w, self.road_u, self.road_v,
                  self.u, self.v, self.length_m, self.road, self.heading_deg, self.csr_services, self.indptr,
                  self.component, self.zero_length_roads):
            a.setflags(write=False)
        self._wind: ServiceWind | None = None
        self.result: SelectionResult | None = None
        self._index: dict[Any, int] | None = None
        if warn:
            if self.zero_length_roads.size:
                z = self.zero_length_roads
                items = [(self._id(self.node_ids, self.road_u[k]), self._id(self.node_ids, self.road_v[k]))
                         for k in z[: _SHOW + 1].tolist()]
                _warn(f"{z.size} zero-length segments kept (they cost no energy): {_fmt_items(items, z.size)}; "
                      "see skyway.zero_length_roads")
            if self.n_components > 1:
                sizes = np.bincount(self.component)
                _warn(f"the network is disconnected: {self.n_components} components of sizes "
                      f"{_fmt_items(sizes.tolist())} nodes; keeping all (skyway.component labels them; "
                      "skyway.largest_component() keeps the largest)")

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.node_ids.shape[0])

    @property
    def n_roads(self) -> int:
        """Number of undirected roads (segments)."""
        return int(self.road_u.shape[0])

    @property
    def n_services(self) -> int:
        """Number of directed services, ``2 * n_roads``."""
        return int(self.u.shape[0])

    def __len__(self) -> int:
        return self.n_services

    def __repr__(self) -> str:
        w = None if self._wind is None else self._wind.model
        return (f"Skyway({self.name!r}, nodes={self.n_nodes}, roads={self.n_roads}, services={self.n_services}, "
                f"components={self.n_components}, wind={w!r})")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_arrays(
        cls,
        u: Any,
        v: Any,
        length_m: Any = None,
        *,
        node_ids: Any = None,
        lat: Any = None,
        lon: Any = None,
        pads: Any = None,
        charge_power_w: Any = None,
        highway: Any = None,
        directed: bool = False,
        name: str = "",
    ) -> Skyway:
        """A skyway from edge arrays.

        Args:
            u, v: edge endpoints, node ids (values of ``node_ids``) or, without ``node_ids``,
                any ids (the nodes are then the distinct ids, sorted).
            length_m: edge lengths (m); NaN or None where missing (then haversine).
            node_ids, lat, lon: nodes and their coordinates (degrees), optional.
            pads, charge_power_w: charging pads per node and charge power per pad (W), optional.
            highway: a label per edge (kept on the roads), optional.
            directed: the edges are directed (``u->v`` and ``v->u`` are one road's two directions,
                each with its own length).
        """
        eu = np.asarray(u)
        ev = np.asarray(v)
        if eu.ndim != 1 or ev.shape != eu.shape:
            raise ValueError(f"u, v: expected two 1-D arrays of the same length, got shapes {eu.shape} and {ev.shape}")
        m = eu.shape[0]
        if node_ids is None:
            if lat is not None or lon is not None or pads is not None or charge_power_w is not None:
                raise ValueError("node_ids: needed when lat/lon/pads/charge_power_w are given (to know their order)")
            if eu.dtype.kind in "iu" and ev.dtype.kind in "iu":
                ids = np.unique(np.concatenate([eu, ev]).astype(np.int64))
            else:
                both = [*eu.tolist(), *ev.tolist()]
                ids_arr = _ids_array(both, "u, v")
                ids = np.array(sorted(set(ids_arr.tolist())), dtype=ids_arr.dtype) if m else np.zeros(0, np.int64)
            nid = ids
        else:
            nid = node_ids if isinstance(node_ids, np.ndarray) and node_ids.dtype in (np.int64, object) else _ids_array(
                list(np.asarray(node_ids).tolist()) if not isinstance(node_ids, list) else node_ids, "node_ids")
        n = nid.shape[0]
        src = cls._lookup(nid, eu, "u")
        dst = cls._lookup(nid, ev, "v")

        def node_float(arg: str, x: Any, default: float) -> np.ndarray:
            if x is None:
                return np.full(n, default)
            a = np.asarray(x, dtype=np.float64).reshape(-1)
            if a.shape != (n,):
                raise ValueError(f"{arg}: expected {n} values (one per node), got {a.shape[0]}")
            return a

        la, lo = node_float("lat", lat, np.nan), node_float("lon", lon, np.nan)
        if (lat is None) != (lon is None):
            raise ValueError("lat, lon: give both or neither")
        if length_m is None:
            length = np.full(m, np.nan)
        else:
            length = _floats("length_m", list(np.asarray(length_m, dtype=object).reshape(-1)), lambda i: f"edge {i}") \
                if np.asarray(length_m).dtype.kind not in "fiu" else np.asarray(length_m, dtype=np.float64).reshape(-1)
            if length.shape != (m,):
                raise ValueError(f"length_m: expected {m} values (one per edge), got {length.shape[0]}")
        hw = None if highway is None else np.asarray(highway, dtype=object).reshape(-1)
        if hw is not None and hw.shape != (m,):
            raise ValueError(f"highway: expected {m} values (one per edge), got {hw.shape[0]}")
        pd_arr, pw_arr = cls._stations(n, pads, charge_power_w, nid)
        return cls._build(nid, la, lo, src, dst, length, directed=directed, pads=pd_arr, power=pw_arr,
                          highway=hw, name=name)

    @staticmethod
    def _lookup(node_ids: np.ndarray, ids: np.ndarray, arg: str) -> np.ndarray:
        """Indices of ``ids`` in ``node_ids`` (vectorized); unknown ids are a ValueError."""
        n = node_ids.shape[0]
        if ids.size == 0:
            return np.zeros(0, dtype=np.int64)
        if node_ids.dtype == object or ids.dtype.kind not in "iu":
            try:
                keys = np.array([str(x) for x in node_ids.tolist()]) if node_ids.dtype == object else node_ids.astype(str)
                q = np.array([str(x) for x in ids.tolist()]) if ids.dtype == object else ids.astype(str)
                if node_ids.dtype != object and ids.dtype.kind in "iu":
                    keys, q = node_ids, ids
            except Exception as e:  # pragma: no cover
                raise TypeError(f"{arg}: node ids cannot be compared ({e})") from None
        else:
            keys, q = node_ids, ids.astype(np.int64)
        sorter = np.argsort(keys, kind="stable")
        sk = keys[sorter]
        if n > 1 and np.any(sk[1:] == sk[:-1]):
            i = int(np.argmax(sk[1:] == sk[:-1]))
            raise ValueError(f"node_ids: duplicate node id {Skyway._id(node_ids, sorter[i])!r}")
        pos = np.searchsorted(sk, q)
        pos_c = np.minimum(pos, max(n - 1, 0))
        ok = (pos < n) & (sk[pos_c] == q) if n else np.zeros(q.shape[0], dtype=bool)
        if not np.all(ok):
            bad = np.flatnonzero(~ok)
            vals = [ids[i].item() if hasattr(ids[i], "item") else ids[i] for i in bad[:_SHOW].tolist()]
            raise ValueError(f"{arg}: {bad.size} edges refer to nodes that are not in the node list, e.g. "
                             f"{_fmt_items(vals, bad.size)} (edge {', '.join(map(str, bad[:_SHOW].tolist()))}{', ...' if bad.size > _SHOW else ''}, "
                             "counted from 0)")
        return np.asarray(sorter[pos], dtype=np.int64)

    @staticmethod
    def _stations(n: int, pads: Any, power: Any, node_ids: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        pd_arr = pw_arr = None
        if pads is not None:
            a = np.asarray(pads, dtype=np.float64).reshape(-1)
            if a.shape != (n,):
                raise ValueError(f"pads: expected {n} values (one per node), got {a.shape[0]}")
            a = np.where(np.isnan(a), 0.0, a)
            bad = ~np.isfinite(a) | (a < 0) | (a != np.round(a))
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ValueError(f"pads: node {Skyway._id(node_ids, i)!r} has {float(a[i]):g} pads; expected an integer >= 0")
            pd_arr = a.astype(np.int64)
        if power is not None:
            p = np.asarray(power, dtype=np.float64).reshape(-1)
            if p.shape != (n,):
                raise ValueError(f"charge_power_w: expected {n} values (one per node), got {p.shape[0]}")
            bad = ~np.isnan(p) & ~(np.isfinite(p) & (p > 0))
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ValueError(f"charge_power_w: node {Skyway._id(node_ids, i)!r} has {float(p[i]):g} W; expected a number > 0 (W)")
            pw_arr = p
        return pd_arr, pw_arr

    @classmethod
    def _build(cls, node_ids: np.ndarray, lat: np.ndarray, lon: np.ndarray, src: np.ndarray, dst: np.ndarray,
               length: np.ndarray, *, directed: bool, pads: np.ndarray | None, power: np.ndarray | None,
               highway: np.ndarray | None, name: str, edge_label: Callable[[int], str] | None = None) -> Skyway:
        """Validation, lengths, self-loops and duplicates, all vectorized over the edges."""
        n = node_ids.shape[0]
        m = src.shape[0]
        label = edge_label or (lambda i: f"edge {i} ({cls._id(node_ids, src[i])!r}, {cls._id(node_ids, dst[i])!r})")
        has_xy = np.isfinite(lat) & np.isfinite(lon)
        if np.any(has_xy):
            bad = has_xy & ((np.abs(lat) > 90) | (np.abs(lon) > 180))
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ValueError(f"coordinates: node {cls._id(node_ids, i)!r} has lat {lat[i]}, lon {lon[i]}; expected "
                                 "WGS84 degrees (lat in [-90, 90], lon in [-180, 180]); unproject projected graphs first")
            if not np.all(has_xy):
                miss = np.flatnonzero(~has_xy)
                raise ValueError(f"coordinates: {miss.size} of {n} nodes have no coordinates (x/y or lon/lat), e.g. "
                                 f"{_fmt_items([cls._id(node_ids, i) for i in miss[:_SHOW].tolist()], miss.size)}"
                                 "; give every node coordinates or none")
        coords = bool(n and np.all(has_xy))
        # lengths
        bad = np.isinf(length) | (length < 0)
        if np.any(bad):
            idx = np.flatnonzero(bad)
            raise ValueError(f"length: {idx.size} edges have a negative or infinite length (m), e.g. "
                             f"{label(int(idx[0]))} = {length[idx[0]]}")
        missing = np.isnan(length)
        if np.any(missing):
            if not coords:
                idx = np.flatnonzero(missing)
                if idx.size == m and not np.any(has_xy):
                    raise ValueError("graph: has neither node coordinates (x/y or lon/lat) nor edge lengths; "
                                     "one of them is needed to know how long each segment is")
                raise ValueError(f"length: {idx.size} edges have no length and the nodes have no coordinates to compute "
                                 f"it from, e.g. {label(int(idx[0]))}")
            length = length.copy()
            length[missing] = haversine_m(lat[src[missing]], lon[src[missing]], lat[dst[missing]], lon[dst[missing]])
        dropped: dict[str, list[tuple[Any, ...]]] = {}
        # self-loops
        loop = src == dst
        if np.any(loop):
            idx = np.flatnonzero(loop)
            items = [(cls._id(node_ids, src[i]), cls._id(node_ids, dst[i]), float(length[i])) for i in idx.tolist()]
            dropped["self_loops"] = items
            _warn(f"dropped {idx.size} self-loops (u == v, not a segment): {_fmt_items(items)}; see skyway.dropped['self_loops']")
        keep = np.flatnonzero(~loop)
        s, d, ln = src[keep], dst[keep], length[keep]
        # duplicates
        if directed:
            o = np.lexsort((keep, ln, d, s))
            first = np.ones(o.size, dtype=bool)
            first[1:] = (s[o][1:] != s[o][:-1]) | (d[o][1:] != d[o][:-1])
            kept_dir, dup = o[first], o[~first]
            a, b = np.minimum(s[kept_dir], d[kept_dir]), np.maximum(s[kept_dir], d[kept_dir])
            o2 = np.lexsort((keep[kept_dir], b, a))
            kd = kept_dir[o2]
            a2, b2 = a[o2], b[o2]
            start = np.ones(kd.size, dtype=bool)
            start[1:] = (a2[1:] != a2[:-1]) | (b2[1:] != b2[:-1])
            gi = np.flatnonzero(start)
            road_e = kd[gi]  # the first-appearing direction of each road
            has_twin = np.zeros(gi.size, dtype=bool)
            nxt = gi + 1
            in_range = nxt < kd.size
            has_twin[in_range] = ~start[nxt[in_range]]
            fwd = ln[road_e]
            rev = fwd.copy()
            rev[has_twin] = ln[kd[nxt[has_twin]]]
        else:
            a, b = np.minimum(s, d), np.maximum(s, d)
            o = np.lexsort((keep, ln, b, a))
            first = np.ones(o.size, dtype=bool)
            first[1:] = (a[o][1:] != a[o][:-1]) | (b[o][1:] != b[o][:-1])
            road_e, dup = o[first], o[~first]
            fwd = ln[road_e]
            rev = fwd
        if dup.size:
            dup = np.sort(dup)
            items = [(cls._id(node_ids, s[i]), cls._id(node_ids, d[i]), float(ln[i])) for i in dup.tolist()]
            dropped["duplicate_edges"] = items
            _warn(f"merged {dup.size} duplicate edges (parallel to another edge between the same nodes"
                  f"{' in the same direction' if directed else ''}; the shortest is kept): {_fmt_items(items)}; "
                  "see skyway.dropped['duplicate_edges']")
        # roads in the order their node pair first appears in the input
        pair = np.minimum(s, d) * max(n, 1) + np.maximum(s, d)
        uniq, inv = np.unique(pair, return_inverse=True)
        first_seen = np.full(uniq.size, np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(first_seen, inv.reshape(-1), keep)
        order = np.argsort(first_seen[np.searchsorted(uniq, pair[road_e])], kind="stable")
        road_e, fwd, rev = road_e[order], fwd[order], rev[order]
        hw = None if highway is None else highway[keep][road_e]
        if hw is not None:
            hw.setflags(write=False)
        return cls(node_ids=node_ids, lat=lat, lon=lon, road_u=s[road_e], road_v=d[road_e], length_fwd=fwd,
                   length_rev=rev, pads=pads, charge_power_w=power, highway=hw, dropped=dropped, name=name)

    @staticmethod
    def _id(node_ids: np.ndarray, i: Any) -> Any:
        x = node_ids[int(i)]
        return x.item() if isinstance(x, np.generic) else x

    @classmethod
    def from_networkx(cls, G: nx.Graph[Any], *, length: str = "length", name: str | None = None) -> Skyway:
        """A skyway from a networkx Graph, DiGraph, MultiGraph or MultiDiGraph (e.g. from osmnx).

        Node coordinates from ``x``/``y`` (osmnx) or ``lon``/``lat`` (degrees, WGS84); edge length
        from the ``length`` attribute (m), or haversine where it is missing. Charging stations from
        node attributes ``pads`` (or ``charging_pads``, ``n_pads``) and ``charge_power_w``
        (or ``charging_power_w``). Numeric strings (as in GraphML files) are accepted.
        """
        import networkx as nx  # type: ignore[import-untyped, unused-ignore]

        if not isinstance(G, nx.Graph):
            raise TypeError(f"G: expected a networkx graph, got {type(G).__name__}")
        crs = G.graph.get("crs")
        if crs is not None and str(crs).strip().lower() not in ("epsg:4326", "wgs84", "wgs 84", "+proj=longlat"):
            if "4326" not in str(crs):
                raise ValueError(f"G: coordinates are projected (crs={crs!s}); skyways need WGS84 degrees, e.g. "
                                 "osmnx.project_graph(G, to_latlong=True)")
        nodes = list(G.nodes)
        nid = _ids_array(nodes, "G")
        n = len(nodes)
        data = G.nodes
        xs: list[Any] = []
        ys: list[Any] = []
        pads: list[Any] = []
        power: list[Any] = []
        any_pads = any_power = False
        for node in nodes:
            a = data[node]
            if "x" in a or "y" in a:
                xs.append(a.get("x"))
                ys.append(a.get("y"))
            else:
                xs.append(a.get("lon"))
                ys.append(a.get("lat"))
            p = next((a[k] for k in PADS_KEYS if k in a), None)
            w = next((a[k] for k in POWER_KEYS if k in a), None)
            any_pads |= p is not None
            any_power |= w is not None
            pads.append(p)
            power.append(w)

        def node_label(i: int) -> str:
            return f"node {nodes[i]!r}"

        lon = _floats("x/lon", xs, node_label) if n else np.zeros(0)
        lat = _floats("y/lat", ys, node_label) if n else np.zeros(0)
        index = {node: i for i, node in enumerate(nodes)}
        if G.is_multigraph():
            edges = list(G.edges(keys=True, data=length, default=None))
            ekeys = [e[2] for e in edges]
            vals = [e[3] for e in edges]
        else:
            edges = list(G.edges(data=length, default=None))
            ekeys = [None] * len(edges)
            vals = [e[2] for e in edges]
        us = [e[0] for e in edges]
        vs = [e[1] for e in edges]
        src = np.fromiter((index[x] for x in us), dtype=np.int64, count=len(us))
        dst = np.fromiter((index[x] for x in vs), dtype=np.int64, count=len(vs))

        def edge_label(i: int) -> str:
            k = "" if ekeys[i] is None else f", key {ekeys[i]!r}"
            return f"edge ({us[i]!r}, {vs[i]!r}{k})"

        for i, val in enumerate(vals):
            if isinstance(val, bool):
                raise ValueError(f"length: {edge_label(i)} has a non-numeric length {val!r}")
        ln = _floats("length", vals, edge_label) if edges else np.zeros(0)
        highway = None
        if edges and any("highway" in dd for *_, dd in G.edges(data=True)):
            hv = [dd.get("highway") for *_, dd in G.edges(data=True)]
            highway = np.empty(len(hv), dtype=object)
            highway[:] = ["" if h is None else (",".join(map(str, h)) if isinstance(h, (list, tuple)) else str(h)) for h in hv]
        pd_arr, pw_arr = cls._stations(
            n, _floats("pads", pads, node_label) if any_pads else None,
            _floats("charge_power_w", power, node_label) if any_power else None, nid)
        nm = name if name is not None else str(G.graph.get("name", "") or "networkx graph")
        return cls._build(nid, lat, lon, src, dst, ln, directed=G.is_directed(), pads=pd_arr, power=pw_arr,
                          highway=highway, name=nm, edge_label=edge_label)

    @classmethod
    def from_csv(cls, nodes: str | os.PathLike[str] | None, edges: str | os.PathLike[str], *,
                 name: str | None = None) -> Skyway:
        """A skyway from CSV files (plain or gzipped), in the format of ``shared/data/networks``.

        ``nodes``: columns ``id``, ``lat``, ``lon`` (degrees; ``y``/``x`` also accepted), and
        optionally ``pads`` and ``charge_power_w`` (W). May be None when the edges have lengths.
        ``edges``: columns ``u``, ``v`` and optionally ``length_m`` (or ``length``; m, empty =
        haversine) and ``highway``. Undirected. Read in C by numpy, no Python loop per edge.
        """
        e = _read_csv_columns(edges, "edges", {"u": ("u", "source", "from"), "v": ("v", "target", "to")},
                              {"length": ("length_m", "length"), "highway": ("highway",)})
        if e["u"].size == 0:
            raise ValueError(f"edges file {edges}: has no rows")
        length = _parse_float_column(e["length"], "edges", edges, "length_m") if "length" in e else np.full(e["u"].size, np.nan)
        nm = name if name is not None else re.sub(r"_edges$", "", Path(edges).name.split(".")[0])
        hw = None
        if "highway" in e:
            hw = np.empty(e["highway"].size, dtype=object)
            hw[:] = e["highway"].tolist()
        if nodes is None:
            (eu, ev) = _parse_ids(e["u"], e["v"])
            ids = np.unique(np.concatenate([eu, ev])) if eu.dtype != object else np.array(
                sorted(set(eu.tolist()) | set(ev.tolist())), dtype=object)
            src, dst = cls._lookup(ids, eu, "u"), cls._lookup(ids, ev, "v")
            nan = np.full(ids.shape[0], np.nan)
            return cls._build(ids, nan, nan.copy(), src, dst, length, directed=False, pads=None, power=None,
                              highway=hw, name=nm)
        nd = _read_csv_columns(nodes, "nodes", {"id": ("id", "node", "osmid")},
                               {"lat": ("lat", "y"), "lon": ("lon", "x"), "pads": PADS_KEYS, "power": POWER_KEYS})
        if ("lat" in nd) != ("lon" in nd):
            raise ValueError(f"nodes file {nodes}: has only one of the columns 'lat' and 'lon'")
        ids, eu, ev = _parse_ids(nd["id"], e["u"], e["v"])
        k = ids.shape[0]
        lat = _parse_float_column(nd["lat"], "nodes", nodes, "lat") if "lat" in nd else np.full(k, np.nan)
        lon = _parse_float_column(nd["lon"], "nodes", nodes, "lon") if "lon" in nd else np.full(k, np.nan)
        pads = _parse_float_column(nd["pads"], "nodes", nodes, "pads") if "pads" in nd else None
        power = _parse_float_column(nd["power"], "nodes", nodes, "charge_power_w") if "power" in nd else None
        src, dst = cls._lookup(ids, eu, "edges u"), cls._lookup(ids, ev, "edges v")
        pd_arr, pw_arr = cls._stations(k, pads, power, ids)

        def edge_label(i: int) -> str:
            return f"edges file row {i + 1} ({cls._id(ids, src[i])!r}, {cls._id(ids, dst[i])!r})"

        return cls._build(ids, lat, lon, src, dst, length, directed=False, pads=pd_arr, power=pw_arr,
                          highway=hw, name=nm, edge_label=edge_label)

    @classmethod
    def read_graphml(cls, path: str | os.PathLike[str], *, node_type: type | None = None, name: str | None = None) -> Skyway:
        """A skyway from a GraphML file (e.g. written by osmnx or by :meth:`write`).

        GraphML node ids are text; they become ints when every id is an integer (``node_type``
        forces a type). Attributes stored as text (osmnx writes them so) are parsed as numbers.
        """
        import networkx as nx  # type: ignore[import-untyped, unused-ignore]

        p = Path(path)
        if not p.exists():
            raise FileNotFoundError(f"{p}: no such file")
        try:
            G = nx.read_graphml(p)
        except Exception as e:  # the XML parser's errors are varied
            raise ValueError(f"{p}: cannot be read as GraphML ({type(e).__name__}: {e})") from None
        if node_type is not None:
            G = nx.relabel_nodes(G, {x: node_type(x) for x in G.nodes})
        elif G.number_of_nodes() and all(isinstance(x, str) and re.fullmatch(r"-?\d+", x) for x in G.nodes):
            G = nx.relabel_nodes(G, {x: int(x) for x in G.nodes})
        if name is None:
            name = str(G.graph.get("name") or p.name.split(".")[0])
        return cls.from_networkx(G, name=name)

    # ------------------------------------------------------------------ queries
    def node_index(self, node_id: Any) -> int:
        """Index of a node given its id (KeyError if absent)."""
        if self._index is None:
            self._index = {self._id(self.node_ids, i): i for i in range(self.n_nodes)}
        try:
            return self._index[node_id]
        except KeyError:
            raise KeyError(f"node {node_id!r}: not in this skyway") from None

    def out_services(self, node: int) -> np.ndarray:
        """Services leaving node index ``node`` (CSR slice)."""
        return self.csr_services[self.indptr[node]:self.indptr[node + 1]]

    def service_midpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """(lat, lon) of each service's midpoint, the mean of its endpoints (degrees); the same
        point for both directions of a road. Fine for segments far shorter than the Earth."""
        a, b = self.road_u, self.road_v
        lat = 0.5 * (self.lat[a] + self.lat[b])
        dlon = np.mod(self.lon[b] - self.lon[a] + 180.0, 360.0) - 180.0
        lon = np.mod(self.lon[a] + 0.5 * dlon + 180.0, 360.0) - 180.0
        return np.repeat(lat, 2), np.repeat(lon, 2)

    def summary(self) -> dict[str, Any]:
        """Sizes, length statistics (m), connectivity, stations and dropped items."""
        ln = self.length_m[0::2]
        deg = np.diff(self.indptr)
        out: dict[str, Any] = {
            "name": self.name,
            "nodes": self.n_nodes,
            "roads": self.n_roads,
            "services": self.n_services,
            "components": self.n_components,
            "largest_component_nodes": int(np.count_nonzero(self.component == 0)) if self.n_nodes else 0,
            "isolated_nodes": int(np.count_nonzero(deg == 0)),
            "has_coordinates": self.has_coordinates,
            "stations": int(np.count_nonzero(self.pads > 0)),
            "zero_length_roads": int(self.zero_length_roads.size),
        }
        if ln.size:
            out.update(
                length_total_km=float(self.length_m.sum() / 2000.0),
                length_min_m=float(ln.min()),
                length_median_m=float(np.median(ln)),
                length_mean_m=float(ln.mean()),
                length_p95_m=float(np.percentile(ln, 95)),
                length_max_m=float(ln.max()),
                degree_mean=float(deg.mean()),
                degree_max=int(deg.max()),
            )
        if self.has_coordinates:
            out["bbox"] = (float(self.lat.min()), float(self.lon.min()), float(self.lat.max()), float(self.lon.max()))
        for k, items in self.dropped.items():
            out[f"dropped_{k}"] = len(items)
        return out

    # ------------------------------------------------------------------ wind
    @property
    def wind(self) -> ServiceWind | None:
        """The wind per service (:class:`~sdaas_fast.wind_synth.ServiceWind`), or None."""
        return self._wind

    @wind.setter
    def wind(self, w: ServiceWind | None) -> None:
        if w is not None:
            if not isinstance(w, ServiceWind):
                raise TypeError(f"wind: expected a ServiceWind (from paper_wind, field_wind or measured_wind), got {type(w).__name__}")
            if len(w) != self.n_services:
                raise ValueError(f"wind: has {len(w)} services but the skyway has {self.n_services}")
        self._wind = w

    def paper_wind(self, *, seed: int, weights: Sequence[float] | None = None,
                   direction_weights: Sequence[float] | None = None) -> Skyway:
        """Sets the paper's synthetic wind (:func:`~sdaas_fast.wind_synth.paper_wind`); returns self."""
        from .wind_synth import paper_wind

        self.wind = paper_wind(self, seed=seed, weights=weights, direction_weights=direction_weights)
        return self

    def field_wind(self, *, speed_mps: float, from_bearing_deg: float, seed: int, **kwargs: Any) -> Skyway:
        """Sets a smoothly varying prevailing wind (:func:`~sdaas_fast.wind_synth.field_wind`); returns self."""
        from .wind_synth import field_wind

        self.wind = field_wind(self, speed_mps=speed_mps, from_bearing_deg=from_bearing_deg, seed=seed, **kwargs)
        return self

    def measured_wind(self, speed_mps: Any, *, direction: Any = None, from_bearing_deg: Any = None) -> Skyway:
        """Sets measured wind arrays (:func:`~sdaas_fast.wind_synth.measured_wind`); returns self."""
        from .wind_synth import measured_wind

        self.wind = measured_wind(self, speed_mps, direction=direction, from_bearing_deg=from_bearing_deg)
        return self

    # ------------------------------------------------------------------ selection
    def select(self, *, wind: ServiceWind | None = None, **kwargs: Any) -> SelectionResult:
        """Runs :func:`sdaas_fast.select` on the services with the skyway's wind (or ``wind``).

        Keyword arguments are those of :func:`sdaas_fast.select` (``mode``, ``objective``,
        ``swarm``, ``table``, ``wind_scaling``, ...). The wind speed passed is
        :attr:`ServiceWind.select_speed_mps` (the tail-wind rule applied, unsafe wind kept unsafe).
        The result is also kept as :attr:`result` for :meth:`to_networkx` and :meth:`write`.
        """
        from .formation import FormationTable
        from .select import select as core_select

        w = wind if wind is not None else self._wind
        if w is None:
            raise ValueError("wind: this skyway has no wind; set one first, e.g. skyway.paper_wind(seed=0), "
                             "skyway.field_wind(speed_mps=8, from_bearing_deg=270, seed=0) or skyway.measured_wind(...)")
        if len(w) != self.n_services:
            raise ValueError(f"wind: has {len(w)} services but the skyway has {self.n_services}")
        table = kwargs.get("table")
        codes = w.codes_for(table if isinstance(table, FormationTable) else FormationTable.paper())
        res = core_select(self.length_m, w.select_speed_mps, codes, **kwargs)
        self.result = res
        return res

    def largest_component(self) -> Skyway:
        """A new skyway with only the largest connected component (wind kept, result dropped).
        The nodes left out are recorded in ``dropped['outside_largest_component']``."""
        node_keep = self.component == 0
        road_keep = node_keep[self.road_u]
        new_index = np.cumsum(node_keep) - 1
        dropped = dict(self.dropped)
        out_nodes = np.flatnonzero(~node_keep)
        if out_nodes.size:
            dropped["outside_largest_component"] = [(self._id(self.node_ids, i),) for i in out_nodes.tolist()]
        sky = Skyway(
            node_ids=self.node_ids[node_keep], lat=self.lat[node_keep], lon=self.lon[node_keep],
            road_u=new_index[self.road_u[road_keep]], road_v=new_index[self.road_v[road_keep]],
            length_fwd=self.length_m[0::2][road_keep], length_rev=self.length_m[1::2][road_keep],
            pads=self.pads[node_keep], charge_power_w=self.charge_power_w[node_keep],
            highway=None if self.highway is None else self.highway[road_keep],
            dropped=dropped, name=self.name, warn=False)
        if self._wind is not None:
            sky.wind = self._wind.take(np.repeat(road_keep, 2))
        return sky

    # ------------------------------------------------------------------ output
    def _node_id_list(self, index: np.ndarray) -> list[Any]:
        ids: list[Any] = self.node_ids[index].tolist()
        return ids

    def result_table(self, result: SelectionResult | None = None) -> dict[str, np.ndarray]:
        """One row per service: ids, geometry, wind and (when there is one) the selection result.

        Columns: service, u, v (node ids), road, length_m, heading_deg; with wind: wind_speed_mps,
        wind_dir, head_mps, cross_mps, drag_wind_mps (and wind_from_deg when known); with a result:
        selected, formation, energy_j, reason, worst_fraction, min_reserve_j.
        """
        res = result if result is not None else self.result
        if res is not None and len(res) != self.n_services:
            raise ValueError(f"result: has {len(res)} services but the skyway has {self.n_services}")
        ids_u = self.node_ids[self.u]
        ids_v = self.node_ids[self.v]
        cols: dict[str, np.ndarray] = {
            "service": np.arange(self.n_services, dtype=np.int64),
            "u": ids_u,
            "v": ids_v,
            "road": self.road,
            "length_m": self.length_m,
            "heading_deg": self.heading_deg,
        }
        if self.highway is not None:
            cols["highway"] = self.highway[self.road]
        w = self._wind
        if w is not None:
            cols["wind_speed_mps"] = w.speed_mps
            if w.from_bearing_deg is not None:
                cols["wind_from_deg"] = w.from_bearing_deg
            cols["wind_dir"] = w.direction_names
            cols["head_mps"] = w.head_mps
            cols["cross_mps"] = w.cross_mps
            cols["drag_wind_mps"] = w.drag_speed_mps
        if res is not None:
            cols["selected"] = res.selected
            cols["formation"] = res.formation_names
            cols["energy_j"] = res.energy_j
            cols["reason"] = res.reason_labels
            cols["worst_fraction"] = res.worst_fraction
            cols["min_reserve_j"] = res.min_reserve_j
        return cols

    def to_networkx(self, result: SelectionResult | None = None, *, progress: Progress | None = None) -> nx.DiGraph[Any]:
        """A networkx DiGraph with one edge per directed service, osmnx-style: nodes carry ``x``
        (lon), ``y`` (lat), and ``pads``/``charge_power_w`` for stations; edges carry
        ``length`` (m) and every column of :meth:`result_table` (the selection results when there
        is a result). ``G.graph['crs']`` is ``'EPSG:4326'`` when there are coordinates.
        ``progress`` is called with the number of edges added, chunk by chunk."""
        import networkx as nx  # type: ignore[import-untyped, unused-ignore]

        G: nx.DiGraph[Any] = nx.DiGraph(name=self.name)
        if self.has_coordinates:
            G.graph["crs"] = "EPSG:4326"
        ids = self._node_id_list(np.arange(self.n_nodes))
        node_attrs: dict[str, list[Any]] = {"component": self.component.tolist()}
        if self.has_coordinates:
            node_attrs["x"] = self.lon.tolist()
            node_attrs["y"] = self.lat.tolist()
        station = self.pads > 0
        if np.any(station):
            node_attrs["pads"] = self.pads.tolist()
        if np.any(~np.isnan(self.charge_power_w)):
            node_attrs["charge_power_w"] = self.charge_power_w.tolist()
        keys = list(node_attrs)
        G.add_nodes_from(
            (i, {k: v for k, v in zip(keys, vals, strict=True) if not (k == "charge_power_w" and v != v)})
            for i, *vals in zip(ids, *node_attrs.values(), strict=True))
        cols = self.result_table(result)
        cols = {("length" if k == "length_m" else k): v for k, v in cols.items() if k not in ("u", "v")}
        us = self._node_id_list(self.u)
        vs = self._node_id_list(self.v)
        names = list(cols)
        lists = [np.asarray(c).tolist() for c in cols.values()]
        chunk = 20_000
        for start in range(0, self.n_services, chunk):
            stop = min(start + chunk, self.n_services)
            G.add_edges_from(
                (us[i], vs[i], {nm: lst[i] for nm, lst in zip(names, lists, strict=True)}) for i in range(start, stop))
            if progress is not None:
                progress(stop - start)
        return G

    def write(self, path: str | os.PathLike[str], result: SelectionResult | None = None, *,
              format: str | None = None, progress: Progress | None = None) -> Path:
        """Writes the services (and the selection result) to a file.

        ``format``: ``"csv"`` (also ``.csv.gz``), ``"parquet"`` (needs pyarrow) or ``"graphml"``;
        by default from the file name's extension. Returns the path written.
        """
        p = Path(path)
        fmt = format if format is not None else _format_from_name(p.name)
        if fmt not in FORMATS:
            raise ValueError(f"format: expected one of {FORMATS}, got {fmt!r}")
        if fmt == "csv":
            write_csv(p, self.result_table(result), progress=progress)
        elif fmt == "parquet":
            write_parquet(p, self.result_table(result))
            if progress is not None:
                progress(self.n_services)
        else:
            write_graphml(p, self, result, progress=progress)
        return p


FORMATS = ("csv", "parquet", "graphml")


def _format_from_name(name: str) -> str:
    low = name.lower()
    for ext, fmt in ((".csv", "csv"), (".csv.gz", "csv"), (".parquet", "parquet"), (".pq", "parquet"),
                     (".graphml", "graphml"), (".graphml.gz", "graphml")):
        if low.endswith(ext):
            return fmt
    raise ValueError(f"output {name!r}: unknown format; use a .csv, .csv.gz, .parquet or .graphml name, or give format=")


def write_csv(path: str | os.PathLike[str] | io.TextIOBase, cols: Mapping[str, np.ndarray], *,
              progress: Progress | None = None, chunk: int = 50_000) -> None:
    """Writes columns to CSV (gzipped when the name ends in .gz); booleans as true/false."""
    names = list(cols)
    n = len(next(iter(cols.values()))) if cols else 0

    def conv(a: np.ndarray) -> list[Any]:
        vals: list[Any] = a.tolist()
        if a.dtype == bool:
            return ["true" if x else "false" for x in vals]
        if a.dtype.kind == "f":
            return [("" if x != x else repr(x)) for x in vals]
        return vals

    def emit(f: Any) -> None:
        wr = csv.writer(f, lineterminator="\n")
        wr.writerow(names)
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            wr.writerows(zip(*(conv(np.asarray(cols[k][start:stop])) for k in names), strict=True))
            if progress is not None:
                progress(stop - start)

    if isinstance(path, io.TextIOBase):
        emit(path)
        return
    p = Path(path)
    if p.name.lower().endswith(".gz"):
        with gzip.open(p, "wt", encoding="utf-8", newline="") as f:
            emit(f)
    else:
        with open(p, "w", encoding="utf-8", newline="") as f:
            emit(f)


def write_parquet(path: str | os.PathLike[str], cols: Mapping[str, np.ndarray]) -> None:
    """Writes columns to Parquet (needs pyarrow: ``pip install 'sdaas-fast[io]'``)."""
    try:
        import pyarrow as pa  # type: ignore[import-untyped, unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        raise ValueError("Parquet output needs pyarrow, which is not installed: pip install 'sdaas-fast[io]' "
                         "(or pip install pyarrow), or write .csv / .graphml") from None
    arrays = {}
    for k, a in cols.items():
        arr = np.asarray(a)
        arrays[k] = pa.array(arr.tolist()) if arr.dtype == object else pa.array(arr)
    pq.write_table(pa.table(arrays), str(path))


def _graphml_type(a: np.ndarray) -> str:
    k = a.dtype.kind
    if a.dtype == bool:
        return "boolean"
    if k in "iu":
        return "long"
    if k == "f":
        return "double"
    return "string"


def write_graphml(path: str | os.PathLike[str], sky: Skyway, result: SelectionResult | None = None, *,
                  progress: Progress | None = None, chunk: int = 20_000) -> None:
    """Writes the skyway as a directed GraphML graph, the same graph as :meth:`Skyway.to_networkx`
    (typed attributes; readable by ``networkx.read_graphml`` and :meth:`Skyway.read_graphml`).
    Streams the XML (far faster than networkx's writer on large graphs); ``.gz`` names are gzipped."""
    from xml.sax.saxutils import escape, quoteattr

    node_cols: dict[str, np.ndarray] = {"component": sky.component}
    if sky.has_coordinates:
        node_cols["x"] = sky.lon
        node_cols["y"] = sky.lat
    if np.any(sky.pads > 0):
        node_cols["pads"] = sky.pads
    if np.any(~np.isnan(sky.charge_power_w)):
        node_cols["charge_power_w"] = sky.charge_power_w
    edge_cols = {("length" if k == "length_m" else k): np.asarray(v) for k, v in sky.result_table(result).items()
                 if k not in ("u", "v")}

    def text(vals: list[Any], kind: str) -> list[str]:
        if kind == "boolean":
            return ["true" if x else "false" for x in vals]
        if kind == "double":
            return [repr(float(x)) for x in vals]
        if kind == "long":
            return [str(int(x)) for x in vals]
        return [escape(str(x)) for x in vals]

    def emit(f: Any) -> None:
        f.write('<?xml version="1.0" encoding="utf-8"?>\n<graphml xmlns="http://graphml.graphdrawing.org/xmlns" '
                'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:schemaLocation="http://graphml.graphdrawing.org/xmlns '
                'http://graphml.graphdrawing.org/xmlns/1.0/graphml.xsd">\n')
        f.write('<key id="g0" for="graph" attr.name="name" attr.type="string" />\n')
        if sky.has_coordinates:
            f.write('<key id="g1" for="graph" attr.name="crs" attr.type="string" />\n')
        node_keys = []  # (key id, type, omit NaN values)
        for j, (nm, a) in enumerate(node_cols.items()):
            t = _graphml_type(a)
            node_keys.append((f"n{j}", t, nm == "charge_power_w"))
            f.write(f'<key id="n{j}" for="node" attr.name={quoteattr(nm)} attr.type="{t}" />\n')
        edge_keys = []
        for j, (nm, a) in enumerate(edge_cols.items()):
            t = _graphml_type(a)
            edge_keys.append((f"e{j}", t))
            f.write(f'<key id="e{j}" for="edge" attr.name={quoteattr(nm)} attr.type="{t}" />\n')
        f.write('<graph edgedefault="directed">\n')
        f.write(f'<data key="g0">{escape(sky.name)}</data>\n')
        if sky.has_coordinates:
            f.write('<data key="g1">EPSG:4326</data>\n')
        ids = [escape(str(x)) for x in sky.node_ids.tolist()]
        ncols = [text(np.asarray(a).tolist(), t) for (_, t, _), a in zip(node_keys, node_cols.values(), strict=True)]
        for i, nid in enumerate(ids):
            data = "".join(f'<data key="{k}">{col[i]}</data>' for (k, _, omit_nan), col in zip(node_keys, ncols, strict=True)
                           if not (omit_nan and col[i] == "nan"))
            f.write(f'<node id="{nid}">{data}</node>\n')
        us, vs = sky.u.tolist(), sky.v.tolist()
        n = sky.n_services
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            cols = [text(np.asarray(a[start:stop]).tolist(), t) for (_, t), a in zip(edge_keys, edge_cols.values(), strict=True)]
            lines = []
            for r in range(stop - start):
                data = "".join(f'<data key="{k}">{col[r]}</data>' for (k, _), col in zip(edge_keys, cols, strict=True))
                lines.append(f'<edge source="{ids[us[start + r]]}" target="{ids[vs[start + r]]}">{data}</edge>\n')
            f.write("".join(lines))
            if progress is not None:
                progress(stop - start)
        f.write("</graph>\n</graphml>\n")

    p = Path(path)
    if p.name.lower().endswith(".gz"):
        with gzip.open(p, "wt", encoding="utf-8") as f:
            emit(f)
    else:
        with open(p, "w", encoding="utf-8") as f:
            emit(f)
