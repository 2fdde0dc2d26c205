"""Baselines for composition, as the follow-up papers compare, and the 10,000-request comparison.

Both baselines run in Rust (``rust/src/compose/``) on the same model as the exact search:

* ``dijkstra_check`` -- Dijkstra on travel time over the services with safe wind, battery
  ignored; then the path is flown, charging to full at a station on the path only when some drone
  could not otherwise reach the next station on the path (or the target). The request fails
  ("battery") when a drone would go below its reserve.
* ``dijkstra_node_time`` -- Dijkstra on travel time plus node time: one label (the earliest
  arrival) per node, carrying the battery; a service the battery cannot fly is flown after
  charging to full at its start node when that node is a station. Greedy: it keeps only the
  earliest arrival, so it can miss routes that arrive later with more battery.

The comparison (one command)::

    python -m sdaas_fast.experiments.baselines                       # Copenhagen 2,732 nodes, 10,000 requests
    python -m sdaas_fast.experiments.baselines --network porto --requests 2000
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import datasets
from .._atomic import write_text
from .._geo import haversine_m
from ..routing import (
    DEFAULT_CHARGE_POWER_W,
    DEFAULT_MAX_LABELS,
    DEFAULT_PADS,
    DEFAULT_STATION_SHARE,
    STATUS,
    Planner,
    Route,
    Stations,
    compose,
)
from ..routing.defaults import Method, RouteObjective
from ..energy.model import Mode
from .plotting import pyplot, savefig

if TYPE_CHECKING:  # pragma: no cover
    from ..skyway import Skyway

__all__ = ["BINS_KM", "METHOD_NAMES", "compare", "dijkstra_node_time", "dijkstra_then_check", "format_comparison",
           "load_network", "main", "plot_comparison", "random_requests"]

METHOD_NAMES = {
    "exact": "exact label setting",
    "dijkstra_check": "Dijkstra (travel time), checked after",
    "dijkstra_node_time": "Dijkstra (travel + node time)",
}
BINS_KM = (0.0, 1.0, 2.0, 3.0, 4.0, 6.0, math.inf)
"""Straight-line source-target distance bins (km) of the comparison."""

def dijkstra_then_check(skyway: Skyway, source: Any, target: Any, **kwargs: Any) -> Route:
    """The first baseline (see the module docs); keyword arguments are those of
    :func:`sdaas_fast.compose`."""
    return compose(skyway, source, target, method="dijkstra_check", **kwargs)


def dijkstra_node_time(skyway: Skyway, source: Any, target: Any, **kwargs: Any) -> Route:
    """The second baseline (see the module docs); keyword arguments are those of
    :func:`sdaas_fast.compose`."""
    return compose(skyway, source, target, method="dijkstra_node_time", **kwargs)


def random_requests(n_nodes: int, n: int, seed: int = 0) -> np.ndarray:
    """``n`` seeded (source, target) node-index pairs, uniform over distinct nodes."""
    rng = np.random.default_rng(seed)
    s = rng.integers(0, n_nodes, n)
    t = (s + rng.integers(1, n_nodes, n)) % n_nodes  # uniform over the other nodes
    return np.stack([s, t], axis=1).astype(np.int64)


def load_network(name: str) -> Skyway:
    """A network by name or file, as :func:`sdaas_fast.datasets.resolve` reads it (``porto`` is
    found through ``SDAAS_NETWORKS``)."""
    return datasets.resolve(name)


def compare(
    skyway: Skyway,
    *,
    n_requests: int = 10_000,
    seed: int = 0,
    stations: Stations | None = None,
    methods: Sequence[Method] = ("exact", "dijkstra_check", "dijkstra_node_time"),
    objective: RouteObjective = "time",
    mode: Mode = "adaptive",
    threads: int | None = None,
    bins_km: Sequence[float] = BINS_KM,
    **planner_kwargs: Any,
) -> dict[str, Any]:
    """Runs every method on the same seeded random requests and summarises: the share served,
    the mean delivery time by straight-line distance bin (over the requests *every* method
    served, so the times are comparable, and over each method's own served requests), the mean
    number of stops, and the run time (Rust, all threads, GIL released).

    The skyway should carry wind (default calm) and stations (default: the skyway's own, or
    :meth:`Stations.random` with the module defaults when it has none)."""
    if stations is None:
        own = Stations.from_skyway(skyway)
        stations = own if own.n_stations else Stations.random(skyway, share=DEFAULT_STATION_SHARE, pads=DEFAULT_PADS,
                                                               charge_power_w=DEFAULT_CHARGE_POWER_W, seed=seed)
    t0 = time.perf_counter()
    planner = Planner(skyway, stations=stations, mode=mode, **planner_kwargs)
    build_s = time.perf_counter() - t0
    pairs = random_requests(skyway.n_nodes, n_requests, seed)
    dist_km = np.asarray(haversine_m(skyway.lat[pairs[:, 0]], skyway.lon[pairs[:, 0]],
                                     skyway.lat[pairs[:, 1]], skyway.lon[pairs[:, 1]])) / 1000.0
    edges = np.asarray(bins_km, dtype=np.float64)
    which = np.clip(np.searchsorted(edges, dist_km, side="right") - 1, 0, len(edges) - 2)
    runs: dict[str, Any] = {}
    for method in methods:
        t = time.perf_counter()
        b = planner.route_many(pairs, objective=objective, method=method, full=False, threads=threads, by_index=True)
        runs[method] = {"batch": b, "run_s": time.perf_counter() - t}
    common = np.logical_and.reduce([r["batch"].feasible for r in runs.values()])
    out: dict[str, Any] = {
        "network": skyway.name or "skyway", "nodes": skyway.n_nodes, "services": skyway.n_services,
        "stations": stations.n_stations, "requests": n_requests, "seed": seed, "objective": objective, "mode": mode,
        "build_s": build_s, "bins_km": [float(x) for x in edges], "bin_counts": np.bincount(which, minlength=len(edges) - 1).tolist(),
        "served_by_all": int(common.sum()), "methods": {},
    }
    for m, r in runs.items():
        b = r["batch"]
        ok = b.feasible
        per_bin_common, per_bin_own, served_bin = [], [], []
        for k in range(len(edges) - 1):
            in_bin = which == k
            sel_c = in_bin & common
            sel_o = in_bin & ok
            per_bin_common.append(float(np.mean(b.total_time_s[sel_c])) if sel_c.any() else math.nan)
            per_bin_own.append(float(np.mean(b.total_time_s[sel_o])) if sel_o.any() else math.nan)
            served_bin.append(float(np.mean(ok[in_bin])) if in_bin.any() else math.nan)
        out["methods"][m] = {
            "name": METHOD_NAMES[m],
            "served": int(ok.sum()),
            "share_served": float(ok.mean()) if n_requests else math.nan,
            "status": b.counts(),
            "run_s": r["run_s"],
            "ms_per_request": 1000.0 * r["run_s"] / max(n_requests, 1),
            "mean_time_common_s": float(np.mean(b.total_time_s[common])) if common.any() else math.nan,
            "mean_time_by_bin_common_s": per_bin_common,
            "mean_time_by_bin_own_s": per_bin_own,
            "share_served_by_bin": served_bin,
            "mean_stops": float(np.mean(b.n_stops[ok])) if ok.any() else math.nan,
            "max_labels": int(b.labels.max()) if n_requests else 0,
            "proven_optimal": int(np.count_nonzero(b.optimal & ok)),
        }
    if "exact" in runs and common.any():
        ex = runs["exact"]["batch"].total_time_s
        for m, r in runs.items():
            ratio = r["batch"].total_time_s[common] / ex[common]
            out["methods"][m]["time_vs_exact_mean"] = float(np.mean(ratio))
            out["methods"][m]["time_vs_exact_max"] = float(np.max(ratio))
    return out


def plot_comparison(res: dict[str, Any], path: str | Path) -> Path:
    """Draws the comparison as a PNG (matplotlib, the ``plot`` extra): the share of requests
    served and the mean delivery time over the requests every method served, by straight-line
    distance."""
    plt = pyplot()
    edges = res["bins_km"]
    labels = [_bin_label(edges[k], edges[k + 1]) for k in range(len(edges) - 1)]
    x = np.arange(len(labels))
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    ms = list(res["methods"].values())
    w = 0.8 / max(len(ms), 1)
    for k, m in enumerate(ms):
        a.bar(x + (k - (len(ms) - 1) / 2) * w, [100 * v for v in m["share_served_by_bin"]], w, label=m["name"])
        b.plot(x, [v / 60.0 for v in m["mean_time_by_bin_common_s"]], marker="o", label=m["name"])
    for ax in (a, b):
        ax.set_xticks(x, labels)
        ax.set_xlabel("straight-line distance")
    a.set_ylabel("requests served (%)")
    a.set_ylim(0, 105)
    b.set_ylabel("mean delivery time (min)")
    b.set_yscale("log")
    b.set_title(f"over the {res['served_by_all']} requests every method served", fontsize=9)
    b.legend(fontsize=8, loc="upper left")
    fig.suptitle(f"{res['network']}: {res['requests']} requests, {res['stations']} stations, objective {res['objective']}")
    fig.tight_layout()
    out = Path(path)
    savefig(fig, out, dpi=120)
    plt.close(fig)
    return out


def _bin_label(lo: float, hi: float) -> str:
    return f"{lo:g}+ km" if math.isinf(hi) else f"{lo:g}-{hi:g} km"


def format_comparison(res: dict[str, Any]) -> str:
    """The comparison as Markdown tables."""
    edges = res["bins_km"]
    labels = [_bin_label(edges[k], edges[k + 1]) for k in range(len(edges) - 1)]
    ms = res["methods"]
    lines = [
        f"{res['network']}: {res['nodes']} nodes, {res['services']} services, {res['stations']} stations; "
        f"{res['requests']} seeded random requests (seed {res['seed']}), objective {res['objective']}, mode {res['mode']}",
        "",
        "| method | served | share | proven optimal | unreachable | battery | label limit | mean stops | run time (s) | ms/request |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for m in ms.values():
        s = m["status"]
        lines.append(f"| {m['name']} | {m['served']} | {100 * m['share_served']:.1f}% | {m['proven_optimal']} | "
                     f"{s['unreachable']} | {s['battery']} | "
                     f"{s['label limit']} | {m['mean_stops']:.2f} | {m['run_s']:.2f} | {m['ms_per_request']:.3f} |")
    lines += ["", f"Mean delivery time (s) by straight-line distance, over the {res['served_by_all']} requests every method served:", "",
              "| method | " + " | ".join(labels) + " | all |", "|---|" + "---:|" * (len(labels) + 1)]
    lines.append("| requests in bin | " + " | ".join(str(c) for c in res["bin_counts"]) + f" | {res['requests']} |")
    for m in ms.values():
        cells = ["-" if math.isnan(x) else f"{x:.1f}" for x in m["mean_time_by_bin_common_s"]]
        lines.append(f"| {m['name']} | " + " | ".join(cells) + f" | {m['mean_time_common_s']:.1f} |")
    lines += ["", "Share served by distance:", "", "| method | " + " | ".join(labels) + " |", "|---|" + "---:|" * len(labels)]
    for m in ms.values():
        cells = ["-" if math.isnan(x) else f"{100 * x:.1f}%" for x in m["share_served_by_bin"]]
        lines.append(f"| {m['name']} | " + " | ".join(cells) + " |")
    if any("time_vs_exact_mean" in m for m in ms.values()):
        lines += ["", "Delivery time relative to the exact optimum (requests every method served): "
                  + "; ".join(f"{m['name']} mean {m['time_vs_exact_mean']:.3f}x, max {m['time_vs_exact_max']:.2f}x"
                              for m in ms.values() if "time_vs_exact_mean" in m)]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sdaas_fast.experiments.baselines",
                                 description="Exact composition vs the Dijkstra baselines on seeded random requests.")
    ap.add_argument("--network", default="copenhagen",
                    help="copenhagen (default), copenhagen-full, porto (found through SDAAS_NETWORKS), an edges CSV, "
                         "a .graphml or an OSM XML file")
    ap.add_argument("--requests", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0, help="seed of the requests and the stations")
    ap.add_argument("--wind-seed", type=int, default=0, help="seed of the paper's wind synthesis")
    ap.add_argument("--calm", action="store_true", help="no wind instead of the paper's synthesis")
    ap.add_argument("--station-share", type=float, default=DEFAULT_STATION_SHARE)
    ap.add_argument("--pads", type=int, default=DEFAULT_PADS)
    ap.add_argument("--charge-power", type=float, default=DEFAULT_CHARGE_POWER_W, help="W per pad")
    ap.add_argument("--objective", choices=("time", "energy"), default="time")
    ap.add_argument("--mode", choices=("adaptive", "fixed"), default="adaptive")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--max-labels", type=int, default=DEFAULT_MAX_LABELS,
                    help=f"label cap of the exact search per request (default {DEFAULT_MAX_LABELS:,}); at the cap it "
                         "returns the better baseline route, not proven optimal")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers as JSON")
    ap.add_argument("--plot", type=Path, default=None,
                    help="also draw served share and delivery time by distance as a PNG (needs matplotlib)")
    a = ap.parse_args(argv)
    sky = load_network(a.network)
    if sky.n_components > 1:
        sky = sky.largest_component()
    if not a.calm:
        sky = sky.paper_wind(seed=a.wind_seed)
    st = Stations.random(sky, share=a.station_share, pads=a.pads, charge_power_w=a.charge_power, seed=a.seed)
    res = compare(sky, n_requests=a.requests, seed=a.seed, stations=st, objective=a.objective, mode=a.mode,
                  threads=a.threads, max_labels=a.max_labels)
    res["wind"] = "calm" if a.calm else f"paper synthesis, seed {a.wind_seed}"
    res["charge_power_w"] = a.charge_power
    res["pads"] = a.pads
    print(format_comparison(res))
    print(f"\nwind: {res['wind']}; stations: {a.station_share:.0%} of nodes, {a.pads} pads of {a.charge_power:g} W; "
          f"status codes {STATUS}")
    if a.json is not None:
        write_text(a.json, json.dumps(res, indent=2, default=float))
    if a.plot is not None:
        print(f"wrote {plot_comparison(res, a.plot)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
