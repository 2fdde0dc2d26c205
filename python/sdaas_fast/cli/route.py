"""``sdaas route``: the best delivery route between two nodes, with charging stops.

Wired into :mod:`sdaas_fast.cli` by ``route.add_parser(sub)``; runnable alone as
``python -m sdaas_fast.cli.route SOURCE TARGET [options]``.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import write_text
from .._geo import haversine_m
from ..energy.swarm import Swarm
from ..errors import InputError
from ..routing import DEFAULT_CHARGE_POWER_W, DEFAULT_PADS, DEFAULT_STATION_SHARE, METHODS, Planner, Stations
from ..skyway import Skyway
from .common import _Stage, load_network

__all__ = ["add_parser", "main", "parse_node", "run"]

_LATLON = re.compile(r"^\s*(-?\d+(?:\.\d*)?)\s*,\s*(-?\d+(?:\.\d*)?)\s*$")


def _floats(s: str) -> list[float]:
    try:
        return [float(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {s!r}") from None


def add_parser(subparsers: Any) -> None:
    """Adds the ``route`` command to an argparse subparsers object."""
    p = subparsers.add_parser(
        "route", help="the best delivery route between two nodes, with charging stops",
        description="Compose the least-time (or least-energy) route of the swarm from SOURCE to TARGET through the "
                    "skyway's directed services, charging at stations with limited pads (exact label-setting "
                    "search; docs/compose.md). Prints the route as a table and can write it as GeoJSON.")
    configure(p)
    p.set_defaults(func=run)


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", help="source node id, or LAT,LON (snapped to the nearest node)")
    p.add_argument("target", help="target node id, or LAT,LON (snapped to the nearest node)")
    p.add_argument("--network", default="copenhagen",
                   help="copenhagen (the shipped 2,732-node network, default), copenhagen-full, porto (found through "
                        "SDAAS_NETWORKS), an edges CSV (nodes CSV beside it), a .graphml or an OSM XML file")
    g = p.add_argument_group("wind")
    g.add_argument("--calm", action="store_true", help="no wind (default: the paper's synthesis)")
    g.add_argument("--wind-seed", type=int, default=0, help="seed of the paper's wind synthesis (default 0)")
    g = p.add_argument_group("stations (used when the network has none of its own)")
    g.add_argument("--station-share", type=float, default=DEFAULT_STATION_SHARE,
                   help=f"share of nodes that are stations (default {DEFAULT_STATION_SHARE})")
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
    g.add_argument("--method", choices=METHODS, default="exact", help="exact (default) or a Dijkstra baseline")
    g.add_argument("--battery-level", type=_floats, metavar="F[,F...]", help="battery level per drone, fraction in (0, 1]")
    g.add_argument("--reserve", type=_floats, metavar="F[,F...]", help="reserve per drone, fraction of capacity")
    g.add_argument("--payload", type=_floats, metavar="KG[,KG...]", help="payload per drone (kg)")
    g = p.add_argument_group("output")
    g.add_argument("-o", "--geojson", metavar="PATH", help="write the path (LineString) and stops (Points) as GeoJSON")
    g.add_argument("--json", action="store_true", help="print a JSON summary instead of the table")


def parse_node(sky: Skyway, text: str, arg: str) -> Any:
    """A node id from the command line: an existing id (int or text), or ``LAT,LON`` snapped to
    the nearest node (haversine). Unknown ids are a KeyError naming the argument."""
    m = _LATLON.match(text)
    if m and sky.has_coordinates and "," in text:
        lat, lon = float(m.group(1)), float(m.group(2))
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise InputError(f"{arg}: {text!r} is not a valid LAT,LON", arg=arg)
        d = np.asarray(haversine_m(lat, lon, sky.lat, sky.lon))
        i = int(np.argmin(d))
        return sky.node_id(i)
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
        except KeyError:
            continue
    raise KeyError(f"{arg}: node {text!r} is not in this skyway (give a node id or LAT,LON)")


def run(args: argparse.Namespace) -> int:
    """Runs ``sdaas route``; returns the exit status (0 with a route, 1 without)."""
    sky = load_network(args.network)
    if not args.calm:
        sky = sky.paper_wind(seed=args.wind_seed)
    if args.no_stations:
        st = Stations.none(sky.n_nodes)
    else:
        own = Stations.from_skyway(sky)
        st = own if own.n_stations else Stations.random(sky, share=args.station_share, pads=args.pads,
                                                         charge_power_w=args.charge_power, seed=args.station_seed)
    kw: dict[str, Any] = {}
    for name in ("battery_level", "reserve", "payload"):
        v = getattr(args, name)
        if v is not None:
            kw[name if name != "payload" else "payload_kg"] = v[0] if len(v) == 1 else np.array(v)
    swarm = Swarm(**kw) if kw else None
    source = parse_node(sky, args.source, "source")
    target = parse_node(sky, args.target, "target")
    planner = Planner(sky, swarm=swarm, mode=args.mode, stations=st, formation=args.formation)
    # the first exact query on a network builds the station graph (seconds on Porto)
    with _Stage("routing", sys.stderr.isatty()):
        r = planner.route(source, target, objective=args.objective, method=args.method)
    if args.json:
        out = {"feasible": r.feasible, "status": r.status, "reason": r.reason, "source": source, "target": target,
               "nodes": r.nodes, "formation": list(r.formation), "total_time_s": r.total_time_s,
               "total_energy_j": r.total_energy_j, "travel_time_s": r.travel_time_s, "node_time_s": r.node_time_s,
               "stops": [{"node": s.node, "charge_s": s.charge_s, "wait_s": s.wait_s} for s in r.stops]}
        sys.stdout.write(json.dumps(out, default=lambda x: x.item() if isinstance(x, np.generic) else str(x)) + "\n")
    else:
        sys.stdout.write(f"{sky.name or 'skyway'}: {sky.n_nodes} nodes, {st.n_stations} stations; "
                         f"{source!r} -> {target!r}, objective {args.objective}, mode {args.mode}, method {args.method}\n")
        sys.stdout.write(r.table() + "\n")
    if args.geojson:
        write_text(args.geojson, json.dumps(r.geojson()))
        sys.stderr.write(f"wrote {args.geojson}\n")
    return 0 if r.feasible else 1


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sdaas route")
    configure(p)
    a = p.parse_args(argv)
    try:
        return run(a)
    except (ValueError, TypeError, KeyError, FileNotFoundError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
        sys.stderr.write(f"sdaas route: error: {msg}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
