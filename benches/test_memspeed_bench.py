"""Selection at memory speed (issue 13, item 5), each beside its baseline in one group:

* at 10,000,000 services: one numpy copy of the three inputs (the baseline), the default
  ``select``, ``select(out=...)`` into preallocated buffers (all outputs, and formation + energy
  only), and the aggregate-only path (one scenario);
* over 100 wind scenarios of the 164,754 Porto services: one ``aggregate`` call against 100
  default ``select`` calls (the target's baseline) and 100 ``select(out=...)`` calls into one
  preallocated result (a stronger one: no fresh arrays, so no page faults); skipped, with the
  reason, when the Porto network is not found.

Run: ``pytest benches/test_memspeed_bench.py --benchmark-only`` (release build); compare the
ratios within one run. ``docs/performance_memory.md`` has the numbers.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import sdaas_fast as sf
from conftest import services
from sdaas_fast.selection import aggregate

N = 10_000_000
ROUNDS = {"rounds": 7, "iterations": 1, "warmup_rounds": 1}


@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize("impl", ["copy_inputs", "default", "out", "out_formation_energy", "aggregate"])
def test_memspeed_10m(benchmark, impl: str, mode: str) -> None:  # type: ignore[no-untyped-def]
    L, W, D = services(N)
    benchmark.group = f"memory speed {mode} n={N:,}"
    benchmark.extra_info["services"] = N
    if impl == "copy_inputs":  # the baseline: read 24 B and write 24 B per service
        benchmark.pedantic(lambda: (L.copy(), W.copy(), D.copy()), **ROUNDS)
        return
    if impl == "default":
        r = benchmark.pedantic(lambda: sf.select(L, W, D, mode=mode), **ROUNDS)
        assert r.n_selected > 0.5 * N
        return
    if impl == "out":
        prev = sf.select(L, W, D, mode=mode)
        r = benchmark.pedantic(lambda: sf.select(L, W, D, mode=mode, out=prev), **ROUNDS)  # type: ignore[arg-type]
        assert r.energy_j is prev.energy_j
        return
    if impl == "out_formation_energy":
        fe = ("formation", "energy_j")
        part = sf.select(L, W, D, mode=mode, outputs=fe)  # type: ignore[arg-type]
        p = benchmark.pedantic(lambda: sf.select(L, W, D, mode=mode, outputs=fe, out=part), **ROUNDS)  # type: ignore[arg-type]
        assert p.energy_j is part.energy_j
        return
    W2, D2 = W[None, :], D[None, :]
    a = benchmark.pedantic(lambda: aggregate(L, (W2, D2), mode=mode), **ROUNDS)  # type: ignore[arg-type]
    assert a.n_selected[0] > 0.5 * N


@pytest.fixture(scope="module")
def porto_winds() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if "SDAAS_NETWORKS" not in os.environ:
        pytest.skip("SDAAS_NETWORKS is not set and ../shared/data/networks was not found: no Porto network")
    try:
        sky = sf.datasets.resolve("porto")
    except Exception as e:  # not found on the search path
        pytest.skip(f"the Porto network is not available: {e}")
    ws = [sky.paper_wind(seed=k).wind for k in range(100)]
    assert all(w is not None for w in ws)
    model = sf.EnergyModel()
    speed = np.stack([w.select_speed_mps for w in ws if w is not None])
    codes = np.stack([w.codes_for(model.table) for w in ws if w is not None])
    return np.ascontiguousarray(sky.length_m, dtype=np.float64), speed, codes


@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize("impl", ["select_x100", "select_out_x100", "aggregate_x100"])
def test_porto_sweep_100(benchmark, porto_winds, impl: str, mode: str) -> None:  # type: ignore[no-untyped-def]
    L, W, D = porto_winds
    benchmark.group = f"Porto sweep {mode}: 100 scenarios x {len(L):,} services"
    benchmark.extra_info["services"] = len(L)
    benchmark.extra_info["scenarios"] = W.shape[0]
    if impl == "select_x100":  # the baseline: 100 default calls, totals from the result
        def run() -> list[float]:
            return [sf.select(L, W[i], D[i], mode=mode).total_energy_j() for i in range(W.shape[0])]  # type: ignore[arg-type]
        totals = benchmark.pedantic(run, rounds=5, iterations=1, warmup_rounds=1)
        assert len(totals) == 100
        return
    if impl == "select_out_x100":  # a stronger baseline: 100 calls into one preallocated result
        prev = sf.select(L, W[0], D[0], mode=mode)  # type: ignore[arg-type]

        def run_out() -> list[float]:
            return [sf.select(L, W[i], D[i], mode=mode, out=prev).total_energy_j() for i in range(W.shape[0])]  # type: ignore[arg-type]
        totals = benchmark.pedantic(run_out, rounds=5, iterations=1, warmup_rounds=1)
        assert len(totals) == 100
        return
    a = benchmark.pedantic(lambda: aggregate(L, (W, D), mode=mode), rounds=5, iterations=1, warmup_rounds=1)  # type: ignore[arg-type]
    assert len(a) == 100


# Paired, interleaved rounds. The tests above time each call in its own test, one after the
# other, so a spell of noise on the shared VM (page faults, a neighbour's burst) lands on one
# side of a ratio only. Here every round times the baseline and each call back to back, in an
# order that rotates from round to round, and the ratios are taken round by round: both sides
# of each ratio see the same machine. ``extra_info`` holds the per-call medians (s), the median
# of the per-round ratios and each target's verdict; the benchmark's own time is a whole round.
PAIRED_ROUNDS = 15


def _paired(fns: dict[str, object], base: str, rounds: int) -> dict[str, list[float]]:
    import time

    names = list(fns)
    times: dict[str, list[float]] = {k: [] for k in names}
    for r in range(rounds):
        for k in names[r % len(names):] + names[: r % len(names)]:  # rotate the order
            t0 = time.perf_counter()
            x = fns[k]()  # type: ignore[operator]
            times[k].append(time.perf_counter() - t0)
            del x
    return times


def _record(benchmark, times: dict[str, list[float]], base: str, targets: dict[str, tuple[str, float]]) -> dict[str, float]:  # type: ignore[no-untyped-def]
    import statistics

    ratios = {k: statistics.median(a / b for a, b in zip(v, times[base])) for k, v in times.items() if k != base}
    benchmark.extra_info["median_s"] = {k: statistics.median(v) for k, v in times.items()}
    benchmark.extra_info["paired_ratio"] = ratios
    benchmark.extra_info["targets"] = {k: {"rule": rule, "limit": lim, "ratio": ratios[k],
                                           "holds": ratios[k] <= lim if rule == "<=" else ratios[k] >= lim}
                                       for k, (rule, lim) in targets.items()}
    return ratios


@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
def test_memspeed_10m_paired(benchmark, mode: str) -> None:  # type: ignore[no-untyped-def]
    """The 10M targets, paired: the default call at most 2x one numpy copy of the inputs, and
    ``select(out=...)`` at most 1.5x, each ratio taken within a round."""
    L, W, D = services(N)
    benchmark.group = f"memory speed {mode} n={N:,}, paired rounds"
    prev = sf.select(L, W, D, mode=mode)
    fe = ("formation", "energy_j")
    part = sf.select(L, W, D, mode=mode, outputs=fe)  # type: ignore[arg-type]
    W2, D2 = W[None, :], D[None, :]
    fns = {
        "copy_inputs": lambda: (L.copy(), W.copy(), D.copy()),
        "default": lambda: sf.select(L, W, D, mode=mode),
        "out": lambda: sf.select(L, W, D, mode=mode, out=prev),  # type: ignore[arg-type]
        "out_formation_energy": lambda: sf.select(L, W, D, mode=mode, outputs=fe, out=part),  # type: ignore[arg-type]
        "aggregate": lambda: aggregate(L, (W2, D2), mode=mode),  # type: ignore[arg-type]
    }
    times = benchmark.pedantic(lambda: _paired(fns, "copy_inputs", PAIRED_ROUNDS), rounds=1, iterations=1,
                               warmup_rounds=0)
    r = _record(benchmark, times, "copy_inputs", {"default": ("<=", 2.0), "out": ("<=", 1.5)})
    assert all(v > 0 for v in r.values())
    assert prev.n_selected > 0.5 * N


@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
def test_porto_sweep_100_paired(benchmark, porto_winds, mode: str) -> None:  # type: ignore[no-untyped-def]
    """The sweep target, paired: one ``aggregate`` over the 100 Porto scenarios at least 5x
    faster than 100 default ``select`` calls, the ratio taken within a round."""
    L, W, D = porto_winds
    benchmark.group = f"Porto sweep {mode}: 100 scenarios x {len(L):,} services, paired rounds"
    fns = {
        "select_x100": lambda: [sf.select(L, W[i], D[i], mode=mode).total_energy_j() for i in range(W.shape[0])],  # type: ignore[arg-type]
        "aggregate_x100": lambda: aggregate(L, (W, D), mode=mode),  # type: ignore[arg-type]
    }
    times = benchmark.pedantic(lambda: _paired(fns, "select_x100", PAIRED_ROUNDS), rounds=1, iterations=1,
                               warmup_rounds=0)
    # the target reads "aggregate at least 5x faster": the baseline over the aggregate
    import statistics

    speedup = statistics.median(a / b for a, b in zip(times["select_x100"], times["aggregate_x100"]))
    benchmark.extra_info["median_s"] = {k: statistics.median(v) for k, v in times.items()}
    benchmark.extra_info["paired_speedup"] = speedup
    benchmark.extra_info["targets"] = {"aggregate_x100": {"rule": ">=", "limit": 5.0, "ratio": speedup,
                                                          "holds": speedup >= 5.0}}
    assert speedup > 0
