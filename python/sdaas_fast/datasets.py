"""Road networks shipped with the package, as skyways.

Two real OpenStreetMap networks of Copenhagen (drivable roads, largest connected component):

* ``copenhagen("2732")``: a connected 2,732-node piece (the size of the paper's network;
  3,744 roads, 7,488 directed services). The default network of ``sdaas select``.
* ``copenhagen("full")``: 4,679 nodes, 6,274 roads.

Map data © OpenStreetMap contributors, ODbL 1.0 (:data:`ATTRIBUTION`; the full note is in
``sdaas_fast/data/networks/ATTRIBUTION.md``). The 62,764-node Porto network of the project's
shared data is too large for the wheel; load it with :meth:`Skyway.from_csv
<sdaas_fast.Skyway.from_csv>` (or ``sdaas select path/to/porto_drive_edges.csv.gz``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .skyway import Skyway

__all__ = ["ATTRIBUTION", "NETWORKS", "attribution", "available", "copenhagen", "files", "load"]

ATTRIBUTION = "Map data © OpenStreetMap contributors, ODbL 1.0 (https://www.openstreetmap.org/copyright)"
"""The attribution every use or copy of the shipped networks must carry."""

NETWORKS: dict[str, str] = {
    "copenhagen-2732": "copenhagen_drive_2732",
    "copenhagen-full": "copenhagen_drive",
}
"""Shipped networks: name -> file stem in ``sdaas_fast/data/networks``."""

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
        raise ValueError(f"name: unknown network {name!r}; shipped networks are {available()}")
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
    return Skyway.from_csv(nodes, edges, name=name)


def copenhagen(part: str = "2732") -> Skyway:
    """The Copenhagen road network: ``"2732"`` (the 2,732-node piece) or ``"full"``.

    Map data © OpenStreetMap contributors, ODbL 1.0.
    """
    if part not in _PARTS:
        raise ValueError(f"part: expected one of {tuple(_PARTS)}, got {part!r}")
    return load(_PARTS[part])
