"""Networks by name or file, as skyways: the shipped Copenhagen networks, the optional Porto
network, and :func:`resolve`, the one resolver every command and function uses.

Two real OpenStreetMap networks of Copenhagen (drivable roads, largest connected component) ship
in the package:

* ``copenhagen("2732")``: a connected 2,732-node piece (the size of the paper's network;
  3,744 roads, 7,488 directed services). The default network of ``sdaas select``.
* ``copenhagen("full")``: 4,679 nodes, 6,274 roads.

Two of central London (the City of London and around), the paper's own city, every highway
way (roads, footways, paths, steps: a skyway need not follow drivable roads, and the drivable
roads of the extract alone give only 1,368 nodes):

* ``london("2732")`` (``london-2732``): a connected 2,732-node piece, the paper's city at the
  paper's size (3,406 roads);
* ``london("full")`` (``london``, ``london-full``): the whole extract, 3,888 nodes, 4,866 roads.

Map data © OpenStreetMap contributors, ODbL 1.0 (:data:`ATTRIBUTION`; the full note is in
``sdaas_fast/data/networks/ATTRIBUTION.md``). The 62,764-node Porto network is too large for
the wheel: put the folder holding ``porto_drive_edges.csv.gz`` and ``porto_drive_nodes.csv.gz``
in the environment setting :data:`NETWORKS_ENV` (``SDAAS_NETWORKS``; several folders separated
by ``os.pathsep``) and ``resolve("porto")`` finds it.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Literal

from .errors import InputError
from .io.csv import read_csv
from .io.graphml import read_graphml
from .io.osm import OSM_SUFFIXES, read_osm
from .skyway import Skyway

__all__ = ["ATTRIBUTION", "NETWORKS", "NETWORKS_ENV", "NetworkName", "attribution", "available", "copenhagen", "files",
           "find", "load", "london", "resolve", "search_path"]

ATTRIBUTION = "Map data © OpenStreetMap contributors, ODbL 1.0 (https://www.openstreetmap.org/copyright)"
"""The attribution every use or copy of the shipped networks must carry."""

NETWORKS: dict[str, str] = {
    "copenhagen-2732": "copenhagen_drive_2732",
    "copenhagen-full": "copenhagen_drive",
    "london-2732": "london_all_2732",
    "london-full": "london_all",
}
"""Shipped networks: name -> file stem in ``sdaas_fast/data/networks``."""

EXTERNAL: dict[str, str] = {"porto": "porto_drive"}
"""Networks found in the folders of :data:`NETWORKS_ENV`: name -> file stem."""

ALIASES: dict[str, str] = {"copenhagen": "copenhagen-2732", "london": "london-full"}

NETWORKS_ENV = "SDAAS_NETWORKS"
"""The environment setting listing folders (``os.pathsep`` separated) searched for networks not
shipped in the package (Porto: ``porto_drive_edges.csv.gz`` and ``porto_drive_nodes.csv.gz``)."""

NetworkName = Literal["copenhagen", "copenhagen-2732", "copenhagen-full", "london", "london-2732", "london-full",
                      "porto"]
"""The network names :func:`resolve` accepts."""

_PARTS = {"2732": "copenhagen-2732", "full": "copenhagen-full"}


def _data_dir() -> Path:
    return Path(str(resources.files("sdaas_fast"))) / "data" / "networks"


def available() -> list[str]:
    """Names of the shipped networks."""
    return list(NETWORKS)


def attribution() -> str:
    """The full attribution and licence note of the shipped networks."""
    return (_data_dir() / "ATTRIBUTION.md").read_text(encoding="utf-8")


def files(name: str) -> tuple[Path, Path]:
    """(nodes, edges) CSV paths of a shipped network."""
    if name not in NETWORKS:
        raise InputError(f"name: unknown network {name!r}; shipped networks are {available()}", arg="name")
    d = _data_dir()
    stem = NETWORKS[name]
    nodes, edges = d / f"{stem}_nodes.csv.gz", d / f"{stem}_edges.csv.gz"
    for p in (nodes, edges):
        if not p.is_file():
            raise FileNotFoundError(f"{p}: shipped network file missing; the installation is incomplete")
    return nodes, edges


def load(name: str) -> Skyway:
    """A shipped network as a :class:`~sdaas_fast.Skyway` (no wind yet)."""
    nodes, edges = files(name)
    return read_csv(nodes, edges, name=name)


def copenhagen(part: Literal["2732", "full"] = "2732") -> Skyway:
    """The Copenhagen road network: ``"2732"`` (the 2,732-node piece) or ``"full"``.

    Map data © OpenStreetMap contributors, ODbL 1.0.
    """
    if part not in _PARTS:
        raise InputError(f"part: expected one of {tuple(_PARTS)}, got {part!r}", arg="part")
    return load(_PARTS[part])


def london(part: Literal["2732", "full"] = "2732") -> Skyway:
    """Central London (every highway way): ``"2732"`` (the 2,732-node piece) or ``"full"``.

    Map data © OpenStreetMap contributors, ODbL 1.0.
    """
    if part not in _PARTS:
        raise InputError(f"part: expected one of {tuple(_PARTS)}, got {part!r}", arg="part")
    return load(f"london-{part}")


def search_path() -> list[Path]:
    """The folders of :data:`NETWORKS_ENV`, in order (empty when it is not set)."""
    raw = os.environ.get(NETWORKS_ENV, "")
    return [Path(p).expanduser() for p in raw.split(os.pathsep) if p.strip()]


def find(name: str) -> tuple[Path, Path]:
    """(nodes, edges) CSV paths of a network that is not shipped (``"porto"``), from the folders
    of :data:`NETWORKS_ENV`; a FileNotFoundError says how to set it."""
    if name not in EXTERNAL:
        raise InputError(f"name: expected one of {tuple(EXTERNAL)}, got {name!r}", arg="name")
    stem = EXTERNAL[name]
    dirs = search_path()
    for d in dirs:
        edges, nodes = d / f"{stem}_edges.csv.gz", d / f"{stem}_nodes.csv.gz"
        if edges.is_file():
            return nodes, edges
    where = f"not in {os.pathsep.join(map(str, dirs))}" if dirs else f"{NETWORKS_ENV} is not set"
    raise FileNotFoundError(f"{name}: the {name} network ({stem}_edges.csv.gz, {stem}_nodes.csv.gz) was not found: "
                            f"{where}; set {NETWORKS_ENV} to the folder holding it (several folders separated by "
                            f"{os.pathsep!r})")


def _beside(edges: Path) -> Path | None:
    low = edges.name
    for a, b in (("_edges.", "_nodes."),):
        if a in low:
            cand = edges.with_name(low.replace(a, b, 1))
            return cand if cand.is_file() and cand != edges else None
    return None


def resolve(spec: str | os.PathLike[str], *, nodes: str | os.PathLike[str] | None = None) -> Skyway:
    """A network by name or file, as a skyway (no wind yet).

    ``spec`` is one of:

    * a name: ``copenhagen`` (= ``copenhagen-2732``), ``copenhagen-full``, ``london-2732``,
      ``london`` (= ``london-full``), or ``porto`` (found through :data:`NETWORKS_ENV`);
    * a CSV edges file (``*_edges.csv[.gz]``; its nodes file ``*_nodes.csv[.gz]`` beside it, or
      ``nodes``), or the nodes file of such a pair, or the stem ``path/porto_drive``;
    * a GraphML file (``.graphml``, ``.graphml.gz``);
    * an OSM XML file (``.osm``, ``.osm.xml``, ``.osm.bz2``, ``.osm.gz``; needs osmnx).
    """
    if not isinstance(spec, (str, os.PathLike)):
        raise TypeError(f"spec: expected a network name or a path, got {type(spec).__name__}")
    text = os.fspath(spec)
    name = ALIASES.get(text, text)
    if nodes is None and not Path(text).exists():
        if name in NETWORKS:
            return load(name)
        if name in EXTERNAL:
            n, e = find(name)
            return read_csv(n if n.is_file() else None, e, name=name)
    p = Path(text)
    low = p.name.lower()
    if low.endswith((".graphml", ".graphml.gz", ".graphml.bz2")):
        return read_graphml(p)
    if low.endswith(OSM_SUFFIXES):
        return read_osm(p)
    if low.endswith((".csv", ".csv.gz")):
        edges = p
        nd: Path | None = None if nodes is None else Path(nodes)
        if "_nodes." in low and nodes is None:  # given the nodes file: the edges are beside it
            edges = p.with_name(p.name.replace("_nodes.", "_edges."))
            nd = p
        elif nd is None:
            nd = _beside(p)
        if not edges.exists():
            raise FileNotFoundError(f"{edges}: no such file")
        return read_csv(nd, edges)
    for suffix in ("_edges.csv.gz", "_edges.csv"):  # a stem such as data/porto_drive
        e = p.with_name(p.name + suffix)
        if e.exists():
            nd = Path(nodes) if nodes is not None else e.with_name(e.name.replace("_edges.", "_nodes."))
            return read_csv(nd if nd.exists() else None, e)
    if p.exists():
        raise InputError(f"{p}: unknown network format; use a CSV pair (*_nodes.csv[.gz], *_edges.csv[.gz]), "
                         ".graphml or .osm[.bz2|.gz]", arg="spec")
    names = ", ".join([*ALIASES, *NETWORKS, *EXTERNAL])
    raise FileNotFoundError(f"{text}: no such file, and not a shipped network or a network name ({names})")
