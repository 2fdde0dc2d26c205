"""``sdaas route-batch REQUESTS.csv -o OUT.csv``: route many (source, target) requests, locally or
on Dask, one output row per request in input order."""

from __future__ import annotations

import argparse
import csv
import sys
from typing import Any

import numpy as np

from .._atomic import atomic_open
from ..energy.swarm import Swarm
from ..routing import DEFAULT_CHARGE_POWER_W, DEFAULT_PADS, DEFAULT_STATION_SHARE, METHODS, STATUS, Planner, Stations
from ..scenarios.gridfile import read_requests
from .common import _floats_list as _floats
from .common import _Stage, assignment_args, load_network
from .executor import EXECUTOR_HELP, executor, executor_args, progress_bar

__all__ = ["COLUMNS", "add_parser", "run"]

COLUMNS = ("source", "target", "status", "feasible", "total_time_s", "total_energy_j", "travel_time_s", "node_time_s",
           "n_stops", "n_hops", "labels", "optimal", "rotation_time_s")
"""The columns of OUT.csv, one row per request in input order (times s, energies J; empty where infeasible)."""


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "route-batch", help="route many requests from a CSV file (local threads or Dask)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Route every (source, target) request of REQUESTS.csv (a header with columns source and target, "
                    "or the first two columns; node ids of the network) with the exact search, and write one row per "
                    f"request, in input order, to OUT.csv: {', '.join(COLUMNS)}.\n\n" + EXECUTOR_HELP
                    + " On a cluster the requests go in chunks; each worker builds the planner (and its station "
                      "graph) once and keeps it for every chunk.")
    p.add_argument("requests", metavar="REQUESTS.csv", help="the requests (.csv or .csv.gz)")
    p.add_argument("--network", default="copenhagen",
                   help="copenhagen (default), copenhagen-full, porto (found through SDAAS_NETWORKS), an edges CSV, "
                        "a .graphml or an OSM XML file")
    p.add_argument("--nodes", metavar="FILE", help="the nodes CSV, when not beside the edges file")
    p.add_argument("-o", "--out", metavar="OUT.csv", required=True, help="output CSV, written atomically")
    g = p.add_argument_group("wind")
    g.add_argument("--calm", action="store_true", help="no wind (default: the paper's synthesis)")
    g.add_argument("--wind-seed", type=int, default=0, help="seed of the paper's wind synthesis (default 0)")
    g = p.add_argument_group("stations (used when the network has none of its own)")
    g.add_argument("--station-share", type=float, default=DEFAULT_STATION_SHARE,
                   help=f"share of nodes that are stations (default {DEFAULT_STATION_SHARE})")
    g.add_argument("--pads", type=int, default=DEFAULT_PADS, help=f"pads per station (default {DEFAULT_PADS})")
    g.add_argument("--charge-power", type=float, default=DEFAULT_CHARGE_POWER_W,
                   help=f"charge power per pad (W, default {DEFAULT_CHARGE_POWER_W:g})")
    g.add_argument("--station-seed", type=int, default=0, help="seed of the station draw (default 0)")
    g.add_argument("--no-stations", action="store_true", help="no charging at all")
    g = p.add_argument_group("route")
    g.add_argument("--objective", choices=("time", "energy"), default="time", help="time (default) or energy")
    g.add_argument("--mode", choices=("adaptive", "fixed"), default="adaptive", help="adaptive (default) or fixed")
    g.add_argument("--method", choices=METHODS, default="exact", help="exact (default) or a Dijkstra baseline")
    assignment_args(g)
    g.add_argument("--battery-level", type=_floats, metavar="F[,F...]", help="battery level per drone, in (0, 1]")
    g.add_argument("--reserve", type=_floats, metavar="F[,F...]", help="reserve per drone, fraction of capacity")
    g.add_argument("--payload", type=_floats, metavar="KG[,KG...]", help="payload per drone (kg)")
    executor_args(p, chunk_help="requests per chunk (default: about 4 chunks per worker thread on Dask; "
                                "locally 256, for the progress bar)")
    p.set_defaults(func=run)


def _cell(x: Any) -> Any:
    if isinstance(x, (float, np.floating)):
        return "" if x != x else repr(float(x))
    return x


def run(args: argparse.Namespace) -> int:
    sky = load_network(args.network, args.nodes)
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
    pairs = read_requests(args.requests, sky)
    planner = Planner(sky, swarm=swarm, mode=args.mode, stations=st, assignment=args.assignment,
                      rotation_max_labels=args.rotation_max_labels, rotation_s=args.rotation_s)
    with executor(args) as client, progress_bar(args, len(pairs), "request", "routing") as tick:
        size = args.chunk_size or (None if client is not None else 256)
        with _Stage("routing", tick is None and sys.stderr.isatty() and not args.no_progress):
            b = planner.route_many(pairs, objective=args.objective, method=args.method, full=False, client=client,
                                   chunk_size=size, progress=tick if tick is not None else False)
    with atomic_open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for k, (s, t) in enumerate(pairs):
            w.writerow([s, t, STATUS[int(b.status[k])], bool(b.status[k] == 0), _cell(b.total_time_s[k]),
                        _cell(b.total_energy_j[k]), _cell(b.travel_time_s[k]), _cell(b.node_time_s[k]),
                        int(b.n_stops[k]), int(b.n_hops[k]), int(b.labels[k]), bool(b.optimal[k]),
                        _cell(b.rotation_time_s[k])])
    c = b.counts()
    ok = b.status == 0
    mean = float(np.mean(b.total_time_s[ok])) if ok.any() else float("nan")
    sys.stdout.write(f"{len(pairs)} requests on {sky.name or 'the network'}: served {c['ok']}, "
                     + ", ".join(f"{k} {v}" for k, v in c.items() if k != "ok")
                     + f"; mean delivery time {mean:.1f} s\nwrote {args.out}\n")
    return 0
