"""Who flies where (issue 14): ``assignment="best"`` in selection.

The Rust kernel equals the pure-Python reference (a literal enumeration of every permutation for
swarms of up to 6, augmenting paths above) exactly, on random tables, heterogeneous swarms,
winds, both objectives and both modes; ``best`` keeps every service ``fixed`` keeps with a reserve
never lower; ``fixed`` is unchanged."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sdaas_fast as sf
from sdaas_fast import FormationTable, InputError, Swarm, reference

from test_properties import MODES, OBJECTIVES, SCALINGS, services, swarms, tables

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def hetero_swarms(draw: st.DrawFn, n: int) -> Swarm:
    """Mixed battery levels and payloads on the paper's drone, or a fully random swarm."""
    if draw(st.booleans()):
        return draw(swarms(n))
    level = draw(st.lists(st.sampled_from([0.5, 0.6, 0.75, 0.8, 0.9, 1.0]), min_size=n, max_size=n))
    payload = draw(st.lists(st.sampled_from([0.0, 0.0, 0.2, 0.5, 1.0]), min_size=n, max_size=n))
    reserve = [draw(st.sampled_from([0.0, 0.0, 0.1, 0.2])) * b for b in level]
    return Swarm(n_drones=n, battery_level=level, payload_kg=payload, reserve=reserve)


@st.composite
def cases(draw: st.DrawFn, max_drones: int = 9) -> dict:
    table = draw(st.one_of(st.just(FormationTable.paper()), tables()))
    if table.n_drones > max_drones:
        table = FormationTable.paper()
    swarm = draw(hetero_swarms(table.n_drones))
    length, speed, dirs = draw(services(len(table.directions), 40))
    # long services, where the battery binds
    length = length * draw(st.sampled_from([1.0, 2.0, 4.0]))
    return dict(length=length, speed=speed, dirs=dirs, table=table, swarm=swarm,
                mode=draw(st.sampled_from(MODES)), objective=draw(st.sampled_from(OBJECTIVES)),
                scaling=draw(st.sampled_from(SCALINGS)))


def run(impl, c: dict, assignment: str, **kw) -> sf.SelectionResult:
    return impl(c["length"], c["speed"], c["dirs"], mode=c["mode"], objective=c["objective"], swarm=c["swarm"],
                table=c["table"], wind_scaling=c["scaling"], return_drone_energy=True, assignment=assignment, **kw)


def assert_identical(a: sf.SelectionResult, b: sf.SelectionResult) -> None:
    for name in ("selected", "formation", "reason", "energy_j", "min_reserve_j", "drone_energy_j", "assignment"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_allclose(a.worst_fraction, b.worst_fraction, rtol=1e-12, err_msg="worst_fraction")
    assert a.fixed_formation == b.fixed_formation


@settings(max_examples=150, deadline=None)
@given(cases())
def test_best_equals_reference(c: dict) -> None:
    fast = run(sf.select, c, "best", parallel_threshold=0 if len(c["length"]) % 2 else 1 << 30)
    ref = run(reference.select, c, "best")
    assert_identical(fast, ref)
    assert fast.assignment is not None and fast.assignment.dtype == np.int8
    assert fast.assignment.shape == (len(c["length"]), c["table"].n_drones)


@settings(max_examples=100, deadline=None)
@given(cases())
def test_best_never_worse(c: dict) -> None:
    fixed = run(sf.select, c, "fixed")
    best = run(sf.select, c, "best")
    assert fixed.assignment is None and fixed.assignment_rule == "fixed"
    assert not np.any(fixed.selected & ~best.selected), "best keeps every service fixed keeps"
    safe = fixed.formation >= 0
    assert np.all(best.min_reserve_j[safe] >= fixed.min_reserve_j[safe])
    np.testing.assert_array_equal(best.formation >= 0, safe)
    assert best.assignment is not None
    assert np.all(best.assignment[~safe] == -1)
    n = c["table"].n_drones
    np.testing.assert_array_equal(np.sort(best.assignment[safe], axis=1), np.tile(np.arange(n), (int(safe.sum()), 1)))
    if c["objective"] == "energy" or c["mode"] == "fixed":
        # the swarm energy does not depend on who flies where: the formation is the same
        np.testing.assert_array_equal(best.formation, fixed.formation)
        np.testing.assert_array_equal(best.energy_j, fixed.energy_j)


@settings(max_examples=40, deadline=None)
@given(cases())
def test_fixed_is_unchanged(c: dict) -> None:
    # the default is the paper's identity, through the same kernel as before
    kw = dict(mode=c["mode"], objective=c["objective"], swarm=c["swarm"], table=c["table"],
              wind_scaling=c["scaling"], return_drone_energy=True)
    a = sf.select(c["length"], c["speed"], c["dirs"], **kw)
    b = sf.select(c["length"], c["speed"], c["dirs"], assignment="fixed", **kw)
    assert_identical(a, b)
    ref = reference.select(c["length"], c["speed"], c["dirs"], **kw)
    np.testing.assert_array_equal(a.min_reserve_j, ref.min_reserve_j)


def test_kernel_is_the_literal_enumeration() -> None:
    """Rust's assignment is the first optimal permutation in lexicographic order, computed here by
    hand from the table: R[i][p] = available_i - t (P_fr_i + s P_a[f][d][p])."""
    swarm = Swarm(battery_level=[0.55, 1, 0.8, 0.9, 1], payload_kg=[0.5, 0, 0.2, 0, 0.5], reserve=[0, 0, 0.1, 0, 0])
    table = FormationTable.paper()
    length = np.array([9000.0, 12000.0, 15000.0, 4000.0])
    speed = np.array([9.0, 5.0, 9.0, 12.0])
    dirs = np.array([0, 1, 0, 2])
    model = sf.EnergyModel(swarm=swarm)
    avail = model.available_j.tolist()
    base = model.base_power_w.tolist()
    for objective in OBJECTIVES:
        r = sf.select(length, speed, dirs, mode="adaptive", objective=objective, swarm=swarm, assignment="best")
        assert r.assignment is not None
        for k in range(len(length)):
            f, d = int(r.formation[k]), int(dirs[k])
            t, s = length[k] / swarm.speed_mps, model.wind_factor(float(speed[k]))
            aero = [float(table.drag_n[f, d, p]) * table.drone_speed_mps + float(table.upwash_w[f, p]) for p in range(5)]
            rr = [[avail[i] - t * (base[i] + s * aero[p]) for p in range(5)] for i in range(5)]
            best, best_v = None, -np.inf
            for sigma in itertools.permutations(range(5)):
                v = min(rr[i][p] for i, p in enumerate(sigma))
                if best is None or v > best_v:
                    best, best_v = sigma, v
            assert tuple(r.assignment[k].tolist()) == best
            assert r.min_reserve_j[k] == best_v


def test_weak_leader_moves_back_in_vee() -> None:
    """A half-charged drone 0 would lead into a front wind in Vee; best moves it back."""
    swarm = Swarm(battery_level=[0.5, 1, 1, 1, 1])
    length = np.linspace(100, 20000, 200)
    speed = np.full(200, 6.0)
    dirs = np.zeros(200, np.int64)
    fixed = sf.select(length, speed, dirs, mode="adaptive", swarm=swarm)
    best = sf.select(length, speed, dirs, mode="adaptive", swarm=swarm, assignment="best")
    assert best.n_selected > fixed.n_selected
    assert best.assignment is not None
    vee = best.formation == FormationTable.paper().formations.index("vee")
    assert np.all(best.assignment[vee, 0] != 0)


def test_alike_drones_keep_the_identity() -> None:
    r = sf.select(np.full(10, 8000.0), np.linspace(0, 13, 10), np.arange(10) % 3, assignment="best",
                  objective="reserve")
    assert r.assignment is not None
    np.testing.assert_array_equal(r.assignment, np.tile(np.arange(5, dtype=np.int8), (10, 1)))


@pytest.mark.parametrize("bad", ["Best", "", "identity", None, 3])
def test_bad_assignment(bad: object) -> None:
    with pytest.raises((InputError, TypeError)) as e:
        sf.select([1000.0], [5.0], [0], assignment=bad)  # type: ignore[arg-type]
    if isinstance(e.value, InputError):
        assert e.value.arg == "assignment"
    with pytest.raises(InputError) as e2:
        sf.EnergyModel().select(np.ones(1), np.ones(1), np.zeros(1, np.int64), "adaptive", "energy",
                                assignment="x")  # type: ignore[arg-type]
    assert e2.value.arg == "assignment"


def test_large_swarm_matches_reference() -> None:
    """Swarms above 6 use the reference's augmenting-path matching; 12 drones, random table."""
    rng = np.random.default_rng(3)
    n, nf, nd = 12, 3, 2
    table = FormationTable(formations=("a", "b", "c"), directions=("x", "y"),
                           drag_n=rng.uniform(0, 3, (nf, nd, n)), upwash_w=rng.uniform(0, 5, (nf, n)))
    swarm = Swarm(n_drones=n, battery_level=rng.uniform(0.5, 1, n), payload_kg=rng.choice([0, 0.3, 0.8], n))
    length = rng.uniform(1000, 30000, 30)
    speed = rng.uniform(0, 14, 30)
    dirs = rng.integers(0, nd, 30)
    for mode, objective in itertools.product(MODES, OBJECTIVES):
        kw = dict(mode=mode, objective=objective, swarm=swarm, table=table, assignment="best",
                  return_drone_energy=True)
        assert_identical(sf.select(length, speed, dirs, **kw), reference.select(length, speed, dirs, **kw))
