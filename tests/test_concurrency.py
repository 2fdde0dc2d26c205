"""Concurrency (issue 10): Python threads write into the input arrays while ``sf.select`` and
``Planner.route_many`` run (the GIL is released in the core). The result is correct for some
consistent input (element by element: each service sees one of the values written there) or an
InputError; never a panic, never garbage."""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import InputError
from sdaas_fast.routing import Planner

N = 2_000_000


def _hammer(write: Callable[[int], None]) -> tuple[threading.Event, threading.Thread]:
    stop = threading.Event()

    def run() -> None:
        k = 0
        while not stop.is_set():
            write(k)
            k += 1

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return stop, t


def _select_while(write: Callable[[int], None], L: np.ndarray, W: np.ndarray, D: np.ndarray) -> sf.SelectionResult | None:
    stop, t = _hammer(write)
    try:
        return sf.select(L, W, D, threads=2, return_drone_energy=False)
    except InputError:
        return None
    finally:
        stop.set()
        t.join()


def test_select_sees_a_consistent_value_per_service_while_valid_values_are_written() -> None:
    rng = np.random.default_rng(0)
    L = rng.uniform(10, 3000, N)
    W0, W1 = np.full(N, 5.0), np.full(N, 12.0)
    D0, D1 = np.zeros(N, dtype=np.int64), np.full(N, 2, dtype=np.int64)
    a, b = sf.select(L, W0, D0), sf.select(L, W1, D1)
    c, d = sf.select(L, W0, D1), sf.select(L, W1, D0)
    W, D = W0.copy(), D0.copy()

    def write(k: int) -> None:
        sl = slice(k % 997, None, 997)
        W[sl] = 12.0 if k % 2 else 5.0
        D[sl] = 2 if k % 3 else 0

    res = _select_while(write, L, W, D)
    assert res is not None  # every value written is valid
    e = np.asarray(res.energy_j)
    ok = np.zeros(N, dtype=bool)
    for r in (a, b, c, d):
        ok |= (np.asarray(r.energy_j) == e) | (np.isnan(e) & np.isnan(np.asarray(r.energy_j)))
    assert ok.all(), np.flatnonzero(~ok)[:5]


def _bad_write_case(array: str) -> None:
    rng = np.random.default_rng(1)
    L = rng.uniform(10, 3000, N)
    W = rng.uniform(0, 13, N)
    D = rng.integers(0, 3, N).astype(np.int64)
    target = {"D": D, "L": L, "W": W}[array]
    bad = {"D": 10**9, "L": np.nan, "W": -1.0}[array]
    good = sf.select(L.copy(), W.copy(), D.copy())

    orig = target.copy()

    for delay in (0.0, 0.02, 0.1):  # writes from the start, and from inside the call (after the checks began)
        target[:] = orig

        def write(k: int, delay: float = delay) -> None:
            if k == 0:
                time.sleep(delay)
            target[N // 2 + k % 997::997] = bad if k % 2 else orig[N // 2 + k % 997::997]

        res = _select_while(write, L, W, D)
        if res is None:
            continue  # the core saw a bad value and said so
        e = np.asarray(res.energy_j)
        sel = np.asarray(res.selected)
        assert np.all(np.isfinite(e[sel])), "garbage: NaN energy on a selected service"
        assert sel.shape == np.asarray(good.selected).shape


@pytest.mark.parametrize("array", ["D", "L", "W"])
def test_select_with_invalid_values_written_meanwhile_is_an_error_or_consistent(array: str) -> None:
    # a Rust panic would surface as pyo3's PanicException (a BaseException) and fail this test
    _bad_write_case(array)


def test_route_many_while_the_pairs_array_is_written() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sky = sf.datasets.copenhagen()
    p = Planner(sky)
    n = sky.n_nodes
    rng = np.random.default_rng(2)
    pairs = rng.integers(0, n, (400, 2)).astype(np.int64)
    want = p.route_many(pairs.copy(), by_index=True, full=False)
    orig = pairs.copy()

    def write(k: int) -> None:
        i = k % pairs.shape[0]
        pairs[i, 0] = -5 if k % 2 else orig[i, 0]

    stop, t = _hammer(write)
    try:
        got = p.route_many(pairs, by_index=True, full=False)
    except InputError as e:
        assert e.arg == "pairs"
        got = None
    finally:
        stop.set()
        t.join()
    if got is not None:  # the copy it checked is the one it ran: every pair is the original one
        assert np.array_equal(got.source, orig[:, 0]) and np.array_equal(got.status, want.status)
        assert np.array_equal(got.total_time_s, want.total_time_s, equal_nan=True)


def test_eight_threads_calling_at_once_agree() -> None:
    rng = np.random.default_rng(3)
    L, W, D = rng.uniform(10, 3000, 200_000), rng.uniform(0, 13, 200_000), rng.integers(0, 3, 200_000)
    want = sf.select(L, W, D)
    out: list[np.ndarray] = []

    def run() -> None:
        out.append(np.asarray(sf.select(L, W, D).energy_j))

    ts = [threading.Thread(target=run) for _ in range(8)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert len(out) == 8
    for e in out:
        assert np.array_equal(e, np.asarray(want.energy_j), equal_nan=True)
