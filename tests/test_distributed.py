"""Sweeps and request batches on a real Dask cluster: a ``distributed.LocalCluster`` of 2 worker
processes (one thread each) on loopback, shared by the whole module. The results are identical
to the local ones, each worker builds a planner once, and a worker killed in the middle of a
sweep or a batch loses nothing."""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

distributed = pytest.importorskip(
    "distributed", reason="the Dask tests need the 'distributed' extra: pip install 'sdaas-fast[distributed]'")
pd = pytest.importorskip("pandas", reason="sweeps return pandas DataFrames: pip install 'sdaas-fast[distributed]'")

import sdaas_fast as sf  # noqa: E402
from sdaas_fast.routing import Planner, Stations, clear_planner_cache, planner_cache_info  # noqa: E402

pytestmark = pytest.mark.cluster

BATCH_FIELDS = ("source", "target", "status", "total_time_s", "total_energy_j", "travel_time_s", "node_time_s",
                "n_stops", "n_hops", "labels", "optimal")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


@pytest.fixture(scope="module")
def sky() -> sf.Skyway:
    return sf.datasets.resolve("copenhagen")


# 3 % of nodes as stations: a station graph that builds in well under a second (every worker and
# every routing scenario builds one), with routes that still stop to charge
STATIONS = {"share": 0.03, "pads": 2, "seed": 0}


@pytest.fixture(scope="module")
def planner(sky: sf.Skyway) -> Planner:
    return Planner(sky.paper_wind(seed=0), stations=Stations.random(sky, **STATIONS))


def _pairs(sky: sf.Skyway, n: int, seed: int) -> np.ndarray:
    src, tgt = sf.scenarios.random_requests(sky.n_nodes, n, seed)
    return np.stack([src, tgt], axis=1)


def _same_batch(a: Any, b: Any) -> None:
    for name in BATCH_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    if a.routes is not None or b.routes is not None:
        assert [r.nodes for r in a.routes] == [r.nodes for r in b.routes]
        assert [r.source for r in a.routes] == [r.source for r in b.routes]
        assert [r.table() for r in a.routes] == [r.table() for r in b.routes]


def _healthy(client: Any) -> None:
    client.wait_for_workers(2, timeout=120)


def _kill_one_worker_after_first(client: Any) -> tuple[Any, threading.Event]:
    """A progress callback that SIGKILLs one worker process when the first chunk is back."""
    pids = client.run(os.getpid)
    victim = sorted(pids)[0]
    killed = threading.Event()

    def tick(_: int) -> None:
        if not killed.is_set():
            killed.set()
            os.kill(pids[victim], signal.SIGKILL)

    return tick, killed


# ----------------------------------------------------------------------------- identical results
def test_sweep_rows_are_identical_to_the_local_run(client: Any, sky: sf.Skyway) -> None:
    kw: dict[str, Any] = dict(seeds=[0, 1, 2], modes=["adaptive", "fixed"], objectives=["energy", "reserve"],
                              wind=[{"kind": "paper"}, {"kind": "field", "speed_mps": 9, "from_bearing_deg": 200}],
                              swarms=[None, {"name": "heavy", "payload_kg": 0.8}])
    local = sf.sweep(sky, **kw)
    on_cluster = sf.sweep(sky, **kw, client=client)
    pd.testing.assert_frame_equal(on_cluster, local)
    pd.testing.assert_frame_equal(sf.sweep(sky, **kw, client=client, chunk_size=7), local)


def test_routing_sweep_is_identical_to_the_local_run(client: Any, sky: sf.Skyway) -> None:
    kw: dict[str, Any] = dict(seeds=[0, 1], modes=["adaptive", "fixed"], requests=8, requests_seed=3, stations=STATIONS)
    pd.testing.assert_frame_equal(sf.sweep(sky, **kw, client=client, chunk_size=1), sf.sweep(sky, **kw))


def test_route_many_in_request_order_identical_to_local(client: Any, sky: sf.Skyway, planner: Planner) -> None:
    pairs = _pairs(sky, 60, 1)
    local = planner.route_many(pairs, by_index=True)
    _same_batch(planner.route_many(pairs, by_index=True, client=client, chunk_size=7), local)
    ids = [(sky.node_id(a), sky.node_id(b)) for a, b in pairs.tolist()]
    summary = planner.route_many(ids, full=False, client=client)
    _same_batch(summary, planner.route_many(ids, full=False))
    assert summary.routes is None


def test_compose_many_on_the_cluster(client: Any, sky: sf.Skyway) -> None:
    w = sky.paper_wind(seed=2)
    ids = [(sky.node_id(a), sky.node_id(b)) for a, b in _pairs(sky, 12, 4).tolist()]
    st = Stations.random(sky, **{**STATIONS, "seed": 1})
    local = sf.compose_many(w, ids, stations=st, mode="fixed", objective="energy")
    remote = sf.compose_many(w, ids, stations=st, mode="fixed", objective="energy", client=client, chunk_size=5)
    assert [r.nodes for r in remote] == [r.nodes for r in local]
    assert [(r.source, r.target) for r in remote] == ids
    assert [r.total_energy_j for r in remote] == [r.total_energy_j for r in local]


def test_pickles_cross_processes(client: Any, sky: sf.Skyway, planner: Planner) -> None:
    w = sky.field_wind(speed_mps=7, from_bearing_deg=90, seed=3)
    assert client.submit(lambda s: s.token(), w).result() == w.token()
    r = client.submit(lambda s: sf.select(s, mode="fixed"), w).result()
    local = sf.select(w, mode="fixed")
    np.testing.assert_array_equal(r.energy_j, local.energy_j)
    assert r.fixed_formation_name == local.fixed_formation_name
    a, b = sky.node_id(10), sky.node_id(2000)
    remote = client.submit(lambda p: p.route(a, b), planner).result()
    assert remote.nodes == planner.route(a, b).nodes


# ----------------------------------------------------------------------------- the planner is built once per worker
def test_each_worker_builds_the_planner_once(client: Any, sky: sf.Skyway) -> None:
    client.run(clear_planner_cache)
    p = Planner(sky.paper_wind(seed=6), stations=Stations.random(sky, **{**STATIONS, "seed": 6}))
    pairs = _pairs(sky, 40, 6)
    ref = p.route_many(pairs, by_index=True, full=False)
    for _ in range(2):  # two calls of 8 chunks each
        _same_batch(p.route_many(pairs, by_index=True, full=False, client=client, chunk_size=5), ref)
    info = client.run(planner_cache_info)
    assert len(info) == 2
    for addr, c in info.items():
        assert c["builds"] <= 1, (addr, c)
        # Dask may deserialize what it was sent more than once (a scatter, a copy from a peer):
        # every restore after the first is a cache hit, not a build
        assert c["hits"] == c["restores"] - c["builds"] and c["cached"] == c["builds"], (addr, c)
    assert sum(c["restores"] for c in info.values()) >= 2


# ----------------------------------------------------------------------------- faults
def test_a_worker_killed_mid_batch_loses_nothing(client: Any, sky: sf.Skyway, planner: Planner) -> None:
    _healthy(client)
    pairs = _pairs(sky, 240, 8)
    ref = planner.route_many(pairs, by_index=True, full=False)
    tick, killed = _kill_one_worker_after_first(client)
    got = planner.route_many(pairs, by_index=True, full=False, client=client, chunk_size=6, progress=tick)
    assert killed.is_set()
    _same_batch(got, ref)
    _healthy(client)  # the nanny restarted it


def test_a_worker_killed_mid_sweep_loses_nothing(client: Any, sky: sf.Skyway) -> None:
    _healthy(client)
    kw: dict[str, Any] = dict(seeds=list(range(6)), modes=["adaptive", "fixed"], requests=12, requests_seed=9,
                              stations=STATIONS, route_method="dijkstra_node_time")
    ref = sf.sweep(sky, **kw)
    tick, killed = _kill_one_worker_after_first(client)
    got = sf.sweep(sky, **kw, client=client, chunk_size=1, progress=tick)
    assert killed.is_set()
    pd.testing.assert_frame_equal(got, ref)
    _healthy(client)


def test_a_bad_grid_fails_before_the_cluster_works(client: Any, sky: sf.Skyway, monkeypatch: pytest.MonkeyPatch) -> None:
    import sdaas_fast.scenarios.runner as runner

    def never(*a: Any, **k: Any) -> None:
        raise AssertionError("work was sent to the cluster")

    monkeypatch.setattr(runner, "map_ordered", never)
    with pytest.raises(sf.InputError, match=r"^scenario 1 \(") as e:
        sf.sweep(sky, seeds=[0, 1], swarms=[None, sf.Swarm(n_drones=3)], client=client)
    assert e.value.index == 1 and "3 drones" in str(e.value)


# ----------------------------------------------------------------------------- the commands on a cluster
def test_commands_with_scheduler(client: Any, sky: sf.Skyway, tmp_path: Any, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pyarrow")
    from sdaas_fast.cli import main

    address = client.scheduler.address
    g = tmp_path / "grid.toml"
    g.write_text('network = "copenhagen"\nseeds = 3\nmodes = ["adaptive", "fixed"]\n')
    assert main(["sweep", str(g), "--out", str(tmp_path / "a"), "--no-figure", "--no-progress"]) == 0
    assert main(["sweep", str(g), "--out", str(tmp_path / "b"), "--no-figure", "--no-progress",
                 "--scheduler", address, "--chunk-size", "2"]) == 0
    assert "a Dask cluster at" in capsys.readouterr().out
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "b" / "sweep.parquet"),
                                  pd.read_parquet(tmp_path / "a" / "sweep.parquet"))
    req = tmp_path / "req.csv"
    req.write_text("source,target\n" + "".join(f"{sky.node_id(a)},{sky.node_id(b)}\n"
                                              for a, b in _pairs(sky, 9, 2).tolist()))
    args = ["route-batch", str(req), "--no-progress", "--station-share", "0.03"]
    assert main([*args, "-o", str(tmp_path / "local.csv")]) == 0
    assert main([*args, "-o", str(tmp_path / "remote.csv"), "--scheduler", address, "--chunk-size", "4"]) == 0
    assert (tmp_path / "local.csv").read_text() == (tmp_path / "remote.csv").read_text()
