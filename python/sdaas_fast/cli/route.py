"""``sdaas route``: the best delivery route between two nodes or places, with charging stops.

Wired into :mod:`sdaas_fast.cli` by ``route.add_parser(sub)``; runnable alone as
``python -m sdaas_fast.cli.route SOURCE TARGET [options]``. It takes every network, wind, swarm
and formation-table option of ``sdaas select`` (the helpers in :mod:`sdaas_fast.cli.common`).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import write_text
from ..errors import InputError, warn
from ..io.stations import read_stations
from ..routing import (
    DEFAULT_CHARGE_POWER_W,
    DEFAULT_PADS,
    DEFAULT_STATION_SHARE,
    METHODS,
    Planner,
    Route,
    Stations,
)
from ..skyway import Skyway
from ..skyway.places import DEFAULT_MAX_SNAP_M
from .common import (
    UserError,
    _jsonable,
    _number,
    _Parser,
    _progress_enabled,
    _Stage,
    apply_wind,
    assignment_args,
    build_model,
    load_network,
    model_args,
    one_line,
    swarm_args,
    wind_args,
)

__all__ = ["add_parser", "main", "parse_node", "protect_points", "run"]

_LATLON = re.compile(r"^\s*([-+]?\d+(?:\.\d*)?|[-+]?\.\d+)\s*,\s*([-+]?\d+(?:\.\d*)?|[-+]?\.\d+)\s*$")
_NEG_POINT = re.compile(r"^-(\d+(\.\d*)?|\.\d+)\s*,\s*[-+]?(\d+(\.\d*)?|\.\d+)$")

EPILOG = ("Places: give SOURCE and TARGET as node ids or as LAT,LON in degrees, snapped to the nearest node "
          "(the distance is printed and in --json; farther than --max-snap metres is an error). Negative "
          "coordinates work as typed: sdaas route 40.7,-74.0 -37.8,122.3 (no '--' needed). Stations: the network's "
          "own (pads/charge_power_w columns), --stations FILE, or a seeded random draw.")


def add_parser(subparsers: Any) -> None:
    """Adds the ``route`` command to an argparse subparsers object."""
    p = subparsers.add_parser(
        "route", help="the best delivery route between two nodes or places, with charging stops",
        description="Compose the least-time (or least-energy) route of the swarm from SOURCE to TARGET through the "
                    "skyway's directed services, charging at stations with limited pads (exact label-setting "
                    "search; docs/compose.md). Prints the route as a table and can write it as JSON or GeoJSON.",
        epilog=EPILOG)
    configure(p)
    p.set_defaults(func=run)


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", help="source node id, or LAT,LON (snapped to the nearest node; negative values as typed)")
    p.add_argument("target", help="target node id, or LAT,LON (snapped to the nearest node; negative values as typed)")
    p.add_argument("--network", default="copenhagen",
                   help="copenhagen (the shipped 2,732-node network, default), copenhagen-full, london-2732, london, "
                        "porto (found through SDAAS_NETWORKS), an edges CSV (nodes CSV beside it, or --nodes), a "
                        ".graphml or an OSM XML file (.osm, .osm.bz2, .osm.gz)")
    p.add_argument("--nodes", metavar="FILE", help="the nodes CSV (id,lat,lon), when not beside the edges file")
    p.add_argument("--no-progress", action="store_true", help="never show progress indicators")
    p.add_argument("--max-snap", type=_number, default=DEFAULT_MAX_SNAP_M, metavar="M",
                   help=f"refuse a LAT,LON place farther than this from every node (m, default {DEFAULT_MAX_SNAP_M:g}; "
                        "inf: no limit)")
    wind_args(p, calm=True)
    g = p.add_argument_group("stations (default: the network's own, else a seeded random draw)")
    g.add_argument("--stations", metavar="CSV",
                   help="stations file: a node column (node id) or lat,lon columns (snapped within --max-snap), "
                        "optional pads and charge_power_w columns (defaults --pads and --charge-power)")
    g.add_argument("--station-share", type=float, default=DEFAULT_STATION_SHARE,
                   help=f"random draw: share of nodes that are stations (default {DEFAULT_STATION_SHARE})")
    g.add_argument("--pads", type=int, default=DEFAULT_PADS, help=f"pads per station (default {DEFAULT_PADS})")
    g.add_argument("--charge-power", type=float, default=DEFAULT_CHARGE_POWER_W,
                   help=f"charge power per pad (W, default {DEFAULT_CHARGE_POWER_W:g}, the DJI Phantom 3 charger)")
    g.add_argument("--station-seed", type=int, default=0, help="seed of the station draw (default 0)")
    g.add_argument("--no-stations", action="store_true", help="no charging at all")
    g = p.add_argument_group("route")
    g.add_argument("--objective", choices=("time", "energy"), default="time",
                   help="time: least delivery time (default); energy: least flight energy")
    g.add_argument("--mode", choices=("adaptive", "fixed"), default="adaptive",
                   help="adaptive: per-service formation (default); fixed: one formation for the whole trip")
    g.add_argument("--formation", default=None, help="fixed mode: this formation instead of the core's Fixed choice")
    g.add_argument("--formation-objective", choices=("energy", "reserve"), default="energy",
                   help="the selection objective that picks each service's formation (default energy)")
    g.add_argument("--method", choices=METHODS, default="exact", help="exact (default) or a Dijkstra baseline")
    assignment_args(g)
    model_args(g)
    swarm_args(p)
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="PATH", action="append", default=[],
                   help="write the route: PATH.geojson (the path as a LineString and the stops as Points) or "
                        "PATH.json (the --json summary); may be given twice")
    g.add_argument("--geojson", metavar="PATH", help="write the route as GeoJSON (the same as -o PATH.geojson)")
    g.add_argument("--json", action="store_true", help="print a JSON summary instead of the table")


def protect_points(argv: Sequence[str]) -> list[str]:
    """``argv`` with places such as ``-37.8,122.3`` kept from looking like options: argparse
    takes any word starting with ``-`` that is not a plain negative number for an option. A
    leading space makes it a value; :func:`parse_node` and the number options strip it."""
    return [f" {w}" if _NEG_POINT.match(w) else w for w in argv]


def parse_node(sky: Skyway, text: str, arg: str) -> Any:
    """A node from the command line: an existing node id (int or text), or ``LAT,LON`` as a
    place ``(lat, lon)`` (snapped by the planner). Unknown ids are a KeyError naming the
    argument; a place on a network without coordinates is an InputError."""
    text = text.strip()
    candidates: list[Any] = []
    if sky.node_ids.dtype.kind in "iu":
        try:
            candidates.append(int(text))
        except ValueError:
            pass
    candidates.append(text)
    for c in candidates:
        try:
            sky.node_index(c)
            return c
        except (KeyError, TypeError):
            continue
    m = _LATLON.match(text)
    if m:
        lat, lon = float(m.group(1)), float(m.group(2))
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(f"{arg}: {text!r} is not a valid LAT,LON (latitude in [-90, 90], longitude in "
                             "[-180, 180])", arg=arg)
        if not sky.has_coordinates:
            raise InputError(f"{arg}: {text!r} is a place (LAT,LON), but this network has no node coordinates; "
                             "give a node id", arg=arg)
        return (lat, lon)
    raise KeyError(f"{arg}: node {text!r} is not in this skyway (give a node id or LAT,LON)")


def _stations(sky: Skyway, a: argparse.Namespace) -> Stations:
    if a.no_stations:
        if a.stations:
            raise UserError("--stations and --no-stations contradict each other", arg="--stations")
        return Stations.none(sky.n_nodes)
    if a.stations:
        return read_stations(sky, a.stations, pads=a.pads, charge_power_w=a.charge_power, max_snap_m=a.max_snap)
    own = Stations.from_skyway(sky)
    if own.n_stations:
        return own
    return Stations.random(sky, share=a.station_share, pads=a.pads, charge_power_w=a.charge_power, seed=a.station_seed)


def summary(r: Route, source: Any, target: Any) -> dict[str, Any]:
    """The ``--json`` summary of a route."""
    return {"feasible": r.feasible, "status": r.status, "reason": r.reason, "source": r.source, "target": r.target,
            "source_given": list(source) if isinstance(source, tuple) else source,
            "target_given": list(target) if isinstance(target, tuple) else target,
            "snap_m": {"source": r.source_snap_m, "target": r.target_snap_m},
            "nodes": r.nodes, "formation": list(r.formation), "total_time_s": r.total_time_s,
            "total_energy_j": r.total_energy_j, "travel_time_s": r.travel_time_s, "node_time_s": r.node_time_s,
            "rotation_time_s": r.rotation_time_s, "distance_m": r.distance_m, "optimal": r.optimal, "objective": r.objective, "mode": r.mode,
            "method": r.method, "assignment": None if r.assignment is None else r.assignment.tolist(),
            "lower_bound": r.lower_bound, "gap": r.gap,
            "stops": [{"node": s.node, "charge_s": s.charge_s, "wait_s": s.wait_s, "pads": s.pads,
                       "charge_power_w": s.charge_power_w} for s in r.stops]}


def _outputs(a: argparse.Namespace) -> list[tuple[Path, str]]:
    outs: list[tuple[Path, str]] = []
    for o in [*a.output, *([a.geojson] if a.geojson else [])]:
        low = o.lower()
        kind = "json" if low.endswith(".json") else "geojson" if low.endswith(".geojson") else None
        if o == a.geojson:
            kind = "geojson"
        if kind is None:
            raise UserError(f"--output {o}: unknown format; use a .geojson or .json name", arg="--output")
        p = Path(o)
        if not p.parent.exists():
            raise FileNotFoundError(f"{p.parent}: output folder does not exist")
        outs.append((p, kind))
    return outs


def run(args: argparse.Namespace) -> int:
    """Runs ``sdaas route``; returns the exit status (0 with a route, 1 without)."""
    a = args
    if a.max_snap != a.max_snap or a.max_snap < 0:
        raise UserError(f"--max-snap: expected a distance >= 0 (m), got {a.max_snap}", arg="--max-snap")
    outs = _outputs(a)
    progress = _progress_enabled(a)
    sky = load_network(a.network, a.nodes, progress=progress)
    source = parse_node(sky, a.source, "source")
    target = parse_node(sky, a.target, "target")
    table, swarm = build_model(a)
    sky = apply_wind(sky, a)
    st = _stations(sky, a)
    planner = Planner(sky, swarm=swarm, table=table, mode=a.mode, stations=st, formation=a.formation,
                      formation_objective=a.formation_objective, wind_scaling=a.wind_scaling,
                      max_snap_m=math.inf if a.max_snap == math.inf else a.max_snap, assignment=a.assignment,
                      rotation_max_labels=a.rotation_max_labels, rotation_s=a.rotation_s)
    # the first exact query on a network builds the station graph (seconds on Porto)
    with _Stage("routing", progress):
        r = planner.route(source, target, objective=a.objective, method=a.method)
    out = summary(r, source, target)
    if a.json:
        sys.stdout.write(json.dumps(_jsonable(out), default=str) + "\n")
    else:
        snaps = [f"{arg} {given[0]:g},{given[1]:g} snapped {d:,.0f} m to node {node!r}"
                 for arg, given, d, node in (("source", source, r.source_snap_m, r.source),
                                             ("target", target, r.target_snap_m, r.target)) if d is not None]
        sys.stdout.write(f"{sky.name or 'skyway'}: {sky.n_nodes} nodes, {st.n_stations} stations; "
                         f"{r.source!r} -> {r.target!r}, objective {a.objective}, mode {a.mode}, method {a.method}, "
                         f"assignment {a.assignment}\n")
        for line in snaps:
            sys.stdout.write(line + "\n")
        sys.stdout.write(r.table() + "\n")
    for path, kind in outs:
        if kind == "geojson":
            if r.feasible and not sky.has_coordinates:
                warn(f"{path}: the network has no node coordinates, so the GeoJSON has no features")
            write_text(path, json.dumps(r.geojson()))
        else:
            write_text(path, json.dumps(_jsonable(out), default=str, indent=2) + "\n")
        sys.stderr.write(f"wrote {path}\n")
    return 0 if r.feasible else 1


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m sdaas_fast.cli.route``: the same as ``sdaas route``."""
    p = _Parser(prog="sdaas route", epilog=EPILOG)
    configure(p)
    a = p.parse_args(protect_points(list(sys.argv[1:] if argv is None else argv)))
    try:
        return run(a)
    except (InputError, ValueError, TypeError, KeyError, OSError, ImportError) as e:
        sys.stderr.write(f"sdaas route: error: {one_line(e)}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
