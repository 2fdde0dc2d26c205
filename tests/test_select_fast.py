"""Selection at memory speed (issue 13, item 5): ``select(..., out=previous)`` into the arrays of
an earlier result, ``outputs=`` (only the outputs asked for), and the aggregate-only path over S
wind scenarios (``sdaas_fast.selection.aggregate``). Each is held equal to the reference: the
default ``select`` bit for bit (itself held to the pure-Python reference in test_properties), and
the aggregate to aggregating the numpy/literal per-service results (``reference.aggregate``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import sdaas_fast as sf
from sdaas_fast import InputError, reference
from sdaas_fast.selection import OUTPUTS, PartialSelection, SelectionAggregate, aggregate, ordered_energy_sum
from test_properties import swarms, tables

MODES = ["fixed", "adaptive"]
OBJECTIVES = ["energy", "reserve"]
ARRAYS = (*OUTPUTS, "drone_energy_j")


def services(n: int, seed: int = 0, n_dirs: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.lognormal(np.log(300.0), 1.0, n), rng.uniform(0, 15, n), rng.integers(0, n_dirs, n)


def winds(s: int, n: int, seed: int = 0, n_dirs: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0, 15, (s, n)), rng.integers(0, n_dirs, (s, n))


def same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """Equal bit for bit (NaN where NaN)."""
    assert a is not None and b is not None
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


# --- out= and outputs= -------------------------------------------------------------------------

@pytest.mark.parametrize("threshold", [0, 10**9])
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("mode", MODES)
def test_out_equals_default_bit_for_bit_and_shares_buffers(mode: str, objective: str, threshold: int) -> None:
    L, W, D = services(5000, 1)
    prev = sf.select(*services(5000, 2), return_drone_energy=True)
    arrays = {k: getattr(prev, k) for k in ARRAYS}
    want = sf.select(L, W, D, mode=mode, objective=objective, return_drone_energy=True)
    got = sf.select(L, W, D, mode=mode, objective=objective, return_drone_energy=True, out=prev,  # type: ignore[arg-type]
                    parallel_threshold=threshold)
    for k in ARRAYS:
        assert same(getattr(got, k), getattr(want, k)), k
        assert getattr(got, k) is arrays[k]  # the previous result's arrays, overwritten
        assert same(getattr(prev, k), getattr(want, k))
    assert (got.fixed_formation, got.fixed_wind_dir) == (want.fixed_formation, want.fixed_wind_dir)
    assert got.mode == mode and got.objective == objective


@pytest.mark.parametrize("mode", MODES)
def test_outputs_computes_only_those_asked_for(mode: str) -> None:
    L, W, D = services(3000, 3)
    want = sf.select(L, W, D, mode=mode)
    part = sf.select(L, W, D, mode=mode, outputs=["energy_j", "formation"])
    assert isinstance(part, PartialSelection) and len(part) == 3000
    assert part.outputs == ("formation", "energy_j")
    assert same(part.formation, want.formation) and same(part.energy_j, want.energy_j)
    assert part.selected is None and part.reason is None and part.worst_fraction is None
    assert part.fixed_formation == want.fixed_formation
    # into the partial result's own arrays: nothing else is written
    L2, W2, D2 = services(3000, 4)
    e = part.energy_j
    again = sf.select(L2, W2, D2, mode=mode, outputs=("formation", "energy_j"), out=part)
    assert again.energy_j is e and same(again.energy_j, sf.select(L2, W2, D2, mode=mode).energy_j)
    # a buffer not asked for is left as it was
    prev = sf.select(L2, W2, D2, mode=mode)
    before = prev.worst_fraction.copy()
    sf.select(L, W, D, mode=mode, outputs=("selected",), out=prev)
    assert same(prev.selected, want.selected) and same(prev.worst_fraction, before)
    empty = sf.select(L, W, D, mode=mode, outputs=())
    assert empty.outputs == () and empty.fixed_formation == want.fixed_formation


def test_out_errors_name_out() -> None:
    L, W, D = services(100)
    r = sf.select(L, W, D)

    def with_(**kw: object) -> sf.SelectionResult:
        return sf.SelectionResult(**{**{k: getattr(r, k) for k in (*OUTPUTS, "mode", "objective", "wind_scaling",
                                                                      "formations", "directions")}, **kw})  # type: ignore[arg-type]

    ro = r.energy_j.copy()
    ro.setflags(write=False)
    bad = {
        "length": sf.select(*services(99)),
        "read-only": with_(energy_j=ro),
        "dtype": with_(energy_j=r.energy_j.astype(np.float32)),
        "strided": with_(energy_j=np.zeros(200)[::2]),
        "2-D": with_(energy_j=np.zeros((100, 1))),
        "no drone energies": r,
        "missing output": sf.select(L, W, D, outputs=("energy_j",)),
    }
    for why, out in bad.items():
        with pytest.raises(InputError) as e:
            sf.select(L, W, D, out=out, return_drone_energy=why == "no drone energies")
        assert e.value.arg == "out", why
    # an out array that is also an input
    r2 = sf.select(L, W, D)
    with pytest.raises(InputError) as e:
        sf.select(L, r2.energy_j, D, out=r2)
    assert e.value.arg == "out"
    with pytest.raises(TypeError):
        sf.select(L, W, D, out={"energy_j": r.energy_j})  # type: ignore[call-overload]
    for outputs in ("energy_j", ["energy"], [1]):
        with pytest.raises(InputError) as e:
            sf.select(L, W, D, outputs=outputs)  # type: ignore[call-overload]
        assert e.value.arg == "outputs"


def test_out_and_outputs_with_the_best_assignment() -> None:
    """``assignment="best"`` into an earlier result's arrays and with ``outputs=``: bit for bit
    the default call, for alike drones (the fixed kernel writes the identity rows) and a
    heterogeneous swarm (the assignment kernel), sequential and parallel; and the errors."""
    hetero = sf.Swarm(battery_level=[0.5, 1.0, 0.8, 0.65, 0.9], payload_kg=[0.0, 0.5, 0.2, 0.0, 0.5])
    L, W, D = services(20_000, 5)
    for swarm in (sf.Swarm(), hetero):
        for mode in MODES:
            for threshold in (0, 10**9):
                kw = dict(mode=mode, swarm=swarm, assignment="best", parallel_threshold=threshold)
                want = sf.select(L, W, D, **kw)  # type: ignore[arg-type]
                assert want.assignment is not None and (want.assignment[want.formation >= 0] >= 0).all()
                prev = sf.select(*services(20_000, 6), **kw)  # type: ignore[arg-type]
                rows = prev.assignment
                got = sf.select(L, W, D, out=prev, **kw)  # type: ignore[arg-type]
                assert got.assignment is rows and same(got.assignment, want.assignment)
                for k in OUTPUTS:
                    assert same(getattr(got, k), getattr(want, k)), k
                part = sf.select(L, W, D, outputs=("energy_j",), **kw)  # type: ignore[arg-type]
                assert isinstance(part, PartialSelection) and part.assignment_rule == "best"
                assert same(part.assignment, want.assignment) and same(part.energy_j, want.energy_j)
                assert part.selected is None
    # heterogeneous drones move: some row is not the identity
    r = sf.select(L, W, D, swarm=hetero, assignment="best")
    assert r.assignment is not None and (r.assignment[r.formation >= 0] != np.arange(5)).any()
    # an earlier "fixed" result has no assignment rows to reuse
    fixed = sf.select(L, W, D, swarm=hetero)
    with pytest.raises(InputError) as e:
        sf.select(L, W, D, swarm=hetero, assignment="best", out=fixed)
    assert e.value.arg == "out" and "assignment" in str(e.value)
    # the core: rows with the fixed rule, or of the wrong shape, name out
    m = sf.EnergyModel(swarm=hetero)
    for rule, shape in (("fixed", (20_000, 5)), ("best", (20_000, 4)), ("best", (19_999, 5))):
        with pytest.raises(InputError) as e:
            m.select_into(L, W, D, "adaptive", "energy", {"assignment": np.zeros(shape, np.int8)}, assignment=rule)
        assert e.value.arg == "out", (rule, shape)


def test_out_keeps_the_race_guarantee_on_bad_input() -> None:
    L, W, D = services(1000)
    prev = sf.select(L, W, D)
    W = W.copy()
    W[37] = np.nan
    with pytest.raises(InputError) as e:
        sf.select(L, W, D, out=prev)
    assert (e.value.arg, e.value.index) == ("wind_speed", 37)


# --- the aggregate -----------------------------------------------------------------------------

@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("mode", MODES)
def test_aggregate_equals_aggregating_the_reference(mode: str, objective: str, threads: int) -> None:
    n, s = 40_000, 6  # more than two chunks per scenario; a group of 4 scenarios and one of 2
    L = services(n, 5)[0]
    W, D = winds(s, n, 6)
    a = aggregate(L, (W, D), mode=mode, objective=objective, threads=threads, parallel_threshold=0, extremes=True)
    ref = reference.aggregate(L, W, D, mode=mode, objective=objective)
    # without the extremes (the default): the same counts and totals, no extremes
    b = aggregate(L, (W, D), mode=mode, objective=objective, threads=threads, parallel_threshold=0)
    assert b.worst_fraction_max is None and b.min_reserve_min_j is None
    assert same(b.selected_energy_j, a.selected_energy_j) and same(b.reason_count, a.reason_count)
    assert isinstance(a, SelectionAggregate) and len(a) == s
    for k in ("reason_count", "formation_count", "selected_formation_count", "selected_energy_j",
              "worst_fraction_max", "min_reserve_min_j",
              "fixed_formation", "fixed_wind_speed", "fixed_wind_dir", "fixed_length_m"):
        x, y = getattr(a, k), getattr(ref, k)
        assert (x is None) == (y is None) == (mode == "adaptive" and k.startswith("fixed")), k
        if k == "worst_fraction_max":  # the reference divides where the core multiplies by 1/available
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=0)
        elif x is not None:
            assert same(x, y), k
    # and against the Rust per-service results (bit for bit), including numpy's own (pairwise) sum
    for i in range(s):
        r = sf.select(L, W[i], D[i], mode=mode, objective=objective)
        assert a.selected_energy_j[i] == ordered_energy_sum(r.energy_j, r.selected)
        assert a.selected_energy_j[i] == pytest.approx(r.total_energy_j(), rel=1e-12)
        assert a.n_selected[i] == r.n_selected
        assert a.worst_fraction_max[i] == r.worst_fraction[r.selected].max()
        assert a.min_reserve_min_j[i] == r.min_reserve_j[r.selected].min()


def test_aggregate_of_service_winds_on_a_skyway() -> None:
    sky = sf.datasets.resolve("copenhagen-2732")
    ws = [sky.paper_wind(seed=k).wind for k in range(3)]
    a = aggregate(sky, [w for w in ws if w is not None], mode="fixed")
    for i, w in enumerate(ws):
        r = sf.select(sky.with_wind(w), mode="fixed")  # type: ignore[arg-type]
        assert a.reason_count[i].tolist() == np.bincount(r.reason, minlength=3).tolist()
        assert a.fixed_formation is not None and a.fixed_formation[i] == r.fixed_formation
        assert a.selected_energy_j[i] == ordered_energy_sum(r.energy_j, r.selected)


def test_aggregate_does_not_depend_on_threads_or_threshold() -> None:
    L = services(100_000, 7)[0]
    W, D = winds(3, 100_000, 8)
    runs = [aggregate(L, (W, D), threads=t, parallel_threshold=p) for t in (1, 2) for p in (0, 10**12)]
    for r in runs[1:]:
        assert same(r.selected_energy_j, runs[0].selected_energy_j)
        assert same(r.formation_count, runs[0].formation_count)


def test_aggregate_errors() -> None:
    L = services(500)[0]
    W, D = winds(3, 500)
    W[2, 17] = np.nan
    for mode in MODES:
        with pytest.raises(InputError) as e:
            aggregate(L, (W, D), mode=mode)  # type: ignore[arg-type]
        assert (e.value.arg, e.value.index) == ("wind_speed", 2 * 500 + 17)
    W[2, 17] = 1.0
    D[1, 3] = 7
    with pytest.raises(InputError) as e:
        aggregate(L, (W, D))
    assert (e.value.arg, e.value.index) == ("wind_dir", 500 + 3)
    L2 = L.copy()
    L2[4] = -1.0
    with pytest.raises(InputError) as e:
        aggregate(L2, (W, np.zeros_like(D)))
    assert (e.value.arg, e.value.index) == ("length_m", 4)
    with pytest.raises(InputError) as e:
        aggregate(L, (W[:, :-1], D[:, :-1]))
    assert e.value.arg == "wind_speed"
    with pytest.raises(InputError) as e:
        aggregate(L, (W, D[:2]))
    assert e.value.arg == "wind_dir"
    with pytest.raises(TypeError):
        aggregate(L, W)
    empty = aggregate(L, (W[:0], D[:0]))
    assert len(empty) == 0 and empty.reason_count.shape == (0, 3)
    none = aggregate(L[:0], (W[:, :0], D[:, :0]), mode="fixed")
    assert none.reason_count.tolist() == [[0, 0, 0]] * 3 and none.fixed_formation is not None
    assert none.fixed_formation.tolist() == [-1] * 3


# --- properties: random tables, swarms and services --------------------------------------------

@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_property_out_and_outputs_equal_default(data: st.DataObject) -> None:
    table = data.draw(tables())
    swarm = data.draw(swarms(table.n_drones))
    n = data.draw(st.integers(0, 300))
    mode = data.draw(st.sampled_from(MODES))
    objective = data.draw(st.sampled_from(OBJECTIVES))
    asked = tuple(data.draw(st.lists(st.sampled_from(OUTPUTS), unique=True)))
    assignment = data.draw(st.sampled_from(["fixed", "best"]))
    event(f"assignment={assignment}")
    L, W, D = services(n, data.draw(st.integers(0, 2**32 - 1)), len(table.directions))
    kw = dict(mode=mode, objective=objective, swarm=swarm, table=table, assignment=assignment)
    want = sf.select(L, W, D, return_drone_energy=True, **kw)  # type: ignore[arg-type]
    ref = reference.select(L, W, D, return_drone_energy=True, **kw)  # type: ignore[arg-type]
    prev = sf.select(*services(n, 1, len(table.directions)), return_drone_energy=True, **kw)  # type: ignore[arg-type]
    got = sf.select(L, W, D, return_drone_energy=True, out=prev, **kw)  # type: ignore[arg-type]
    part = sf.select(L, W, D, outputs=asked, **kw)  # type: ignore[arg-type]
    rows = ("assignment",) if assignment == "best" else ()
    for k in ARRAYS + rows:
        assert same(getattr(got, k), getattr(want, k)), k
    assert got.assignment_rule == part.assignment_rule == assignment
    for k in OUTPUTS:
        assert (getattr(part, k) is None) == (k not in asked)
        if k in asked:
            assert same(getattr(part, k), getattr(want, k)), k
    # with "best" the assignment rows are always written; with "fixed" there are none
    assert (part.assignment is None) == (assignment == "fixed")
    if rows:
        assert same(part.assignment, want.assignment) and got.assignment is prev.assignment
    # the default is the reference (test_properties holds it in full; here the discrete outputs)
    assert same(want.formation, ref.formation) and same(want.selected, ref.selected)
    if rows:
        assert same(want.assignment, ref.assignment)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_property_aggregate_equals_reference(data: st.DataObject) -> None:
    table = data.draw(tables())
    swarm = data.draw(swarms(table.n_drones))
    n = data.draw(st.integers(0, 200))
    s = data.draw(st.integers(0, 9))  # groups of 4 scenarios side by side in the core, and a rest
    mode = data.draw(st.sampled_from(MODES))
    objective = data.draw(st.sampled_from(OBJECTIVES))
    scaling = data.draw(st.sampled_from(["paper", "quadratic"]))
    seed = data.draw(st.integers(0, 2**32 - 1))
    L = services(n, seed)[0]
    W, D = winds(s, n, seed + 1, len(table.directions))
    kw = dict(mode=mode, objective=objective, swarm=swarm, table=table, wind_scaling=scaling)
    a = aggregate(L, (W, D), parallel_threshold=data.draw(st.sampled_from([0, 10**9])), extremes=True, **kw)  # type: ignore[arg-type]
    impl = data.draw(st.sampled_from(["vectorized", "literal"]))
    ref = reference.aggregate(L, W, D, impl=impl, **kw)  # type: ignore[arg-type]
    for k in ("reason_count", "formation_count", "selected_formation_count", "fixed_formation", "fixed_wind_dir"):
        x, y = getattr(a, k), getattr(ref, k)
        assert (x is None) == (y is None)
        if x is not None:
            assert x.tolist() == y.tolist(), k
    np.testing.assert_allclose(a.worst_fraction_max, ref.worst_fraction_max, rtol=1e-9)
    np.testing.assert_allclose(a.min_reserve_min_j, ref.min_reserve_min_j, rtol=1e-9, atol=1e-6)
    # the literal reference's energies agree with the core's to rounding (test_properties); the
    # numpy version's are bit for bit the same arithmetic
    if impl == "vectorized":
        assert same(a.selected_energy_j, ref.selected_energy_j)
    else:
        np.testing.assert_allclose(a.selected_energy_j, ref.selected_energy_j, rtol=1e-9)


@settings(max_examples=100, deadline=None)
@given(data=st.data())
def test_property_aggregate_on_edge_inputs_equals_per_scenario_select(data: st.DataObject) -> None:
    """The aggregate's fast path (per service a word of class facts, scenarios in groups of 4)
    on edge inputs: lengths from 0 through subnormal to huge (outside the class proofs, where
    the full computation decides) and winds on every Beaufort bound, for up to 9 scenarios that
    shuffle the same services' winds. Every count, Fixed's choice and the energy total (its
    documented order, bit for bit) equal those of one ``select`` per scenario."""
    table = data.draw(st.one_of(st.just(sf.FormationTable.paper()), tables()))
    swarm = data.draw(swarms(table.n_drones))
    L, W0, D0 = data.draw(edge_services(len(table.directions)))
    s = data.draw(st.integers(1, 9))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    perm = [rng.permutation(len(L)) for _ in range(s)]
    W, D = np.stack([W0[p] for p in perm]).reshape(s, len(L)), np.stack([D0[p] for p in perm]).reshape(s, len(L))
    kw = dict(mode=data.draw(st.sampled_from(MODES)), objective=data.draw(st.sampled_from(OBJECTIVES)),
              swarm=swarm, table=table, wind_scaling="paper")
    try:
        rs = [sf.select(L, W[i], D[i], **kw) for i in range(s)]  # type: ignore[arg-type]
    except (InputError, FloatingPointError, OverflowError):
        event("refused")
        return
    a = aggregate(L, (W, D), parallel_threshold=data.draw(st.sampled_from([0, 10**9])), extremes=True, **kw)  # type: ignore[arg-type]
    for i, r in enumerate(rs):
        assert a.n_selected[i] == r.n_selected
        assert a.reason_count[i].tolist() == np.bincount(r.reason, minlength=3).tolist()
        f = r.formation[r.formation >= 0]
        assert a.formation_count[i].tolist() == np.bincount(f, minlength=len(table.formations)).tolist()
        sel = np.bincount(r.formation[r.selected], minlength=len(table.formations))
        assert a.selected_formation_count[i].tolist() == sel.tolist()
        assert same(np.float64(a.selected_energy_j[i]), np.float64(ordered_energy_sum(r.energy_j, r.selected)))
        if r.n_selected:  # the extremes over the selected services: the same values (the sign of
            # a zero is the reduction's: numpy's max of [0.0, -0.0] is -0.0, the core's +0.0)
            assert a.worst_fraction_max[i] == r.worst_fraction[r.selected].max()  # type: ignore[index]
            assert a.min_reserve_min_j[i] == r.min_reserve_j[r.selected].min()  # type: ignore[index]
        else:
            assert np.isnan(a.worst_fraction_max[i]) and np.isnan(a.min_reserve_min_j[i])
        if kw["mode"] == "fixed":
            assert a.fixed_formation is not None and a.fixed_formation[i] == r.fixed_formation
            assert same(np.float64(a.fixed_wind_speed[i]), np.float64(r.fixed_wind_speed))  # type: ignore[index]


@st.composite
def edge_services(draw: st.DrawFn, n_dirs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Services with lengths from 0 (and -0.0) through subnormal and tiny to huge, and winds on
    and around every Beaufort bound."""
    k = draw(st.integers(0, 120))
    special = st.sampled_from([0.0, -0.0, 5e-324, 1e-310, 1e-300, 1e-9, 1e-3, 1e6, 1e12, 1e300])
    lengths = draw(st.lists(st.one_of(special, st.floats(0, 20_000, allow_nan=False)), min_size=k, max_size=k))
    bounds = [0.0, 0.5, 1.6, 3.4, 5.5, 8.0, 10.8, 13.8]
    near = st.sampled_from(bounds).map(lambda b: float(np.nextafter(b, -1.0)) if b > 0 else b)
    speeds = draw(st.lists(st.one_of(st.sampled_from(bounds), near, st.floats(0, 16, allow_nan=False)),
                           min_size=k, max_size=k))
    dirs = draw(st.lists(st.integers(0, n_dirs - 1), min_size=k, max_size=k))
    return np.array(lengths, dtype=float), np.array(speeds, dtype=float), np.array(dirs, dtype=np.int64)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_property_class_shortcuts_equal_the_full_loop_bit_for_bit(data: st.DataObject) -> None:
    """Under the paper's scaling the core looks up the per-class powers and the proven
    formation, feasibility and worst drones (``crate::classes``); with the per-drone energies
    asked for it runs the full per-drone loop instead. On heterogeneous swarms and edge inputs
    the two are equal bit for bit, and equal to the literal reference: bit for bit but for the
    worst fraction, which the reference divides (``E_i / available_i``) where the core multiplies
    by the stored reciprocal. (The numpy reference's base power, numpy's ``**``, may differ from
    Python's and Rust's ``pow`` by one unit in the last place, so it is not used here.)"""
    table = data.draw(st.one_of(st.just(sf.FormationTable.paper()), tables()))
    swarm = data.draw(swarms(table.n_drones))
    L, W, D = data.draw(edge_services(len(table.directions)))
    kw = dict(mode=data.draw(st.sampled_from(MODES)), objective=data.draw(st.sampled_from(OBJECTIVES)),
              swarm=swarm, table=table, wind_scaling="paper")
    try:
        ref = reference.select(L, W, D, return_drone_energy=True, **kw)  # type: ignore[arg-type]
    except (InputError, FloatingPointError, OverflowError):
        event("refused")
        return  # inputs the model refuses (huge lengths with extreme swarms): not this test's topic
    fast = sf.select(L, W, D, parallel_threshold=data.draw(st.sampled_from([0, 10**9])), **kw)  # type: ignore[arg-type]
    full = sf.select(L, W, D, return_drone_energy=True, **kw)  # type: ignore[arg-type]
    for k in OUTPUTS:
        assert same(getattr(fast, k), getattr(full, k)), k
        if k != "worst_fraction":
            assert same(getattr(full, k), getattr(ref, k)), k
    np.testing.assert_allclose(full.worst_fraction, ref.worst_fraction, rtol=1e-12, atol=0)
    assert same(full.drone_energy_j, ref.drone_energy_j)
