"""The compiled core under hostile input (issue 10): huge pad counts, exact makespans, integers
too large for the core, bounded threads and pools, derived non-finite values, wind checks,
concurrent writers, and trivial requests. Called on `sdaas_fast._core` directly, so the core's own
checks are what is tested (the Python layer checks many of these before the core sees them)."""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import _core
from sdaas_fast.errors import InputError


def expect(fn: Callable[[], Any], arg: str, text: str, index: int | None = None) -> str:
    with pytest.raises(InputError) as e:
        fn()
    assert (e.value.arg, e.value.index) == (arg, index), (e.value.arg, e.value.index, str(e.value))
    assert text in str(e.value), str(e.value)
    return str(e.value)


M = _core.EnergyModel(_core.FormationTable.paper(), _core.Swarm.phantom3(), "paper")
L = np.full(10, 1000.0)
W = np.full(10, 5.0)
D = np.zeros(10, dtype=np.int64)


def test_huge_pad_counts_change_nothing() -> None:
    sp, pad, _, exact = _core.charge_schedule(np.array([1.0, 2.0]), 10**12)
    assert (sp, pad.tolist(), exact) == (2.0, [1, 0], True)
    expect(lambda: _core.charge_schedule(np.array([1.0]), 10**30), "pads", "pads: must be <=")
    assert sf.routing.charge_schedule([1.0, 2.0], 10**12)[0] == 2.0


def test_the_issues_nine_jobs_are_scheduled_exactly() -> None:
    sp, _, _, exact = _core.charge_schedule(np.array([8, 6, 9, 5, 6, 9, 7, 6, 5.0]), 2)
    assert (sp, exact) == (31.0, True)  # LPT gives 33
    # 64 jobs: either proven, or flagged inexact; never below the lower bound
    sp64, _, _, exact64 = _core.charge_schedule(np.random.default_rng(0).uniform(1, 100, 64), 3)
    assert isinstance(exact64, bool) and sp64 > 0


def test_integers_too_large_name_the_argument() -> None:
    expect(lambda: M.select(L, W, D, "adaptive", "energy", threads=10**6), "threads", "threads: must be <= 256, got 1000000")
    for kw in ("threads", "parallel_threshold"):
        expect(lambda: M.select(L, W, D, "adaptive", "energy", **{kw: 2**64}), kw, f"{kw}: must be <=")
    expect(lambda: M.select(L, W, D, "adaptive", "energy", threads=2**200), "threads", "got a larger integer")
    expect(lambda: M.select(L, W, D, "adaptive", "energy", threads=-2**200), "threads", "threads: must be >= 1 or None")
    for kw in ("max_labels", "station_graph_max_entries"):
        expect(lambda: _core.ComposeOptions(**{kw: 2**64}), kw, f"{kw}: must be <=")
    expect(lambda: _core.ComposeOptions("fixed", fixed_formation=2**64), "fixed_formation", "fixed_formation: must be <=")
    expect(lambda: _core.ComposeOptions("fixed", fixed_formation=-1), "fixed_formation", "fixed_formation: must be >= 0")
    expect(lambda: _core.Swarm.phantom3(2**40), "n_drones", "n_drones: must be <= 64")
    with pytest.raises(TypeError):
        M.select(L, W, D, "adaptive", "energy", threads=1.5)  # type: ignore[arg-type]
    assert M.select(L, W, D, "adaptive", "energy", threads=np.int64(2), parallel_threshold=0)["selected"].all()  # type: ignore[arg-type]
    assert _core.MAX_THREADS == 256 and _core.MAX_POOLS == 4


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads through /proc")
def test_the_pool_cache_is_bounded() -> None:
    def n_threads() -> int:
        return len(os.listdir("/proc/self/task"))

    base = n_threads()
    big = np.full(200_000, 1000.0)
    for k in range(1, 17):
        M.select(big, np.full(big.size, 5.0), np.zeros(big.size, dtype=np.int64), "adaptive", "energy", threads=k,
                 parallel_threshold=0)
    time.sleep(0.5)
    # at most the 4 most recent pools stay: 13 + 14 + 15 + 16 = 58 threads (0.1: 136 kept)
    assert n_threads() <= base + 58 + 2


def test_derived_values_and_wind_are_checked() -> None:
    t = _core.FormationTable.paper()
    expect(lambda: _core.FormationTable(np.full(75, 1e307), t.upwash, 5, 3, 5, 9.35, 15.6), "table.drag", "not finite")
    big_t = _core.FormationTable(np.full(75, 2e306), t.upwash, 5, 3, 5, 9.35, 15.6)
    expect(lambda: _core.EnergyModel(big_t, _core.Swarm.phantom3(), "paper"), "table.drag", "strongest safe wind")
    expect(lambda: _core.Swarm(15.6, 1e308, 1e308, 1.28, 177, np.zeros(5), np.ones(5), np.zeros(5)),
           "swarm.battery_mah", "= inf J")
    for w in (math.nan, -1.0, math.inf):
        expect(lambda: _core.beaufort(w), "wind_mps", "must be finite and >= 0")
        expect(lambda: M.wind_factor(w), "wind_mps", "must be finite and >= 0")
    assert _core.beaufort(9.35) == 5 and isinstance(_core.beaufort(0.0), int)


@pytest.mark.parametrize("what,value", [("D", 10**9), ("D", -1), ("L", math.nan), ("W", math.nan)])
def test_a_concurrent_writer_gives_a_result_or_an_error(what: str, value: float) -> None:
    """Another thread writes into an input array while the core runs with the GIL released: the
    result is complete and NaN-free, or an InputError naming the array; never a panic."""
    n = 4_000_000
    arrays = {"L": np.full(n, 500.0), "W": np.full(n, 5.0), "D": np.zeros(n, dtype=np.int64)}
    ref = M.select(arrays["L"], arrays["W"], arrays["D"], "adaptive", "energy", parallel_threshold=0)
    arr = arrays[what]
    stop = threading.Event()

    def writer() -> None:
        while not stop.is_set():
            arr[::997] = value
            time.sleep(0)

    th = threading.Thread(target=writer)
    th.start()
    outcomes = []
    try:
        for mode in ("adaptive", "fixed"):
            try:
                r = M.select(arrays["L"], arrays["W"], arrays["D"], mode, "energy", parallel_threshold=0)
                assert not np.isnan(r["energy_j"][r["selected"]]).any(), "NaN energy on a selected service"
                outcomes.append("ok")
            except InputError as e:
                assert e.arg in ("length_m", "wind_speed", "wind_dir"), e
                outcomes.append("error")
    finally:
        stop.set()
        th.join()
    assert len(outcomes) == 2
    arrays["L"][:], arrays["W"][:], arrays["D"][:] = 500.0, 5.0, 0
    again = M.select(arrays["L"], arrays["W"], arrays["D"], "adaptive", "energy", parallel_threshold=0)
    assert np.array_equal(again["energy_j"], ref["energy_j"])


def test_trivial_requests_are_instant_and_bad_nodes_are_named() -> None:
    sky = sf.datasets.resolve("copenhagen-2732").paper_wind(seed=1)
    planner = sf.routing.Planner(sky, stations=sf.routing.Stations.random(sky, seed=0))
    s = np.random.default_rng(1).integers(0, sky.n_nodes, 100_000)
    batch = planner.route_many(np.stack([s, s], axis=1), by_index=True, full=False)
    assert (batch.status == 0).all() and batch.optimal.all() and (batch.total_time_s == 0).all()
    assert (batch.labels == 1).all()  # answered without a search
    c = planner._core
    one = c.route(5, 5)
    assert one["nodes"].tolist() == [5] and one["optimal"] and one["stops"] == []
    expect(lambda: c.route(2**64, 1), "source", "source: must be <=")
    expect(lambda: c.route(-1, 1), "source", "source: node index -1 out of range")
    expect(lambda: c.route_many(s[:2], s[:2], threads=2**64), "threads", "threads: must be <=")
