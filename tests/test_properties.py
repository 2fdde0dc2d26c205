"""Property tests: the Rust kernels equal the pure-Python reference (and the numpy version) on
random tables, swarms and services; and the model's monotonicity and Adaptive >= Fixed."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sdaas_fast as sf
from sdaas_fast import FormationTable, Swarm, reference
from sdaas_fast.reference import vectorized

REL = 1e-9
MODES = ["fixed", "adaptive"]
OBJECTIVES = ["energy", "reserve"]
SCALINGS = ["paper", "quadratic"]

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def tables(draw: st.DrawFn) -> FormationTable:
    nf = draw(st.integers(1, 6))
    nd = draw(st.integers(1, 4))
    n = draw(st.integers(1, 9))
    drag = draw(st.lists(st.floats(0, 400, **finite), min_size=nf * nd * n, max_size=nf * nd * n))
    drag_a = np.array(drag).reshape(nf, nd, n)
    v = draw(st.floats(1, 30, **finite))
    # upwash must keep drag x v + upwash >= 0 for every drone (the table rejects otherwise)
    floor = (drag_a * v).min(axis=1)  # (nf, n)
    frac = np.array(draw(st.lists(st.floats(-1, 1, **finite), min_size=nf * n, max_size=nf * n))).reshape(nf, n)
    upwash = np.where(frac < 0, frac * floor, frac * 500.0)
    return FormationTable(
        formations=tuple(f"f{i}" for i in range(nf)),
        directions=tuple(f"d{i}" for i in range(nd)),
        drag_n=drag_a,
        upwash_w=upwash,
        reference_wind_speed_mps=draw(st.sampled_from([9.35, 4.0, 12.0, draw(st.floats(0.5, 13.7, **finite))])),
        drone_speed_mps=v,
    )


@st.composite
def swarms(draw: st.DrawFn, n: int) -> Swarm:
    level = draw(st.lists(st.floats(0.05, 1.0, **finite), min_size=n, max_size=n))
    reserve = [draw(st.floats(0.0, 0.95, **finite)) * b for b in level]
    return Swarm(
        n_drones=n,
        speed_mps=draw(st.floats(2, 30, **finite)),
        battery_mah=draw(st.floats(500, 10000, **finite)),
        voltage_v=draw(st.floats(3.7, 50, **finite)),
        drone_mass_kg=draw(st.floats(0.2, 10, **finite)),
        base_power_w=draw(st.floats(0, 1000, **finite)),
        payload_kg=draw(st.lists(st.floats(0, 3, **finite), min_size=n, max_size=n)),
        battery_level=level,
        reserve=reserve,
    )


@st.composite
def services(draw: st.DrawFn, n_dirs: int, max_size: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = draw(st.integers(0, max_size))
    length = draw(st.lists(st.one_of(st.just(0.0), st.floats(0, 20_000, **finite)), min_size=k, max_size=k))
    # speeds cover every Beaufort class, the exact class bounds and the unsafe range
    edges = [0.5, 1.6, 3.4, 5.5, 8.0, 10.8, 13.8]
    speed = draw(st.lists(st.one_of(st.floats(0, 16, **finite), st.sampled_from(edges)), min_size=k, max_size=k))
    dirs = draw(st.lists(st.integers(0, n_dirs - 1), min_size=k, max_size=k))
    return np.array(length, dtype=float), np.array(speed, dtype=float), np.array(dirs, dtype=np.int64)


def assert_same(a: sf.SelectionResult, b: sf.SelectionResult) -> None:
    np.testing.assert_array_equal(a.selected, b.selected)
    np.testing.assert_array_equal(a.formation, b.formation)
    np.testing.assert_array_equal(a.reason, b.reason)
    for name in ("energy_j", "worst_fraction", "min_reserve_j"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=REL, atol=1e-9, err_msg=name)
    if a.drone_energy_j is not None or b.drone_energy_j is not None:
        assert a.drone_energy_j is not None and b.drone_energy_j is not None
        np.testing.assert_allclose(a.drone_energy_j, b.drone_energy_j, rtol=REL, atol=1e-9)
    assert a.fixed_formation == b.fixed_formation
    assert a.fixed_wind_dir == b.fixed_wind_dir
    if a.fixed_wind_speed is not None:
        assert b.fixed_wind_speed is not None
        np.testing.assert_allclose(a.fixed_wind_speed, b.fixed_wind_speed, rtol=REL)


@st.composite
def cases(draw: st.DrawFn, max_size: int = 60) -> dict:
    table = draw(st.one_of(st.just(FormationTable.paper()), tables()))
    swarm = draw(st.one_of(st.just(Swarm(n_drones=table.n_drones)), swarms(table.n_drones)))
    length, speed, dirs = draw(services(len(table.directions), max_size))
    return dict(
        length=length,
        speed=speed,
        dirs=dirs,
        table=table,
        swarm=swarm,
        mode=draw(st.sampled_from(MODES)),
        objective=draw(st.sampled_from(OBJECTIVES)),
        wind_scaling=draw(st.sampled_from(SCALINGS)),
    )


def run(impl, c: dict, **kw):  # type: ignore[no-untyped-def]
    return impl(
        c["length"], c["speed"], c["dirs"], mode=c["mode"], objective=c["objective"], swarm=c["swarm"],
        table=c["table"], wind_scaling=c["wind_scaling"], return_drone_energy=True, **kw,
    )


@given(cases())
def test_rust_equals_reference_below_threshold(c: dict) -> None:
    assert_same(run(sf.select, c, parallel_threshold=10**9), run(reference.select, c))


@given(cases())
def test_rust_equals_reference_above_threshold(c: dict) -> None:
    # threshold 0: every call takes the parallel (rayon) path, with the GIL released
    assert_same(run(sf.select, c, parallel_threshold=0), run(reference.select, c))


@given(cases())
def test_vectorized_equals_reference(c: dict) -> None:
    assert_same(run(vectorized.select, c), run(reference.select, c))


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("wind_scaling", SCALINGS)
def test_large_parallel_run_equals_reference(mode: str, objective: str, wind_scaling: str) -> None:
    """Above the default threshold, with many rayon chunks, payloads and partial batteries."""
    rng = np.random.default_rng(7)
    n = 70_000
    length = rng.uniform(0, 3000, n)
    speed = rng.uniform(0, 14.5, n)
    dirs = rng.integers(0, 3, n)
    swarm = Swarm(payload_kg=[0.2, 0.5, 0.0, 0.3, 0.1], battery_level=[1.0, 0.8, 0.6, 0.9, 0.7], reserve=0.05)
    c = dict(length=length, speed=speed, dirs=dirs, table=FormationTable.paper(), swarm=swarm,
             mode=mode, objective=objective, wind_scaling=wind_scaling)
    rust = run(sf.select, c)
    assert len(rust) >= sf.DEFAULT_PARALLEL_THRESHOLD
    assert_same(rust, run(reference.select, c))


@given(cases(max_size=200), st.sampled_from([1, 2, 3]))
def test_thread_count_does_not_change_results(c: dict, threads: int) -> None:
    one = run(sf.select, c, parallel_threshold=0, threads=1)
    many = run(sf.select, c, parallel_threshold=0, threads=threads)
    np.testing.assert_array_equal(one.energy_j, many.energy_j)  # bit for bit
    np.testing.assert_array_equal(one.formation, many.formation)
    np.testing.assert_array_equal(one.selected, many.selected)


@given(cases(), st.floats(1.0001, 3.0, **finite))
def test_energy_grows_with_length(c: dict, factor: float) -> None:
    """Same formation, longer service: every drone and the swarm spend more (or equal, at L=0)."""
    a = run(sf.select, c)
    c2 = dict(c, length=c["length"] * factor)
    b = run(sf.select, c2)
    safe = c["speed"] < sf.UNSAFE_WIND_MPS
    same = safe & (a.formation == b.formation)
    assert np.all(b.energy_j[same] >= a.energy_j[same])
    # strictly more where floating point can show it: not for subnormal energies (a base power
    # of 5e-324 W gives 2.5e-323 J, which a factor of 1.06 leaves unchanged after rounding)
    strictly = same & (c["length"] > 0) & (a.energy_j >= np.finfo(np.float64).tiny)
    assert np.all(b.energy_j[strictly] > a.energy_j[strictly])


@given(cases())
def test_energy_grows_with_wind_speed(c: dict) -> None:
    """In a fixed formation, a stronger wind never costs less (both scalings)."""
    table, swarm, scaling = c["table"], c["swarm"], c["wind_scaling"]
    speeds = np.linspace(0, 13.79, 200)
    for f in range(len(table.formations)):
        for d in range(len(table.directions)):
            p = np.array([table.drone_power(f, d, w, scaling=scaling) for w in speeds])  # (200, n)
            assert np.all(np.diff(p, axis=0) >= 0)
    # and through the kernel: Adaptive picks per service, so compare the optimum, which is monotone too
    length = np.full(len(speeds), 500.0)
    dirs = np.zeros(len(speeds), dtype=np.int64)
    r = sf.select(length, speeds, dirs, swarm=swarm, table=table, wind_scaling=scaling, objective="energy")
    assert np.all(np.diff(r.energy_j) >= -1e-9 * r.energy_j[1:])


@given(cases())
def test_adaptive_never_worse_than_fixed(c: dict) -> None:
    kw = dict(swarm=c["swarm"], table=c["table"], wind_scaling=c["wind_scaling"], objective=c["objective"])
    a = sf.select(c["length"], c["speed"], c["dirs"], mode="adaptive", **kw)
    f = sf.select(c["length"], c["speed"], c["dirs"], mode="fixed", **kw)
    safe = c["speed"] < sf.UNSAFE_WIND_MPS
    if c["objective"] == "energy":
        assert np.all(a.energy_j[safe] <= f.energy_j[safe])
    else:
        assert np.all(a.min_reserve_j[safe] >= f.min_reserve_j[safe])
        # the reserve-optimal formation is infeasible only when every formation is
        assert np.all(a.selected[safe] | ~f.selected[safe])
