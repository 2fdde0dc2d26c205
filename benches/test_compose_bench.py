"""Composition benchmarks: one query and a 10,000-request batch on Copenhagen (shipped, 2,732
nodes) and Porto (62,764 nodes, from ../shared), beside the two Dijkstra baselines and networkx's
shortest paths (travel time only, battery ignored). Paper wind (seed 0), 10 % of nodes stations
with 2 pads of 100 W.

    pytest benches/test_compose_bench.py --benchmark-only

Each batch records its per-request time distribution (mean, p50, p90, p99, max; measured in the
core around each request, inside the batch) and labels in ``extra_info``. The same numbers for a
whole 10,000-request run, with the answers compared request by request against an earlier run:
``python -m sdaas_fast.experiments.city_scale`` (docs/compose.md, "City scale").

The Porto batch runs the first 200 of the 10,000 requests by default (about a minute for the
exact method on 2 cores); ``SDAAS_BENCH_PORTO_REQUESTS=10000`` runs all of them (about 50
minutes). The station graph behind the exact search's bounds is built before the timed runs and
timed on its own (``test_station_graph_build``).
"""

from __future__ import annotations

import os
from functools import cache

import numpy as np
import pytest

from sdaas_fast.experiments.baselines import load_network, random_requests
from sdaas_fast.routing import Planner, Stations

N_BATCH = 10_000
N_PORTO = int(os.environ.get("SDAAS_BENCH_PORTO_REQUESTS", "200"))


@cache
def setup(network: str) -> tuple[Planner, np.ndarray]:
    try:
        sky = load_network(network)
    except FileNotFoundError as e:
        pytest.skip(str(e))
    if sky.n_components > 1:
        sky = sky.largest_component()
    sky = sky.paper_wind(seed=0)
    p = Planner(sky, stations=Stations.random(sky, seed=0))
    p.prepare()  # the station graph (timed in test_station_graph_build)
    return p, random_requests(sky.n_nodes, N_BATCH, seed=0)


NETWORKS = ["copenhagen", "porto"]
METHODS = ["exact", "dijkstra_check", "dijkstra_node_time"]


@pytest.mark.parametrize("network", NETWORKS)
@pytest.mark.parametrize("method", METHODS)
def test_one_query(benchmark, network: str, method: str) -> None:  # type: ignore[no-untyped-def]
    p, pairs = setup(network)
    s, t = (int(x) for x in pairs[0])
    r = benchmark(p._core.route, s, t, "time", method)
    # 0 ok, 1 unreachable, 2 battery, 3 label limit
    assert r["status"] in (0, 1, 2, 3)
    benchmark.extra_info["status"] = int(r["status"])
    benchmark.extra_info["optimal"] = bool(r["optimal"])


@pytest.mark.parametrize("network", NETWORKS)
@pytest.mark.parametrize("method", METHODS)
def test_batch(benchmark, network: str, method: str) -> None:  # type: ignore[no-untyped-def]
    p, pairs = setup(network)
    n = N_BATCH if network == "copenhagen" else N_PORTO
    b = benchmark.pedantic(p.route_many, args=(pairs[:n],), kwargs={"by_index": True, "full": False, "method": method},
                           rounds=1, iterations=1)
    benchmark.extra_info["requests"] = n
    benchmark.extra_info["share_served"] = float(b.feasible.mean())
    benchmark.extra_info["proven_optimal"] = int((b.optimal & b.feasible).sum())
    _distribution(benchmark, b)


def _distribution(benchmark, b) -> None:  # type: ignore[no-untyped-def]
    """The per-request time distribution (measured in the core inside the batch) and labels."""
    t = np.asarray(b.elapsed_s) * 1e3
    for name, q in (("p50", 0.5), ("p90", 0.9), ("p99", 0.99)):
        benchmark.extra_info[f"{name}_ms"] = float(np.quantile(t, q))
    benchmark.extra_info["mean_ms"] = float(t.mean())
    benchmark.extra_info["max_ms"] = float(t.max())
    benchmark.extra_info["labels_p50"] = float(np.median(b.labels))
    benchmark.extra_info["labels_max"] = int(b.labels.max())


@pytest.mark.parametrize("network", NETWORKS)
@pytest.mark.parametrize("epsilon", [0.01, 0.05])
def test_batch_epsilon(benchmark, network: str, epsilon: float) -> None:  # type: ignore[no-untyped-def]
    """The bounded approximation on the same batch (compare with test_batch[exact])."""
    p, pairs = setup(network)
    n = N_BATCH if network == "copenhagen" else N_PORTO
    b = benchmark.pedantic(p.route_many, args=(pairs[:n],),
                           kwargs={"by_index": True, "full": False, "epsilon": epsilon}, rounds=1, iterations=1)
    benchmark.extra_info["requests"] = n
    benchmark.extra_info["max_gap"] = float(np.nanmax(b.gap()))
    _distribution(benchmark, b)


@pytest.mark.parametrize("network", NETWORKS)
def test_compose_one_off_calls(benchmark, network: str) -> None:  # type: ignore[no-untyped-def]
    """A loop of sdaas_fast.compose calls: the first builds the planner (and its station graph)
    and the others take it from the planner cache (compare with test_one_query[exact])."""
    from sdaas_fast.routing import compose

    p, pairs = setup(network)
    s, t = (int(x) for x in pairs[0])
    sky = p.skyway
    a, b = sky.node_id(s), sky.node_id(t)
    compose(sky, a, b, stations=p.stations)  # the cache's first build, outside the timing
    r = benchmark(compose, sky, a, b, stations=p.stations)
    benchmark.extra_info["feasible"] = bool(r.feasible)


@pytest.mark.parametrize("network", NETWORKS)
def test_station_graph_build(benchmark, network: str) -> None:  # type: ignore[no-untyped-def]
    p, _ = setup(network)
    fresh = Planner(p.skyway, stations=Stations.random(p.skyway, seed=0))
    legs = benchmark.pedantic(fresh.prepare, rounds=1, iterations=1)
    benchmark.extra_info["station_legs"] = legs


@pytest.mark.parametrize("network", NETWORKS)
def test_networkx_shortest_paths(benchmark, network: str) -> None:  # type: ignore[no-untyped-def]
    nx = pytest.importorskip("networkx")
    p, pairs = setup(network)
    sky = p.skyway
    svc = p.services()
    G = nx.DiGraph()
    ok = svc["safe"]
    G.add_weighted_edges_from(zip(sky.u[ok].tolist(), sky.v[ok].tolist(), svc["travel_s"][ok].tolist(), strict=True))
    sub = pairs[:200]

    def run() -> int:
        k = 0
        for s, t in sub.tolist():
            try:
                nx.dijkstra_path_length(G, s, t)
                k += 1
            except (nx.NetworkXNoPath, nx.NodeNotFound):
                pass
        return k

    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info["requests"] = len(sub)
