"""OSM XML networks (``.osm``, ``.osm.xml``, ``.osm.bz2``, ``.osm.gz``) through osmnx
(``pip install 'sdaas-fast[osm]'``)."""

from __future__ import annotations

import bz2
import gzip
import os
import tempfile
import zlib
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..skyway import Skyway
from .networkx import from_networkx

__all__ = ["OSM_SUFFIXES", "read_osm"]

OSM_SUFFIXES = (".osm", ".osm.xml", ".osm.bz2", ".osm.gz")
"""File name endings read as OSM XML."""


def read_osm(path: str | os.PathLike[str], *, name: str | None = None) -> Skyway:
    """A skyway from an OSM XML file (plain, bzip2 or gzip), built by ``osmnx.graph_from_xml``.

    When osmnx refuses ways whose nodes were clipped off the extract (osmnx >= 2), those node
    references are dropped with a warning (how many) and the graph is built again.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file")
    try:
        import osmnx as ox  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        raise ImportError(f"{p}: reading OSM XML needs osmnx: pip install 'sdaas-fast[osm]'") from None
    G = _osm_graph(ox, p)
    return from_networkx(G, name=name if name is not None else p.name.split(".")[0])


def _decompressed(path: Path) -> bytes:
    raw = path.read_bytes()
    try:
        if raw[:3] == b"BZh":
            return bz2.decompress(raw)
        if raw[:2] == b"\x1f\x8b":
            return gzip.decompress(raw)
    except (EOFError, OSError, ValueError, zlib.error) as e:
        raise InputError(f"{path}: is a truncated or corrupt compressed file ({e or type(e).__name__})", arg="path") from None
    return raw


def _osm_graph(ox: Any, path: Path) -> Any:
    """osmnx.graph_from_xml, after dropping node references that point outside the extract when
    osmnx refuses them."""
    raw: bytes | None = None
    src = path
    with tempfile.TemporaryDirectory() as d:
        if path.name.lower().endswith(".gz"):  # osmnx reads .osm and .osm.bz2 itself, not gzip
            raw = _decompressed(path)
            src = Path(d) / "plain.osm"
            src.write_bytes(raw)
        try:
            return ox.graph_from_xml(src)
        except ValueError as err:
            if "missing nodes" not in str(err):
                raise InputError(f"{path}: osmnx: {err}", arg="path") from None
        except (ET.ParseError, EOFError, OSError) as err:  # not XML, or a truncated .osm.bz2
            raise InputError(f"{path}: cannot be read as OSM XML ({type(err).__name__}: {err})", arg="path") from None
        try:
            root = ET.fromstring(raw if raw is not None else _decompressed(path))
        except ET.ParseError as err:
            raise InputError(f"{path}: cannot be read as OSM XML ({err})", arg="path") from None
        ids = {nd.get("id") for nd in root.iter("node")}
        dropped = 0
        ways = set()
        for way in root.iter("way"):
            for nd in list(way.findall("nd")):
                if nd.get("ref") not in ids:
                    way.remove(nd)
                    dropped += 1
                    ways.add(way.get("id"))
        warnings.warn(f"{path.name}: {dropped} node references of {len(ways)} ways point outside the extract "
                      "(clipped); dropped them so that osmnx can build the graph", UserWarning, stacklevel=3)
        clean = Path(d) / "clean.osm"
        ET.ElementTree(root).write(clean, encoding="utf-8", xml_declaration=True)
        return ox.graph_from_xml(clean)
