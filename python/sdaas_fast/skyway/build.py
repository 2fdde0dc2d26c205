"""Cleaning a network on the way in: ids, lengths, coordinates, stations, self-loops, duplicate
edges and connected components, all vectorized over the edges (policy in ``docs/skyway.md``).

The functions here return plain arrays (:class:`Roads`); :class:`~sdaas_fast.skyway.Skyway`
is built from them. Changes are warned about (:class:`~sdaas_fast.errors.SkywayWarning`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from .._geo import haversine_m
from .._input import as_float64
from ..errors import InputError, warn

__all__ = ["MAX_PADS", "PADS_KEYS", "POWER_KEYS", "Roads", "build", "components", "floats", "fmt_items", "from_arrays", "ids_array", "lookup",
           "node_id", "node_values", "stations_arrays"]

PADS_KEYS = ("pads", "charging_pads", "n_pads")
POWER_KEYS = ("charge_power_w", "charging_power_w")
_SHOW = 5  # how many dropped items a warning lists


class Roads(NamedTuple):
    """A cleaned network: the keyword arguments of the :class:`~sdaas_fast.skyway.Skyway`
    constructor (nodes, one entry per undirected road, and what was dropped)."""

    node_ids: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    road_u: np.ndarray
    road_v: np.ndarray
    length_fwd: np.ndarray
    length_rev: np.ndarray
    pads: np.ndarray | None
    charge_power_w: np.ndarray | None
    highway: np.ndarray | None
    dropped: dict[str, list[tuple[Any, ...]]]
    name: str


def node_id(node_ids: np.ndarray, i: Any) -> Any:
    """The id of node index ``i`` as a plain Python value."""
    x = node_ids[int(i)]
    return x.item() if isinstance(x, np.generic) else x


def fmt_items(items: Sequence[Any], total: int | None = None, k: int = _SHOW) -> str:
    """The first ``k`` items, and '...' when there are more (``total``, default ``len(items)``)."""
    shown = ", ".join(repr(x) if not isinstance(x, tuple) else "(" + ", ".join(map(_fmt_scalar, x)) + ")" for x in items[:k])
    return shown + (", ..." if (len(items) if total is None else total) > k else "")


def _fmt_scalar(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:g} m"
    return repr(x)



def _id_kind(x: Any) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "bool"
    if isinstance(x, (int, np.integer)):
        return "int"
    if isinstance(x, str):
        return "str"
    return type(x).__name__


def ids_array(ids: Sequence[Any], arg: str) -> np.ndarray:
    """Node ids as an int64 array (all ints) or an object array (all str, or all of one other
    hashable type such as tuples). Mixed types are a TypeError: they would be ambiguous in files."""
    kinds: dict[str, list[Any]] = {}
    for x in ids:
        kinds.setdefault(_id_kind(x), []).append(x)
        if len(kinds) > 1:
            break
    for i, x in enumerate(ids):
        if not isinstance(x, (int, str, np.integer)):
            try:
                hash(x)
            except TypeError:
                raise TypeError(f"{arg}[{i}]: {x!r} is not a node id (not hashable)") from None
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


MAX_PADS = 2**53
"""The largest pad count accepted (exact in float64 and int64); beyond the swarm size more pads
change nothing."""


def _is_number(v: Any) -> bool:
    """A real scalar (int, float, numpy real) or a numeric string; not bool, complex, lists."""
    if isinstance(v, (bool, np.bool_)):
        return False
    if isinstance(v, (int, float, np.integer, np.floating)):
        return True
    if isinstance(v, (str, bytes)):
        try:
            float(v)
        except ValueError:
            return False
        return True
    return False


def floats(arg: str, values: Sequence[Any], labels: Callable[[int], str]) -> np.ndarray:
    """Numbers (or numeric strings) to float64; None and '' are missing (NaN). Anything else
    (a list, a tuple, an array, a complex number, a bool, text) is an :class:`InputError`
    naming the attribute and the item: lists are never flattened into other items."""
    vals = [np.nan if v is None or (isinstance(v, str) and v.strip() == "") else v for v in values]
    if all(type(v) in (float, int) for v in vals):  # the common case, checked in one pass
        try:
            return np.array(vals, dtype=np.float64)
        except OverflowError:
            pass
    for i, v in enumerate(vals):
        if isinstance(v, float) and v != v:
            continue
        if isinstance(v, (list, tuple, set, frozenset, dict, np.ndarray)):
            raise InputError(f"{arg}: {labels(i)} has a non-numeric value {v!r} (a {type(v).__name__}; expected one "
                             "number, lists are not read as several values)", arg=arg, index=i)
        if not _is_number(v):
            raise InputError(f"{arg}: {labels(i)} has a non-numeric value {v!r}", arg=arg, index=i)
    try:
        out = np.array(vals, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:  # pragma: no cover - excluded above
        raise InputError(f"{arg}: could not read the values as numbers ({e})", arg=arg) from None
    if out.shape != (len(vals),):  # pragma: no cover - excluded above
        raise InputError(f"{arg}: expected one number per item, got shape {out.shape}", arg=arg)
    return out


def components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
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



def lookup(node_ids: np.ndarray, ids: np.ndarray, arg: str) -> np.ndarray:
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
        raise InputError(f"node_ids: duplicate node id {node_id(node_ids, sorter[i])!r}", arg="node_ids",
                         index=int(sorter[i + 1]))
    pos = np.searchsorted(sk, q)
    pos_c = np.minimum(pos, max(n - 1, 0))
    ok = (pos < n) & (sk[pos_c] == q) if n else np.zeros(q.shape[0], dtype=bool)
    if not np.all(ok):
        bad = np.flatnonzero(~ok)
        vals = [ids[i].item() if hasattr(ids[i], "item") else ids[i] for i in bad[:_SHOW].tolist()]
        raise InputError(f"{arg}: {bad.size} edges refer to nodes that are not in the node list, e.g. "
                         f"{fmt_items(vals, bad.size)} (edge {', '.join(map(str, bad[:_SHOW].tolist()))}{', ...' if bad.size > _SHOW else ''}, "
                         "counted from 0)", arg=arg, index=int(bad[0]))
    return np.asarray(sorter[pos], dtype=np.int64)


def node_values(arg: str, x: Any, n: int) -> np.ndarray:
    """One real number per node as float64: a 1-D array of length ``n`` (no reshaping, no
    complex numbers, no lossy casts)."""
    try:
        a = as_float64(arg, x)
    except TypeError:
        if np.asarray(x).dtype != object:
            raise
        a = floats(arg, list(np.asarray(x, dtype=object)), lambda i: f"node {i}")
    if a.shape != (n,):
        raise InputError(f"{arg}: expected {n} values (one per node), got {a.shape[0]}", arg=arg)
    return a


def stations_arrays(n: int, pads: Any, power: Any, node_ids: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    pd_arr = pw_arr = None
    if pads is not None:
        a = node_values("pads", pads, n)
        a = np.where(np.isnan(a), 0.0, a)
        bad = ~np.isfinite(a) | (a < 0) | (a != np.round(a)) | (a > MAX_PADS)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"pads: node {node_id(node_ids, i)!r} has {float(a[i]):g} pads; expected an "
                             f"integer 0 to {MAX_PADS}", arg="pads", index=i)
        pd_arr = a.astype(np.int64)
    if power is not None:
        p = node_values("charge_power_w", power, n)
        bad = ~np.isnan(p) & ~(np.isfinite(p) & (p > 0))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"charge_power_w: node {node_id(node_ids, i)!r} has {float(p[i]):g} W; expected a number > 0 (W)", arg="charge_power_w", index=i)
        pw_arr = p
    return pd_arr, pw_arr


def build(node_ids: np.ndarray, lat: np.ndarray, lon: np.ndarray, src: np.ndarray, dst: np.ndarray,
           length: np.ndarray, *, directed: bool, pads: np.ndarray | None, power: np.ndarray | None,
           highway: np.ndarray | None, name: str, edge_label: Callable[[int], str] | None = None) -> Roads:
    """Validation, lengths, self-loops and duplicates, all vectorized over the edges."""
    n = node_ids.shape[0]
    m = src.shape[0]
    label = edge_label or (lambda i: f"edge {i} ({node_id(node_ids, src[i])!r}, {node_id(node_ids, dst[i])!r})")
    has_xy = np.isfinite(lat) & np.isfinite(lon)
    if np.any(has_xy):
        bad = has_xy & ((np.abs(lat) > 90) | (np.abs(lon) > 180))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"coordinates: node {node_id(node_ids, i)!r} has lat {lat[i]}, lon {lon[i]}; expected "
                             "WGS84 degrees (lat in [-90, 90], lon in [-180, 180]); unproject projected graphs first",
                             arg="coordinates", index=i)
        if not np.all(has_xy):
            miss = np.flatnonzero(~has_xy)
            raise InputError(f"coordinates: {miss.size} of {n} nodes have no coordinates (x/y or lon/lat), e.g. "
                             f"{fmt_items([node_id(node_ids, i) for i in miss[:_SHOW].tolist()], miss.size)}"
                             "; give every node coordinates or none", arg="coordinates", index=int(miss[0]))
    coords = bool(n and np.all(has_xy))
    # lengths
    bad = np.isinf(length) | (length < 0)
    if np.any(bad):
        idx = np.flatnonzero(bad)
        raise InputError(f"length: {idx.size} edges have a negative or infinite length (m), e.g. "
                         f"{label(int(idx[0]))} = {length[idx[0]]}", arg="length", index=int(idx[0]))
    missing = np.isnan(length)
    if np.any(missing):
        if not coords:
            idx = np.flatnonzero(missing)
            if idx.size == m and not np.any(has_xy):
                raise InputError("graph: has neither node coordinates (x/y or lon/lat) nor edge lengths; "
                                 "one of them is needed to know how long each segment is", arg="length")
            raise InputError(f"length: {idx.size} edges have no length and the nodes have no coordinates to compute "
                             f"it from, e.g. {label(int(idx[0]))}", arg="length", index=int(idx[0]))
        length = length.copy()
        length[missing] = haversine_m(lat[src[missing]], lon[src[missing]], lat[dst[missing]], lon[dst[missing]])
    dropped: dict[str, list[tuple[Any, ...]]] = {}
    # self-loops
    loop = src == dst
    if np.any(loop):
        idx = np.flatnonzero(loop)
        items = [(node_id(node_ids, src[i]), node_id(node_ids, dst[i]), float(length[i])) for i in idx.tolist()]
        dropped["self_loops"] = items
        warn(f"dropped {idx.size} self-loops (u == v, not a segment): {fmt_items(items)}; see skyway.dropped['self_loops']")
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
        items = [(node_id(node_ids, s[i]), node_id(node_ids, d[i]), float(ln[i])) for i in dup.tolist()]
        dropped["duplicate_edges"] = items
        warn(f"merged {dup.size} duplicate edges (parallel to another edge between the same nodes"
              f"{' in the same direction' if directed else ''}; the shortest is kept): {fmt_items(items)}; "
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
    return Roads(node_ids=node_ids, lat=lat, lon=lon, road_u=s[road_e], road_v=d[road_e], length_fwd=fwd,
                 length_rev=rev, pads=pads, charge_power_w=power, highway=hw, dropped=dropped, name=name)


def _ids(arg: str, x: Any) -> np.ndarray:
    """Node ids as a 1-D array: numbers or hashable values (no lists, no ragged input)."""
    if isinstance(x, (str, bytes, dict)):
        raise TypeError(f"{arg}: expected an array of node ids, got {type(x).__name__}")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{arg}: cannot be read as an array of node ids ({e})") from None
    if a.dtype.kind == "c":
        raise TypeError(f"{arg}: complex numbers are not node ids")
    if a.dtype == object:
        for i, val in enumerate(a.reshape(-1).tolist()):
            try:
                hash(val)
            except TypeError:
                raise TypeError(f"{arg}[{i}]: {val!r} is not a node id (not hashable)") from None
    return a


def from_arrays(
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
) -> Roads:
    """The cleaned arrays of a network given as edge arrays; the arguments are those of
    :meth:`Skyway.from_arrays`, which documents them."""
    eu = _ids("u", u)
    ev = _ids("v", v)
    if eu.ndim != 1 or ev.shape != eu.shape:
        raise InputError(f"u, v: expected two 1-D arrays of the same length, got shapes {eu.shape} and {ev.shape}", arg="u, v")
    m = eu.shape[0]
    if node_ids is None:
        if lat is not None or lon is not None or pads is not None or charge_power_w is not None:
            raise InputError("node_ids: needed when lat/lon/pads/charge_power_w are given (to know their order)", arg="node_ids")
        if eu.dtype.kind in "iu" and ev.dtype.kind in "iu":
            ids = np.unique(np.concatenate([eu, ev]).astype(np.int64))
        else:
            both = [*eu.tolist(), *ev.tolist()]
            ids_arr = ids_array(both, "u, v")
            ids = np.array(sorted(set(ids_arr.tolist())), dtype=ids_arr.dtype) if m else np.zeros(0, np.int64)
        nid = ids
    else:
        if isinstance(node_ids, np.ndarray) and node_ids.ndim != 1:
            raise InputError(f"node_ids: expected a 1-D array of node ids, got shape {node_ids.shape}", arg="node_ids")
        nid = node_ids if isinstance(node_ids, np.ndarray) and node_ids.dtype in (np.int64, object) else ids_array(
            list(np.asarray(node_ids).tolist()) if not isinstance(node_ids, list) else node_ids, "node_ids")
    n = nid.shape[0]
    src = lookup(nid, eu, "u")
    dst = lookup(nid, ev, "v")

    def node_float(arg: str, x: Any, default: float) -> np.ndarray:
        if x is None:
            return np.full(n, default)
        return node_values(arg, x, n)

    la, lo = node_float("lat", lat, np.nan), node_float("lon", lon, np.nan)
    if (lat is None) != (lon is None):
        raise InputError("lat, lon: give both or neither", arg="lat, lon")
    if length_m is None:
        length = np.full(m, np.nan)
    else:
        length = floats("length_m", list(np.asarray(length_m, dtype=object)), lambda i: f"edge {i}") \
            if np.asarray(length_m).dtype == object else as_float64("length_m", length_m)
        if length.shape != (m,):
            raise InputError(f"length_m: expected {m} values (one per edge), got {length.shape[0]}", arg="length_m")
    hw = None if highway is None else np.asarray(highway, dtype=object).reshape(-1)
    if hw is not None and hw.shape != (m,):
        raise InputError(f"highway: expected {m} values (one per edge), got {hw.shape[0]}", arg="highway")
    pd_arr, pw_arr = stations_arrays(n, pads, charge_power_w, nid)
    return build(nid, la, lo, src, dst, length, directed=directed, pads=pd_arr, power=pw_arr,
                      highway=hw, name=name)
