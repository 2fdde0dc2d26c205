"""Who flies where (issue 14): ``assignment="best"`` beside ``"fixed"`` at 1M services.

Run: ``pytest benches/test_assignment_bench.py --benchmark-only`` (release build for the
published numbers). One group per (mode, objective, swarm), so one run prints ``fixed`` and
``best`` side by side; the target is ``best`` <= 2x ``fixed``. Two swarms: the paper's (alike
drones: the identity is optimal, the kernel's cheap path) and a heterogeneous one (battery levels
0.5-1, mixed payloads: drones move).
"""

from __future__ import annotations

import numpy as np
import pytest

import sdaas_fast as sf
from conftest import services

N = 1_000_000
SWARMS = {
    "paper": sf.Swarm(),
    "hetero": sf.Swarm(battery_level=[0.5, 1.0, 0.8, 0.65, 0.9], payload_kg=[0.0, 0.5, 0.2, 0.0, 0.5]),
}


@pytest.mark.parametrize("swarm", list(SWARMS))
@pytest.mark.parametrize("objective", ["energy", "reserve"])
@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize("assignment", ["fixed", "best"])
def test_assignment_1m(benchmark, assignment: str, mode: str, objective: str, swarm: str) -> None:  # type: ignore[no-untyped-def]
    L, W, D = services(N)
    model = sf.EnergyModel(swarm=SWARMS[swarm])
    benchmark.group = f"assignment {mode} {objective} {swarm} n={N:,}"
    benchmark.extra_info["services"] = N
    r = benchmark.pedantic(lambda: sf.select(L, W, D, mode=mode, objective=objective, model=model,
                                             assignment=assignment),  # type: ignore[arg-type]
                           rounds=30, iterations=1, warmup_rounds=2)
    assert len(r) == N
    if assignment == "best":
        assert r.assignment is not None and r.assignment.shape == (N, 5)
    else:
        assert r.assignment is None
    assert np.isfinite(r.energy_j[r.selected]).all()


@pytest.mark.parametrize("swarm", list(SWARMS))
@pytest.mark.parametrize("objective", ["energy", "reserve"])
@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
def test_assignment_paired_1m(benchmark, mode: str, objective: str, swarm: str) -> None:  # type: ignore[no-untyped-def]
    """``best`` against ``fixed`` in interleaved pairs: each round times one ``fixed`` call and
    then one ``best`` call on the same inputs, so both see the same machine load. Extra info:
    the median of the per-round ratios ``best / fixed`` (the issue-14 target is <= 2) and their
    spread. The benchmarked time is the pair's."""
    import time

    L, W, D = services(N)
    model = sf.EnergyModel(swarm=SWARMS[swarm])
    benchmark.group = f"assignment paired n={N:,}"
    ratios: list[float] = []

    def pair() -> None:
        t0 = time.perf_counter()
        sf.select(L, W, D, mode=mode, objective=objective, model=model, assignment="fixed")  # type: ignore[arg-type]
        t1 = time.perf_counter()
        sf.select(L, W, D, mode=mode, objective=objective, model=model, assignment="best")  # type: ignore[arg-type]
        ratios.append((time.perf_counter() - t1) / (t1 - t0))

    benchmark.pedantic(pair, rounds=30, iterations=1, warmup_rounds=2)
    r = np.asarray(ratios[2:] if len(ratios) > 30 else ratios)
    benchmark.extra_info["services"] = N
    benchmark.extra_info["ratio_median"] = float(np.median(r))
    benchmark.extra_info["ratio_p25"] = float(np.percentile(r, 25))
    benchmark.extra_info["ratio_p75"] = float(np.percentile(r, 75))
    assert len(r) >= 30


# ------------------------------------------------------------------ rotation in flight (routing)
ROUTE_SWARM = sf.Swarm(battery_level=[0.5, 0.625, 0.75, 0.875, 1.0], payload_kg=[0.5, 0.0, 0.25, 0.5, 0.0])
"""The swarm of ``sdaas reproduce`` section 8 (``ASSIGNMENT_SWARM``)."""
N_ROUTES = 100


@pytest.fixture(scope="module")
def depot_requests():  # type: ignore[no-untyped-def]
    from sdaas_fast._geo import haversine_m

    sky = sf.datasets.copenhagen("2732").paper_wind(seed=2020)
    lat0, lon0 = float(np.median(sky.lat)), float(np.median(sky.lon))
    depot = int(np.argmin(haversine_m(sky.lat, sky.lon, lat0, lon0)))
    rng = np.random.default_rng(2020)
    tgt = rng.choice(np.delete(np.arange(sky.n_nodes), depot), size=N_ROUTES, replace=False)
    pairs = np.stack([np.full(N_ROUTES, depot), tgt], axis=1).astype(np.int64)
    return sky, sf.routing.Stations.random(sky, seed=2020), pairs


@pytest.mark.parametrize("variant", ["fixed", "best", "best-no-exhaustive", "best-rotation-1s", "best-rotation-10s"])
def test_rotation_routes(benchmark, depot_requests, variant: str) -> None:  # type: ignore[no-untyped-def]
    """100 depot deliveries on Copenhagen-2732 (paper wind, 10 % stations), exact routes:
    ``fixed`` beside ``best`` (default budget of the search over every assignment), ``best``
    with ``rotation_max_labels=0``, and ``best`` with a rotation cost (``rotation_s`` 1 s and
    10 s). Extra info: mean delivery time, proven-optimal share, reassignments per route."""
    sky, st, pairs = depot_requests
    a = "fixed" if variant == "fixed" else "best"
    budget = 0 if variant == "best-no-exhaustive" else sf.routing.DEFAULT_ROTATION_MAX_LABELS
    cost = float(variant.split("-")[-1][:-1]) if "rotation" in variant else 0.0
    p = sf.routing.Planner(sky, swarm=ROUTE_SWARM, stations=st, assignment=a, rotation_max_labels=budget,
                           rotation_s=cost)
    p.prepare()
    benchmark.group = f"rotation routes copenhagen-2732 n={N_ROUTES}"
    b = benchmark.pedantic(lambda: p.route_many(pairs, by_index=True, full=False, progress=False),
                           rounds=3, iterations=1, warmup_rounds=0)
    ok = np.asarray(b.feasible)
    benchmark.extra_info["feasible"] = int(ok.sum())
    benchmark.extra_info["mean_time_s"] = float(np.mean(np.asarray(b.total_time_s)[ok]))
    benchmark.extra_info["optimal_share"] = float(np.mean(np.asarray(b.optimal)[ok]))
    full = p.route_many(pairs, by_index=True, full=True, progress=False)
    benchmark.extra_info["reassignments_per_route"] = float(np.mean([r.rotated.sum() for r in full if r.feasible]))
    benchmark.extra_info["rotation_time_s"] = float(np.mean([r.rotation_time_s for r in full if r.feasible]))
    benchmark.extra_info["max_gap"] = float(np.max([r.gap for r in full if r.feasible]))
    benchmark.extra_info["labels_mean"] = float(np.mean(np.asarray(b.labels)))
    assert ok.any()
