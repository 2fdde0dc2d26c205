"""Issue 11, long batches: `compose_many` and `Planner.route_many` run in chunks from Python
with a tqdm bar after 1 s (`progress=`), give the same results as one core call, and return one
batch type that is a sequence of routes."""

from __future__ import annotations

import time

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast.experiments.baselines import random_requests
from sdaas_fast.routing import Planner, RouteBatch, Stations
from sdaas_fast.routing import planner as planner_mod


@pytest.fixture(scope="module")
def planner() -> Planner:
    sky = sf.datasets.copenhagen().paper_wind(seed=0)
    return Planner(sky, stations=Stations.random(sky, seed=0))


def test_chunks_give_the_results_of_one_core_call(planner: Planner) -> None:
    pairs = random_requests(planner.skyway.n_nodes, 700, seed=5)  # 700 > 256: 3 chunks (256, 256, 188)
    src, tgt = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    one = planner._core.route_many(src, tgt, "time", "exact", True, None)
    b = planner.route_many(pairs, by_index=True, progress=False)
    for k in ("status", "total_time_s", "total_energy_j", "n_stops", "labels", "optimal"):
        np.testing.assert_array_equal(getattr(b, k), np.asarray(one[k]), err_msg=k)
    assert [r.nodes for r in b] == [[planner.skyway.node_id(i) for i in d["nodes"]] for d in one["routes"]]


def test_shared_targets_give_the_routes_of_single_requests(planner: Planner) -> None:
    """Requests to the same target share its bounds (TargetBounds, computed once per target in a
    core call; the chunks are cut from the requests sorted by target): the answers are those of
    one request at a time, in request order, whatever the chunking."""
    rng = np.random.default_rng(3)
    n = planner.skyway.n_nodes
    targets = rng.integers(0, n, 4)
    pairs = np.stack([rng.integers(0, n, 600), targets[rng.integers(0, 4, 600)]], axis=1)
    pairs[7] = (targets[2], targets[2])  # a trivial request inside a group
    whole = planner.route_many(pairs, by_index=True, progress=False, chunk_size=600)
    chunked = planner.route_many(pairs, by_index=True, progress=False, chunk_size=256)
    for k in ("status", "total_time_s", "total_energy_j", "n_stops", "labels", "optimal", "lower_bound"):
        np.testing.assert_array_equal(getattr(chunked, k), getattr(whole, k), err_msg=k)
    assert [r.nodes for r in chunked] == [r.nodes for r in whole]
    ids = planner.skyway.node_ids
    for k in range(0, 600, 15):
        one = planner.route(ids[pairs[k, 0]], ids[pairs[k, 1]])
        assert whole[k].nodes == one.nodes and whole[k].labels == one.labels, k
        assert whole[k].total_time_s == one.total_time_s and whole[k].optimal == one.optimal, k


def test_progress_bar_after_a_second(planner: Planner, monkeypatch: pytest.MonkeyPatch,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    calls: list[tuple[int, bool]] = []
    real = planner_mod._bar

    def spy(total: int, enabled: bool):  # type: ignore[no-untyped-def]
        calls.append((total, enabled))
        return real(total, enabled)

    monkeypatch.setattr(planner_mod, "_bar", spy)
    pairs = random_requests(planner.skyway.n_nodes, 3000, seed=1)
    t = time.perf_counter()
    planner.route_many(pairs, by_index=True, full=False)
    took = time.perf_counter() - t
    err = capsys.readouterr().err
    assert calls == [(3000, True)]
    if took > 2.0:  # the bar appears only after 1 s
        assert "routes:" in err
    planner.route_many(pairs[:600], by_index=True, full=False, progress=False)  # no bar
    assert calls[-1] == (600, False) and capsys.readouterr().err == ""
    planner.route_many(pairs[:10], by_index=True, full=False)  # a bar, never shown: done in < 1 s
    assert calls[-1] == (10, True) and capsys.readouterr().err == ""
    with pytest.raises(TypeError, match="progress: expected True or False"):
        planner.route_many(pairs[:100], by_index=True, progress="yes")  # type: ignore[arg-type]


def test_progress_from_inside_one_core_call(planner: Planner, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without chunk_size the batch is one core call (up to LOCAL_CHUNK requests), which reports
    its answered requests as it goes; the counts sum to the batch, the answers are the chunked
    run's, a batch over LOCAL_CHUNK runs in chunks that report from inside too, and an exception
    the callable raises stops the batch and comes out of route_many."""
    pairs = random_requests(planner.skyway.n_nodes, 2000, seed=2)
    seen: list[int] = []
    whole = planner.route_many(pairs, by_index=True, full=False, progress=seen.append)
    assert sum(seen) == 2000 and min(seen) > 0
    chunked = planner.route_many(pairs, by_index=True, full=False, progress=False, chunk_size=300)
    for name in ("status", "total_time_s", "labels", "optimal", "lower_bound"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(chunked, name))
    monkeypatch.setattr(planner_mod, "LOCAL_CHUNK", 700)
    seen.clear()
    parts = planner.route_many(pairs, by_index=True, full=True, progress=seen.append)
    assert sum(seen) == 2000 and min(seen) > 0
    for name in ("status", "total_time_s", "labels", "optimal", "lower_bound"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(parts, name))
    assert parts.routes is not None
    np.testing.assert_array_equal([r.total_time_s for r in parts.routes], whole.total_time_s)

    class Stop(Exception):
        pass

    def stop(k: int) -> None:
        raise Stop(k)

    with pytest.raises(Stop):
        planner.route_many(pairs, by_index=True, full=False, progress=stop)


def test_one_batch_type_iterable_and_indexable(planner: Planner) -> None:
    sky = planner.skyway
    pairs = [(0, 1500), (2189, 2311), (5, 5)]
    many = sf.compose_many(sky, pairs, stations=planner.stations)
    batch = planner.route_many(pairs)
    for b in (many, batch):
        assert isinstance(b, RouteBatch) and len(b) == 3
        assert [r.nodes for r in b] == [planner.route(*p).nodes for p in pairs]
        assert b[1].total_time_s == b.total_time_s[1] and b[-1].source == 5
        assert [r.target for r in b[:2]] == [1500, 2311]
        assert b.routes is not None and b.routes[0] is b[0]  # the old attribute access
    assert "RouteBatch(3 requests: ok 3)" == repr(many)
    summary = planner.route_many(pairs, full=False)
    assert len(summary) == 3 and summary.counts()["ok"] == 3
    with pytest.raises(TypeError, match="summary arrays only"):
        summary[0]
    # places in a batch
    lat, lon = float(sky.lat[0]), float(sky.lon[0])
    assert sf.compose_many(sky, [((lat, lon), 1500)], stations=planner.stations)[0].nodes == many[0].nodes
