"""CSV networks (plain or gzipped, the format of ``shared/data/networks``), CSV service tables,
(measured wind from CSV: :mod:`sdaas_fast.io.wind`). Read in C by numpy, no Python loop per row."""

from __future__ import annotations

import csv
import gzip
import io
import os
import re
import warnings
import zlib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_open
from ..errors import InputError
from ..skyway import Skyway
from ..skyway.build import PADS_KEYS, POWER_KEYS, build, lookup, node_id, stations_arrays

__all__ = ["Progress", "read_csv", "read_csv_columns", "write_csv"]

Progress = Callable[[int], None]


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


def _read_text(path: str | os.PathLike[str], what: str) -> tuple[str, str]:
    """The header line and the rest of a CSV file, decoded. Files that are not UTF-8 text
    (binary, another encoding, a truncated or corrupt gzip) are an :class:`InputError` naming
    the path."""
    try:
        with _open_text(path) as f:
            header_line = f.readline()
            text = f.read()
    except UnicodeDecodeError as e:
        raise InputError(f"{what} file {path}: is not UTF-8 text (byte {e.object[e.start:e.start + 1]!r} at offset "
                         f"{e.start}); save it as UTF-8 CSV", arg=what) from None
    except (EOFError, zlib.error, gzip.BadGzipFile) as e:
        raise InputError(f"{what} file {path}: is a truncated or corrupt gzip file ({e or type(e).__name__})",
                         arg=what) from None
    if "\x00" in header_line or "\x00" in text:
        raise InputError(f"{what} file {path}: contains NUL bytes; it looks like a binary file, not CSV text", arg=what)
    return header_line, text


def _check_fields(text: str, n_header: int, what: str, path: Any) -> None:
    """Every data row has as many fields as the header (blank lines are skipped)."""
    counts = np.fromiter((len(r) for r in csv.reader(io.StringIO(text, newline=""))), dtype=np.int64)
    counts = counts[counts > 0]
    bad = np.flatnonzero(counts != n_header)
    if bad.size:
        i = int(bad[0])
        k = int(counts[i])
        raise InputError(f"{what} file {path}: cannot be read as CSV: row {i + 1} has {k} field{'s' if k != 1 else ''} but the header has "
                         f"{n_header} ({'more' if k > n_header else 'fewer'} than the header)", arg=what, index=i)


def read_csv_columns(path: str | os.PathLike[str], what: str, want: Mapping[str, Sequence[str]],
                      optional: Mapping[str, Sequence[str]]) -> dict[str, np.ndarray]:
    """Reads the named columns of a CSV (optionally gzipped) as string arrays, in C (numpy's
    loadtxt), with no Python loop per row. ``want`` maps a key to accepted header names.
    Every row must have as many fields as the header."""
    header_line, text = _read_text(path, what)
    if not header_line.strip():
        raise InputError(f"{what} file {path}: empty, expected a header line", arg=what)
    header = [h.strip().lstrip("\ufeff") for h in next(csv.reader([header_line]))]
    cols: dict[str, int] = {}
    for key, names in [*want.items(), *optional.items()]:
        for nm in names:
            if nm in header:
                cols[key] = header.index(nm)
                break
        else:
            if key in want:
                raise InputError(
                    f"{what} file {path}: missing column {names[0]!r}"
                    + (f" (or {', '.join(map(repr, names[1:]))})" if len(names) > 1 else "")
                    + f"; columns are {header}", arg=what)
    keys = list(cols)
    if not text.strip():
        return {k: np.zeros(0, dtype="U1") for k in keys}
    _check_fields(text, len(header), what, path)
    try:
        with warnings.catch_warnings():  # numpy notes that blank lines are not counted as rows
            warnings.filterwarnings("ignore", message="Input line", category=UserWarning)
            data = np.loadtxt(io.StringIO(text), delimiter=",", dtype=str, comments=None, quotechar='"',
                              usecols=[cols[k] for k in keys], ndmin=2)
    except ValueError as e:
        raise InputError(f"{what} file {path}: cannot be read as CSV ({e})", arg=what) from None
    return {k: np.char.strip(data[:, j]) for j, k in enumerate(keys)}


def parse_float_column(arr: np.ndarray, what: str, path: Any, column: str) -> np.ndarray:
    missing = arr == ""
    filled = np.where(missing, "nan", arr)
    try:
        out = filled.astype(np.float64)
    except ValueError:
        for i, s in enumerate(filled.tolist()):  # error path only
            try:
                float(s)
            except ValueError:
                raise InputError(f"{what} file {path}: column {column!r}, row {i + 1}: {s!r} is not a number", arg=what,
                                 index=i) from None
        raise  # pragma: no cover
    return np.asarray(out, dtype=np.float64)


def parse_ids(*arrs: np.ndarray) -> list[np.ndarray]:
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



def read_csv(nodes: str | os.PathLike[str] | None, edges: str | os.PathLike[str], *,
                name: str | None = None) -> Skyway:
    """A skyway from CSV files (plain or gzipped), in the format of ``shared/data/networks``.

    ``nodes``: columns ``id``, ``lat``, ``lon`` (degrees; ``y``/``x`` also accepted), and
    optionally ``pads`` and ``charge_power_w`` (W). May be None when the edges have lengths.
    ``edges``: columns ``u``, ``v`` and optionally ``length_m`` (or ``length``; m, empty =
    haversine) and ``highway``. Undirected. Read in C by numpy, no Python loop per edge.
    """
    e = read_csv_columns(edges, "edges", {"u": ("u", "source", "from"), "v": ("v", "target", "to")},
                          {"length": ("length_m", "length"), "highway": ("highway",),
                           "other_unit": ("length_km", "length_mi", "length_ft", "length_miles", "km")})
    if "other_unit" in e and "length" not in e:
        header = next(csv.reader([_read_text(edges, "edges")[0]]))
        col = next(h.strip() for h in header if h.strip() in ("length_km", "length_mi", "length_ft", "length_miles", "km"))
        raise InputError(f"edges file {edges}: column {col!r} is not read: sdaas_fast reads edge lengths in metres from "
                         f"a 'length_m' (or 'length') column. Convert it to metres under that name, or drop it to "
                         "use haversine lengths from the node coordinates", arg="edges")
    e.pop("other_unit", None)
    if e["u"].size == 0:
        raise InputError(f"edges file {edges}: has no rows", arg="edges")
    length = parse_float_column(e["length"], "edges", edges, "length_m") if "length" in e else np.full(e["u"].size, np.nan)
    nm = name if name is not None else re.sub(r"_edges$", "", Path(edges).name.split(".")[0])
    hw = None
    if "highway" in e:
        hw = np.empty(e["highway"].size, dtype=object)
        hw[:] = e["highway"].tolist()
    if nodes is None:
        (eu, ev) = parse_ids(e["u"], e["v"])
        ids = np.unique(np.concatenate([eu, ev])) if eu.dtype != object else np.array(
            sorted(set(eu.tolist()) | set(ev.tolist())), dtype=object)
        src, dst = lookup(ids, eu, "u"), lookup(ids, ev, "v")
        nan = np.full(ids.shape[0], np.nan)
        return Skyway._from_roads(build(ids, nan, nan.copy(), src, dst, length, directed=False, pads=None, power=None,
                          highway=hw, name=nm))
    nd = read_csv_columns(nodes, "nodes", {"id": ("id", "node", "osmid")},
                           {"lat": ("lat", "y"), "lon": ("lon", "x"), "pads": PADS_KEYS, "power": POWER_KEYS})
    if ("lat" in nd) != ("lon" in nd):
        raise InputError(f"nodes file {nodes}: has only one of the columns 'lat' and 'lon'", arg="nodes")
    ids, eu, ev = parse_ids(nd["id"], e["u"], e["v"])
    k = ids.shape[0]
    lat = parse_float_column(nd["lat"], "nodes", nodes, "lat") if "lat" in nd else np.full(k, np.nan)
    lon = parse_float_column(nd["lon"], "nodes", nodes, "lon") if "lon" in nd else np.full(k, np.nan)
    pads = parse_float_column(nd["pads"], "nodes", nodes, "pads") if "pads" in nd else None
    power = parse_float_column(nd["power"], "nodes", nodes, "charge_power_w") if "power" in nd else None
    src, dst = lookup(ids, eu, "edges u"), lookup(ids, ev, "edges v")
    pd_arr, pw_arr = stations_arrays(k, pads, power, ids)

    def edge_label(i: int) -> str:
        return f"edges file row {i + 1} ({node_id(ids, src[i])!r}, {node_id(ids, dst[i])!r})"

    return Skyway._from_roads(build(ids, lat, lon, src, dst, length, directed=False, pads=pd_arr, power=pw_arr,
                      highway=hw, name=nm, edge_label=edge_label))


def write_csv(path: str | os.PathLike[str] | io.TextIOBase, cols: Mapping[str, np.ndarray], *,
              progress: Progress | None = None, chunk: int = 50_000, gzipped: bool | None = None) -> None:
    """Writes columns to CSV (gzipped when ``gzipped``, by default when the name ends in .gz);
    booleans as true/false. A path is written atomically (a temporary file, then a rename)."""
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
    gz = p.name.lower().endswith(".gz") if gzipped is None else bool(gzipped)
    with atomic_open(p, "w", encoding="utf-8", newline="", gzipped=gz) as f:
        emit(f)
