"""A chunked request batch, locally against a Dask LocalCluster of 2 worker processes (one
thread each), and a 24-scenario selection sweep likewise: 500 Copenhagen requests (shipped
network, paper wind seed 0, 10 % of nodes stations with 2 pads). The planners are warm: the
cluster's workers have built theirs (with the station graph) before the timed rounds, which is
what a long batch or sweep sees after its first chunk.

    pytest benches/test_distributed_bench.py --benchmark-only

Skipped without the ``distributed`` extra. docs/distributed.md has the numbers and
``scripts/measure_distributed.py`` the cold (first call) timings."""

from __future__ import annotations

from collections.abc import Iterator
from functools import cache
from typing import Any

import numpy as np
import pytest

distributed = pytest.importorskip("distributed", reason="needs the 'distributed' extra")
pytest.importorskip("pandas", reason="needs the 'distributed' extra")

import sdaas_fast as sf  # noqa: E402
from sdaas_fast.routing import Planner, Stations  # noqa: E402

N = 500
SWEEP = dict(seeds=[0, 1, 2], modes=["adaptive", "fixed"], objectives=["energy", "reserve"],
             wind=[{"kind": "paper"}, {"kind": "field", "speed_mps": 8, "from_bearing_deg": 270}])


@cache
def setup() -> tuple[sf.Skyway, Planner, np.ndarray]:
    sky = sf.datasets.resolve("copenhagen")
    p = Planner(sky.paper_wind(seed=0), stations=Stations.random(sky, seed=0))
    p.prepare()
    src, tgt = sf.scenarios.random_requests(sky.n_nodes, N, 0)
    return sky, p, np.stack([src, tgt], axis=1)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
            distributed.Client(c) as cl:
        _, p, pairs = setup()
        p.route_many(pairs[:8], by_index=True, full=False, client=cl, chunk_size=4)  # warm: each worker builds it
        yield cl


def test_batch_local(benchmark: Any) -> None:
    _, p, pairs = setup()
    benchmark.pedantic(lambda: p.route_many(pairs, by_index=True, full=False), rounds=3, iterations=1)


def test_batch_cluster_2_workers(benchmark: Any, client: Any) -> None:
    _, p, pairs = setup()
    benchmark.pedantic(lambda: p.route_many(pairs, by_index=True, full=False, client=client), rounds=3, iterations=1)


def test_sweep_local(benchmark: Any) -> None:
    sky, _, _ = setup()
    benchmark.pedantic(lambda: sf.sweep(sky, **SWEEP), rounds=3, iterations=1)


def test_sweep_cluster_2_workers(benchmark: Any, client: Any) -> None:
    sky, _, _ = setup()
    benchmark.pedantic(lambda: sf.sweep(sky, **SWEEP, client=client), rounds=3, iterations=1)
