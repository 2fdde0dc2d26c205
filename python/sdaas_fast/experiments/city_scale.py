"""Routing at city scale: the per-request cost of the exact planner on a real city, beside
networkx's Dijkstra and the two baselines, and how it grows with the network.

Two measurements, one command each::

    # one network: the per-request time distribution (p50, p90, p99, max), labels, the
    # planner's preparation time and the process's peak memory, networkx Dijkstra (travel time,
    # battery ignored) on the same pairs in the same run, and the two baselines
    python -m sdaas_fast.experiments.city_scale --network porto --requests 10000 --json porto.json

    # cost against network size: balls of Porto from 5,000 nodes to the whole city, and Porto
    # tiled k x k (--tile 4: about 1M nodes), 200 requests each, with a log-log figure
    python -m sdaas_fast.experiments.city_scale --network porto --sizes 5000,10000,20000,40000 \\
        --tile 2,4 --requests 200 --json scaling.json --plot scaling.png

Every request is a seeded uniform (source, target) pair (:func:`random_requests`; ``--requests
N`` takes the first N of the seeded 10,000 of ``experiments.baselines``), the wind the
paper's synthesis (seed 0), the stations the seeded default (10 % of the nodes, 2 pads of 100
W). ``--compare OLD.json`` holds the answers (status, delivery time) of a run equal to those of
an earlier run request by request (relative 1e-9), as the issue's exactness check asks.

The per-request time is measured in the core around each query (``RouteBatch.elapsed_s``), in a
batch on all cores, so it is the latency a request sees while the others run beside it; the
batch's wall time over the requests is the throughput (``ms_per_request``).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import write_text
from .._geo import haversine_m
from ..routing import Planner, Stations
from .baselines import load_network, random_requests
from .plotting import pyplot, savefig

if TYPE_CHECKING:  # pragma: no cover
    from ..skyway import Skyway

__all__ = ["ball", "compare_answers", "main", "measure", "networkx_dijkstra", "plot_scaling", "scaling", "tile"]


def _peak_rss_mb() -> float:
    """This process's peak resident memory so far (MB; Linux reports KiB)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return float(r) / 1024.0 if sys.platform != "darwin" else float(r) / 2**20


def ball(sky: Skyway, n_nodes: int) -> Skyway:
    """The sub-network of about ``n_nodes`` nodes nearest (straight line) to the network's
    centre, its largest component, wind kept: a smaller city cut out of a real one."""
    if n_nodes >= sky.n_nodes:
        return sky
    lat0, lon0 = float(np.median(sky.lat)), float(np.median(sky.lon))
    d = np.asarray(haversine_m(np.full(sky.n_nodes, lat0), np.full(sky.n_nodes, lon0), sky.lat, sky.lon))
    keep = np.argsort(d, kind="stable")[:n_nodes]
    return sky.subnetwork(keep).largest_component()


def tile(sky: Skyway, k: int, *, bridges: int = 40) -> Skyway:
    """A synthetic city of ``k x k`` copies of ``sky`` side by side (shifted in latitude and
    longitude by the network's extent), neighbouring copies joined by ``bridges`` roads between
    the nodes nearest their shared edge (paired by position along it, straight-line length).
    No wind (give it one with ``.paper_wind``); the stations of the experiments are drawn anew."""
    if k < 1:
        raise ValueError(f"k: expected >= 1, got {k}")
    n = sky.n_nodes
    lat, lon = np.asarray(sky.lat), np.asarray(sky.lon)
    dlat = float(lat.max() - lat.min()) * 1.02
    dlon = float(lon.max() - lon.min()) * 1.02
    east = np.argsort(-lon, kind="stable")[:bridges]
    west = np.argsort(lon, kind="stable")[:bridges]
    north = np.argsort(-lat, kind="stable")[:bridges]
    south = np.argsort(lat, kind="stable")[:bridges]
    east, west = east[np.argsort(lat[east])], west[np.argsort(lat[west])]
    north, south = north[np.argsort(lon[north])], south[np.argsort(lon[south])]
    ru, rv, lf, lr = sky.road_u, sky.road_v, sky.length_m[0::2], sky.length_m[1::2]
    us, vs, lfs, lrs, lats, lons = [], [], [], [], [], []
    for i in range(k):
        for j in range(k):
            off = (i * k + j) * n
            us.append(ru + off)
            vs.append(rv + off)
            lfs.append(lf)
            lrs.append(lr)
            lats.append(lat + i * dlat)
            lons.append(lon + j * dlon)
    all_lat, all_lon = np.concatenate(lats), np.concatenate(lons)
    for i in range(k):
        for j in range(k):
            off = (i * k + j) * n
            if j + 1 < k:  # east edge of (i, j) to the west edge of (i, j + 1)
                a, b = east + off, west + off + n
                us.append(a)
                vs.append(b)
            if i + 1 < k:  # north edge of (i, j) to the south edge of (i + 1, j)
                a, b = north + off, south + off + k * n
                us.append(a)
                vs.append(b)
    for extra_u, extra_v in zip(us[k * k:], vs[k * k:], strict=True):
        m = np.asarray(haversine_m(all_lat[extra_u], all_lon[extra_u], all_lat[extra_v], all_lon[extra_v]))
        lfs.append(m)
        lrs.append(m)
    from ..skyway.network import Skyway as _Skyway

    return _Skyway(node_ids=np.arange(k * k * n, dtype=np.int64), lat=all_lat, lon=all_lon,
                   road_u=np.concatenate(us), road_v=np.concatenate(vs), length_fwd=np.concatenate(lfs),
                   length_rev=np.concatenate(lrs), pads=np.zeros(k * k * n, dtype=np.int64),
                   charge_power_w=np.full(k * k * n, np.nan), highway=None, dropped={},
                   name=f"{sky.name or 'skyway'} tiled {k}x{k}", warn=False, wind=None)


def networkx_dijkstra(sky: Skyway, planner: Planner, pairs: np.ndarray) -> dict[str, Any]:
    """networkx's Dijkstra on travel time over the services with safe wind (battery ignored)
    for ``pairs`` (node indices): the unconstrained cost a routing engine pays, as a reference.
    The graph build is timed apart from the queries."""
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    svc = planner.services()
    safe = np.asarray(svc["safe"])
    travel = np.asarray(svc["travel_s"])
    t0 = time.perf_counter()
    g = nx.DiGraph()
    g.add_nodes_from(range(sky.n_nodes))
    u, v = np.asarray(sky.u), np.asarray(sky.v)
    for s in np.flatnonzero(safe).tolist():
        a, b, w = int(u[s]), int(v[s]), float(travel[s])
        if not g.has_edge(a, b) or g[a][b]["weight"] > w:
            g.add_edge(a, b, weight=w)
    build_s = time.perf_counter() - t0
    times = np.empty(len(pairs))
    for k, (s, t) in enumerate(pairs.tolist()):
        t1 = time.perf_counter()
        try:
            nx.dijkstra_path_length(g, s, t, weight="weight")
        except nx.NetworkXNoPath:
            pass
        times[k] = time.perf_counter() - t1
    return {"requests": int(len(pairs)), "graph_build_s": build_s, **_dist(times)}


def _dist(t: np.ndarray) -> dict[str, float]:
    """Mean and quantiles of per-request times (s -> ms)."""
    if t.size == 0:
        return {k: math.nan for k in ("mean_ms", "p50_ms", "p90_ms", "p99_ms", "max_ms")}
    return {"mean_ms": float(t.mean() * 1e3), "p50_ms": float(np.quantile(t, 0.5) * 1e3),
            "p90_ms": float(np.quantile(t, 0.9) * 1e3), "p99_ms": float(np.quantile(t, 0.99) * 1e3),
            "max_ms": float(t.max() * 1e3)}


def measure(sky: Skyway, *, n_requests: int, seed: int = 0, wind_seed: int = 0, threads: int | None = None,
            networkx_requests: int = 200, baselines: bool = True, epsilon: float = 0.0,
            time_limit_s: float | None = None, answers: bool = True,
            station_graph_max_entries: int | None = None) -> dict[str, Any]:
    """The exact planner on ``n_requests`` seeded requests of ``sky`` (its largest component,
    the paper's wind with ``wind_seed``, the default stations with ``seed``): preparation time
    and peak memory, the per-request time distribution and labels, the batch throughput, with
    networkx Dijkstra on the first ``networkx_requests`` pairs and the two baselines on all of
    them. With ``answers`` the result holds every request's status and delivery time.
    ``station_graph_max_entries``: the planner's station-graph budget (None: its default)."""
    if sky.n_components > 1:
        sky = sky.largest_component()
    if sky.wind is None:
        sky = sky.paper_wind(seed=wind_seed)
    rss0 = _peak_rss_mb()
    t0 = time.perf_counter()
    from ..routing.defaults import DEFAULT_STATION_GRAPH_MAX_ENTRIES

    budget = DEFAULT_STATION_GRAPH_MAX_ENTRIES if station_graph_max_entries is None else station_graph_max_entries
    planner = Planner(sky, stations=Stations.random(sky, seed=seed), station_graph_max_entries=budget)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    legs = planner.prepare()
    prepare_s = time.perf_counter() - t0
    rss1 = _peak_rss_mb()
    # the first n of the seeded 10,000 of the comparisons (experiments.baselines), so that a
    # shorter run answers the same requests as the start of a longer one
    pairs = random_requests(sky.n_nodes, max(n_requests, 10_000), seed=seed)[:n_requests]
    t0 = time.perf_counter()
    b = planner.route_many(pairs, by_index=True, full=False, threads=threads, epsilon=epsilon,
                           time_limit_s=time_limit_s)
    wall = time.perf_counter() - t0
    ok = b.feasible
    out: dict[str, Any] = {
        "network": sky.name, "nodes": sky.n_nodes, "services": sky.n_services,
        "stations": planner.stations.n_stations, "requests": n_requests, "seed": seed, "wind_seed": wind_seed,
        "epsilon": epsilon, "time_limit_s": time_limit_s,
        "planner_build_s": build_s, "prepare_s": prepare_s, "station_legs": legs,
        "station_graph_max_entries": planner.options.station_graph_max_entries,
        "peak_rss_mb_before_prepare": rss0, "peak_rss_mb_after_prepare": rss1,
        "exact": {
            "batch_s": wall, "ms_per_request": wall / max(n_requests, 1) * 1e3,
            **_dist(np.asarray(b.elapsed_s)),
            "status": b.counts(), "proven_optimal": int((b.optimal & ok).sum()),
            "max_gap": float(np.nanmax(b.gap())) if ok.any() else math.nan,
            "labels_p50": float(np.median(b.labels)) if n_requests else math.nan,
            "labels_p99": float(np.quantile(b.labels, 0.99)) if n_requests else math.nan,
            "labels_max": int(b.labels.max()) if n_requests else 0,
            "peak_rss_mb": _peak_rss_mb(),
        },
    }
    if answers:
        out["answers"] = {"status": [int(x) for x in b.status], "total_time_s": b.total_time_s.tolist(),
                          "optimal": [bool(x) for x in b.optimal], "labels": [int(x) for x in b.labels],
                          "elapsed_s": np.asarray(b.elapsed_s).tolist()}
    if baselines:
        for m in ("dijkstra_check", "dijkstra_node_time"):
            t0 = time.perf_counter()
            bb = planner.route_many(pairs, by_index=True, full=False, threads=threads, method=m, progress=False)
            w = time.perf_counter() - t0
            out[m] = {"batch_s": w, "ms_per_request": w / max(n_requests, 1) * 1e3, **_dist(np.asarray(bb.elapsed_s)),
                      "share_served": float(bb.feasible.mean()) if n_requests else math.nan}
    if networkx_requests:
        out["networkx_dijkstra"] = networkx_dijkstra(sky, planner, pairs[:networkx_requests])
    return out


def compare_answers(new: dict[str, Any], old: dict[str, Any], rel: float = 1e-9) -> dict[str, Any]:
    """Request by request: the same status and, where served, the same delivery time (within a
    relative ``rel``: summation order may differ between equal-time routes) in two runs of
    :func:`measure` (or of a JSON holding ``status`` and ``total_time_s`` lists)."""
    a = new.get("answers", new)
    b = old.get("answers", old)
    n = min(len(a["status"]), len(b["status"]))

    def code(x: Any) -> int:
        names = ("ok", "unreachable", "battery", "label limit", "time limit")
        if isinstance(x, str) and not x.isdigit():
            return names.index(x)
        return int(x)

    diff_status = [k for k in range(n) if code(a["status"][k]) != code(b["status"][k])]
    diff_time = [k for k in range(n) if code(a["status"][k]) == 0 and code(b["status"][k]) == 0
                 and not math.isclose(a["total_time_s"][k], b["total_time_s"][k], rel_tol=rel)]
    better = [k for k in diff_time if a["total_time_s"][k] < b["total_time_s"][k]]
    return {"compared": n, "status_differs": diff_status, "time_differs": diff_time, "new_is_faster_route": better}


def scaling(sky: Skyway, *, sizes: Sequence[int], tiles: Sequence[int], n_requests: int, seed: int = 0,
            threads: int | None = None, time_limit_s: float | None = None,
            station_graph_max_entries: int | None = None, whole: bool = True,
            networkx_requests: int = 50) -> list[dict[str, Any]]:
    """:func:`measure` (no answers, networkx on ``networkx_requests`` pairs, no baselines) on
    balls of ``sky`` of the given node counts, on ``sky`` itself (unless not ``whole``), and on
    ``sky`` tiled ``k x k`` for each ``k``; ``time_limit_s`` and ``station_graph_max_entries``
    as in :func:`measure`."""
    from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

    nets: list[tuple[str, Skyway]] = [(f"ball {n}", ball(sky, n)) for n in sorted(sizes) if n < sky.n_nodes]
    if whole:
        nets.append(("whole", sky))
    nets += [(f"tiled {k}x{k}", tile(sky, k)) for k in tiles if k > 1]
    rows = []
    for label, net in tqdm(nets, desc="networks", unit="network"):
        r = measure(net, n_requests=n_requests, seed=seed, threads=threads, networkx_requests=networkx_requests,
                    baselines=False, answers=False, time_limit_s=time_limit_s,
                    station_graph_max_entries=station_graph_max_entries)
        r["label"] = label
        rows.append(r)
    return rows


def plot_scaling(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Mean and p99 time per request against nodes (log-log), with the fitted slopes, and
    networkx Dijkstra's mean beside them."""
    plt = pyplot()
    n = np.array([r["nodes"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for key, name, style in (("mean_ms", "exact, mean", "o-"), ("p99_ms", "exact, p99", "s--")):
        y = np.array([r["exact"][key] for r in rows])
        slope = float(np.polyfit(np.log(n), np.log(y), 1)[0]) if len(rows) > 1 else math.nan
        ax.plot(n, y, style, label=f"{name} (slope {slope:.2f})")
    y = np.array([r["networkx_dijkstra"]["mean_ms"] for r in rows])
    slope = float(np.polyfit(np.log(n), np.log(y), 1)[0]) if len(rows) > 1 else math.nan
    ax.plot(n, y, "^:", label=f"networkx Dijkstra, mean (slope {slope:.2f})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("nodes")
    ax.set_ylabel("time per request (ms)")
    ax.set_title("Exact routing with charging stops: cost against network size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return savefig(fig, path)


def _fmt(res: dict[str, Any]) -> str:
    e = res["exact"]
    lines = [f"{res['network']}: {res['nodes']} nodes, {res['stations']} stations, {res['requests']} requests",
             f"  prepare {res['prepare_s']:.2f} s ({res['station_legs']} station legs), "
             f"peak memory {e['peak_rss_mb']:.0f} MB",
             f"  exact: {e['ms_per_request']:.1f} ms/request (batch), per request mean {e['mean_ms']:.1f} "
             f"p50 {e['p50_ms']:.1f} p90 {e['p90_ms']:.1f} p99 {e['p99_ms']:.1f} max {e['max_ms']:.1f} ms; "
             f"labels p50 {e['labels_p50']:.0f} max {e['labels_max']}; {e['status']}, "
             f"{e['proven_optimal']} proven optimal, largest gap {e['max_gap']:.4f}"]
    for m in ("dijkstra_check", "dijkstra_node_time"):
        if m in res:
            lines.append(f"  {m}: {res[m]['ms_per_request']:.2f} ms/request, served {res[m]['share_served']:.1%}")
    if "networkx_dijkstra" in res:
        x = res["networkx_dijkstra"]
        lines.append(f"  networkx Dijkstra (no battery): mean {x['mean_ms']:.1f} ms over {x['requests']} requests")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sdaas_fast.experiments.city_scale",
                                 description="Per-request cost of exact routing with charging stops on a city, "
                                             "beside networkx Dijkstra, and against network size.")
    ap.add_argument("--network", default="copenhagen",
                    help="a dataset name or network file (sdaas_fast.datasets.resolve; porto needs SDAAS_NETWORKS)")
    ap.add_argument("--requests", type=int, default=1000, help="seeded random requests (per network)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the requests and the stations")
    ap.add_argument("--threads", type=int, default=None, help="Rust threads (default: all cores)")
    ap.add_argument("--epsilon", type=float, default=0.0, help="bounded approximation (0: exact)")
    ap.add_argument("--time-limit", type=float, default=None, help="per-request time limit (s)")
    ap.add_argument("--networkx-requests", type=int, default=200, help="pairs networkx Dijkstra also runs")
    ap.add_argument("--sizes", default="", help="comma-separated node counts of sub-networks: run the scaling")
    ap.add_argument("--tile", default="", help="comma-separated k: the network tiled k x k, in the scaling")
    ap.add_argument("--station-graph-max-entries", type=int, default=None,
                    help="the planner's station-graph budget in entries (default: the planner's, 100,000,000)")
    ap.add_argument("--no-whole", action="store_true", help="with --sizes/--tile: skip the network itself")
    ap.add_argument("--compare", type=Path, default=None, help="an earlier --json: compare answers request by request")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    ap.add_argument("--plot", type=Path, default=None, help="the scaling figure (with --sizes/--tile)")
    a = ap.parse_args(argv)
    sky = load_network(a.network)
    if a.sizes or a.tile:
        sizes = [int(x) for x in a.sizes.split(",") if x]
        tiles = [int(x) for x in a.tile.split(",") if x]
        rows = scaling(sky, sizes=sizes, tiles=tiles, n_requests=a.requests, seed=a.seed, threads=a.threads,
                       time_limit_s=a.time_limit, station_graph_max_entries=a.station_graph_max_entries,
                       whole=not a.no_whole, networkx_requests=min(50, a.networkx_requests))
        for r in rows:
            print(f"[{r['label']}]\n" + _fmt(r))
        if a.json:
            write_text(a.json, json.dumps({"rows": rows}, indent=1))
        if a.plot:
            print("figure:", plot_scaling(rows, a.plot))
        return 0
    res = measure(sky, n_requests=a.requests, seed=a.seed, threads=a.threads, networkx_requests=a.networkx_requests,
                  epsilon=a.epsilon, time_limit_s=a.time_limit, station_graph_max_entries=a.station_graph_max_entries)
    print(_fmt(res))
    if a.compare is not None:
        cmp = compare_answers(res, json.loads(a.compare.read_text()))
        res["comparison"] = {"against": str(a.compare), **cmp}
        print(f"  answers against {a.compare}: {cmp['compared']} compared, {len(cmp['status_differs'])} status "
              f"differ, {len(cmp['time_differs'])} delivery times differ")
    if a.json:
        write_text(a.json, json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
