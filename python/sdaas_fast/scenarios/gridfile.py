"""GRID.toml, the sweep grid as a file (``sdaas sweep GRID.toml``), and request CSV files.

The file (every key optional; ``docs/sweep_grid.toml`` is a full example)::

    network = "copenhagen"          # any network sdaas takes: a name, or a CSV/GraphML/OSM file
                                    # (relative to the grid file's folder)
    seeds = [0, 1, 2]               # wind seeds; an integer N means 0..N-1 (default [0])
    modes = ["adaptive", "fixed"]   # default ["adaptive"]
    objectives = ["energy", "reserve"]   # default ["energy"]
    wind_scalings = ["paper"]       # or "quadratic"; default ["paper"]
    table = "table.json"            # a formation table (JSON/TOML); default the paper's

    [[wind]]                        # one block per wind spec; default one paper wind
    kind = "paper"                  # paper | field | calm | skyway
    [[wind]]
    kind = "field"
    speed_mps = 8.0
    from_bearing_deg = 270.0

    [[swarms]]                      # one block per swarm (Swarm arguments); default the paper's
    name = "paper"
    [[swarms]]
    name = "loaded"
    payload_kg = 0.5
    battery_level = [1.0, 1.0, 0.8, 0.9, 1.0]

    [routing]                       # optional: makes it a routing sweep
    requests = 200                  # N seeded random pairs; or "requests.csv"; or [[s, t], ...]
    requests_seed = 0
    objective = "time"              # or "energy"
    method = "exact"                # or dijkstra_check, dijkstra_node_time
    stations = { share = 0.1, pads = 2, seed = 0 }   # default: the network's own, else this draw

The axes' forms are in :mod:`sdaas_fast.scenarios.grid`. Unknown keys are an error naming them.
"""

from __future__ import annotations

import csv
import gzip
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..energy.formation import FormationTable
from ..errors import InputError
from ..skyway import Skyway

__all__ = ["GridFile", "load_grid", "read_requests"]

_TOP = {"network", "nodes", "seeds", "modes", "objectives", "wind_scalings", "table", "wind", "swarms", "routing"}
_ROUTING = {"requests", "requests_seed", "objective", "method", "max_labels", "stations"}


@dataclass(frozen=True)
class GridFile:
    """A loaded GRID.toml: the network spec (or None), its nodes file, the folder relative paths
    start from, and the keyword arguments of :func:`sdaas_fast.sweep` (requests from a CSV file
    are read when the network is known, by :meth:`sweep_kwargs`)."""

    path: Path
    network: str | None
    nodes: str | None
    kwargs: dict[str, Any] = field(default_factory=dict)
    requests_file: Path | None = None

    def sweep_kwargs(self, skyway: Skyway) -> dict[str, Any]:
        kw = dict(self.kwargs)
        if self.requests_file is not None:
            kw["requests"] = read_requests(self.requests_file, skyway)
        return kw


def _rel(base: Path, p: str) -> str:
    q = Path(p).expanduser()
    return str(q if q.is_absolute() or not (base / q).exists() else base / q)


def load_grid(path: str | os.PathLike[str]) -> GridFile:
    """Reads a GRID.toml file (layout in the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"grid file not found: {p}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{p.name}: not valid TOML: {e}", arg="grid") from None
    extra = sorted(set(data) - _TOP)
    if extra:
        raise InputError(f"{p.name}: unknown key(s) {extra}; expected {sorted(_TOP)}", arg="grid")
    base = p.parent
    kw: dict[str, Any] = {}
    seeds = data.get("seeds")
    if seeds is not None:
        if isinstance(seeds, int) and not isinstance(seeds, bool):
            if seeds < 1:
                raise InputError(f"{p.name}: seeds: an integer N means seeds 0..N-1 and must be >= 1, got {seeds}",
                                 arg="seeds")
            seeds = list(range(seeds))
        kw["seeds"] = seeds
    for key in ("modes", "objectives", "wind_scalings", "wind", "swarms"):
        if key in data:
            kw[key] = data[key]
    if "table" in data:
        kw["table"] = FormationTable.load(_rel(base, str(data["table"])))
    requests_file = None
    routing = data.get("routing")
    if routing is not None:
        if not isinstance(routing, dict):
            raise InputError(f"{p.name}: [routing] must be a table", arg="routing")
        extra = sorted(set(routing) - _ROUTING)
        if extra:
            raise InputError(f"{p.name}: [routing]: unknown key(s) {extra}; expected {sorted(_ROUTING)}", arg="routing")
        req = routing.get("requests", 100)
        if isinstance(req, str):
            requests_file = Path(_rel(base, req))
        else:
            kw["requests"] = req
        for src, dst in (("requests_seed", "requests_seed"), ("objective", "route_objective"),
                         ("method", "route_method"), ("max_labels", "max_labels"), ("stations", "stations")):
            if src in routing:
                kw[dst] = routing[src]
        if requests_file is not None:
            kw.pop("requests", None)
    net = data.get("network")
    nodes = data.get("nodes")
    return GridFile(p, None if net is None else _rel(base, str(net)), None if nodes is None else _rel(base, str(nodes)),
                    kw, requests_file)


def _node(sky: Skyway, text: str, where: str) -> Any:
    cands: list[Any] = []
    if sky.node_ids.dtype.kind in "iu":
        try:
            cands.append(int(text))
        except ValueError:
            pass
    cands.append(text)
    for c in cands:
        try:
            sky.node_index(c)
            return c
        except KeyError:
            continue
    raise InputError(f"{where}: node {text!r} is not in this skyway", arg="requests")


def read_requests(path: str | os.PathLike[str], skyway: Skyway) -> list[tuple[Any, Any]]:
    """(source, target) node-id pairs from a CSV file (``.csv`` or ``.csv.gz``) with a header:
    columns ``source`` and ``target`` (or the first two columns). Ids are matched to the
    skyway's (integers where its ids are integers); an unknown id is an InputError naming the
    line."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"requests file not found: {p}")
    opener = gzip.open if p.name.endswith(".gz") else open
    with opener(p, "rt", encoding="utf-8", newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise InputError(f"{p.name}: empty file; expected a header 'source,target'", arg="requests")
        names = [h.strip().lower() for h in header]
        si, ti = (names.index("source"), names.index("target")) if {"source", "target"} <= set(names) else (0, 1)
        if len(names) < 2:
            raise InputError(f"{p.name}: expected two columns source,target, got {header}", arg="requests")
        out = []
        for line, row in enumerate(reader, start=2):
            if not row or all(not x.strip() for x in row):
                continue
            if len(row) <= max(si, ti):
                raise InputError(f"{p.name}:{line}: expected source and target, got {row}", arg="requests")
            out.append((_node(skyway, row[si].strip(), f"{p.name}:{line}"),
                        _node(skyway, row[ti].strip(), f"{p.name}:{line}")))
    if not out:
        raise InputError(f"{p.name}: no requests", arg="requests")
    return out
