"""GraphML: read a skyway (e.g. written by osmnx or by :func:`write_graphml`), and write the
services with their wind and selection results as a typed, streamed directed GraphML graph."""

from __future__ import annotations

import bz2
import gzip
import io
import os
import re
import xml.etree.ElementTree as ET
import zlib
from xml.sax.saxutils import escape, quoteattr
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_open
from ..errors import InputError
from ..skyway import Skyway
from .csv import Progress
from .networkx import from_networkx
from .table import result_table

if TYPE_CHECKING:  # pragma: no cover
    from ..selection.result import SelectionResult
    from ..wind.service import ServiceWind

__all__ = ["check_graphml", "read_graphml", "write_graphml", "xml_attr", "xml_text"]


def read_graphml(path: str | os.PathLike[str], *, node_type: type | None = None, name: str | None = None) -> Skyway:
    """A skyway from a GraphML file (e.g. written by osmnx or by :func:`sdaas_fast.io.write`).

    GraphML node ids are text; they become ints when every id is an integer (``node_type``
    forces a type). Attributes stored as text (osmnx writes them so) are parsed as numbers.
    """
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file")
    if p.is_dir():
        raise IsADirectoryError(f"{p}: is a folder, expected a GraphML file")
    data = _read_bytes(p)
    check_graphml(data, p)
    try:
        G = nx.read_graphml(io.BytesIO(data))
    except Exception as e:  # the XML parser's errors are varied
        raise InputError(f"{p}: cannot be read as GraphML ({type(e).__name__}: {e})", arg="path") from None
    if node_type is not None:
        try:
            G = nx.relabel_nodes(G, {x: node_type(x) for x in G.nodes})
        except (TypeError, ValueError) as e:
            raise InputError(f"node_type: {p}: a node id cannot be converted by {node_type!r} ({e})", arg="node_type") from None
    elif G.number_of_nodes() and all(isinstance(x, str) and re.fullmatch(r"-?\d+", x) for x in G.nodes):
        G = nx.relabel_nodes(G, {x: int(x) for x in G.nodes})
    if name is None:
        name = str(G.graph.get("name") or p.name.split(".")[0])
    return from_networkx(G, name=name)


def _read_bytes(p: Path) -> bytes:
    """The file's bytes, gunzipped or bunzipped by their magic number; a truncated or corrupt
    archive is an :class:`InputError` naming the path."""
    with open(p, "rb") as f:
        magic = f.read(3)
    try:
        if magic[:2] == b"\x1f\x8b":
            with gzip.open(p, "rb") as g:
                return g.read()
        if magic == b"BZh":
            with bz2.open(p, "rb") as b:
                return b.read()
    except (EOFError, OSError, zlib.error) as e:
        raise InputError(f"{p}: is a truncated or corrupt compressed file ({e or type(e).__name__})", arg="path") from None
    return p.read_bytes()


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def check_graphml(data: bytes, where: Any) -> None:
    """Strict checks that networkx's reader does not make: every node id is declared once (a
    second declaration would silently replace the first), and every edge joins declared nodes
    (networkx would silently add the node). Errors name the file, the id and the edge."""
    seen: set[str] = set()
    edges: list[tuple[str, str, int]] = []
    k = 0
    try:
        for _, el in ET.iterparse(io.BytesIO(data), events=("end",)):
            tag = _local(el.tag)
            if tag == "node":
                nid = el.get("id")
                if nid is None:
                    raise InputError(f"{where}: a <node> has no id", arg="path")
                if nid in seen:
                    raise InputError(f"{where}: cannot be read as GraphML: node id {nid!r} is declared twice; ids must be "
                                     "unique", arg="path")
                seen.add(nid)
                el.clear()
            elif tag == "edge":
                src, dst = el.get("source"), el.get("target")
                if src is None or dst is None:
                    raise InputError(f"{where}: edge {k} has no source or target", arg="path", index=k)
                edges.append((src, dst, k))
                k += 1
                el.clear()
    except ET.ParseError as e:
        raise InputError(f"{where}: cannot be read as GraphML (not well-formed XML: {e})", arg="path") from None
    for src, dst, i in edges:
        for end in (src, dst):
            if end not in seen:
                raise InputError(f"{where}: cannot be read as GraphML: edge {i} ({src!r}, {dst!r}) refers to node "
                                 f"{end!r}, which is not declared as a <node>", arg="path", index=i)


_XML_BAD = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")
_ATTR_ENTITIES = {'"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}


def _xml_check(s: str, what: str) -> str:
    m = _XML_BAD.search(s)
    if m:
        raise InputError(f"{what} {s!r} contains the control character {m.group()!r}, which XML 1.0 (GraphML) cannot "
                         "represent; write CSV or Parquet, or rename it", arg=what.split()[0])
    return s


def xml_attr(s: str, what: str) -> str:
    """``s`` escaped for a double-quoted XML attribute, so that it reads back identical
    (quotes, ``<``, ``&``, newlines, tabs); characters XML 1.0 cannot hold are an InputError."""
    return escape(_xml_check(s, what), _ATTR_ENTITIES)


def xml_text(s: str, what: str) -> str:
    """``s`` escaped for XML element text (``\r`` as a character reference, as a parser would
    turn it into ``\n``)."""
    return escape(_xml_check(s, what), {"\r": "&#13;"})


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
                  wind: ServiceWind | None = None, progress: Progress | None = None, chunk: int = 20_000,
                  gzipped: bool | None = None) -> None:
    """Writes the skyway as a directed GraphML graph, the same graph as :func:`sdaas_fast.io.to_networkx`
    (typed attributes; readable by ``networkx.read_graphml`` and :func:`read_graphml`).
    Streams the XML (far faster than networkx's writer on large graphs); ``.gz`` names (or
    ``gzipped``) are gzipped."""
    node_cols: dict[str, np.ndarray] = {"component": sky.component}
    if sky.has_coordinates:
        node_cols["x"] = sky.lon
        node_cols["y"] = sky.lat
    if np.any(sky.pads > 0):
        node_cols["pads"] = sky.pads
    if np.any(~np.isnan(sky.charge_power_w)):
        node_cols["charge_power_w"] = sky.charge_power_w
    edge_cols = {("length" if k == "length_m" else k): np.asarray(v) for k, v in result_table(sky, result, wind, coordinates=False).items()
                 if k not in ("u", "v")}

    def text(vals: list[Any], kind: str) -> list[str]:
        if kind == "boolean":
            return ["true" if x else "false" for x in vals]
        if kind == "double":
            return [repr(float(x)) for x in vals]
        if kind == "long":
            return [str(int(x)) for x in vals]
        return [xml_text(str(x), "string attribute") for x in vals]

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
        f.write(f'<data key="g0">{xml_text(sky.name, "name")}</data>\n')
        if sky.has_coordinates:
            f.write('<data key="g1">EPSG:4326</data>\n')
        ids = [xml_attr(str(x), "node id") for x in sky.node_ids.tolist()]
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
    gz = p.name.lower().endswith(".gz") if gzipped is None else bool(gzipped)
    with atomic_open(p, "w", encoding="utf-8", gzipped=gz) as f:
        emit(f)
