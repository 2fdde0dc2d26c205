"""Routing with rotation in flight (issue 14, ``assignment="best"``): the Rust search against the
literal brute force over every walk and every assignment on every hop
(:func:`sdaas_fast.reference.routing.brute_force`), never slower than the fixed assignment, the
reported assignments replayed, and a measured gain for a heterogeneous swarm on Copenhagen."""

from __future__ import annotations

import math
import pickle
import warnings

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast.energy.formation import FormationTable
from sdaas_fast.experiments.reproduce import ASSIGNMENT_SWARM
from sdaas_fast.reference.routing import brute_force, makespan
from sdaas_fast.routing import Planner, Stations
from sdaas_fast.wind import ServiceWind

REL = 1e-9
N_INSTANCES = 90


def three_drone_table(drones: tuple[int, ...] = (0, 2, 4)) -> FormationTable:
    """The paper's Table 3 restricted to three of its positions (a swarm the brute force can
    enumerate: 3! assignments per hop)."""
    t = FormationTable.paper()
    k = list(drones)
    return FormationTable(formations=t.formations, directions=t.directions, drag_n=t.drag_n[:, :, k],
                          upwash_w=t.upwash_w[:, k], reference_wind_speed_mps=t.reference_wind_speed_mps,
                          drone_speed_mps=t.drone_speed_mps)


def instance(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 5))
    roads = [(a, b) for a in range(n) for b in range(a + 1, n) if rng.random() < 0.55] or [(0, 1)]
    u = np.array([a for a, _ in roads])
    v = np.array([b for _, b in roads])
    length = rng.uniform(150.0, 1500.0, len(roads))
    pads = np.where(rng.random(n) < 0.45, rng.integers(1, 4, n), 0)
    power = np.where(pads > 0, rng.uniform(40.0, 250.0, n), np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sky = sf.Skyway.from_arrays(u, v, length, node_ids=np.arange(n), pads=pads, charge_power_w=power)
    ns = sky.n_services
    speed = rng.uniform(4.0, 14.2, ns)
    direction = rng.integers(0, 3, ns).astype(np.int8)
    head = np.where(direction == 0, speed, 0.0)
    cross = np.where(direction == 1, speed, np.where(direction == 2, -speed, 0.0))
    sky = sky.with_wind(ServiceWind(speed, direction, head, cross, "measured"))
    alike = seed % 3 == 0  # alike drones: the search merges states that differ by a relabelling
    level = rng.uniform(0.3, 1.0, 3)
    payload = np.full(3, 0.2) if alike else rng.choice([0.0, 0.2, 0.5], 3)
    reserve = np.full(3, 0.05) if alike else np.where(rng.random(3) < 0.5, 0.0, 0.1 * level)
    swarm = sf.Swarm(n_drones=3, battery_level=level, reserve=reserve, payload_kg=payload)
    return {"sky": sky, "swarm": swarm, "table": three_drone_table(),
            "mode": "fixed" if seed % 2 else "adaptive", "source": int(rng.integers(0, n)),
            "target": int(rng.integers(0, n))}


def replay(inst: dict, route: sf.Route, rotation_s: float = 0.0) -> None:
    """Flies the route again with the reference numbers: each hop's assignment is a permutation,
    each drone spends ``t (P_fr_i + s P_a[f, d, sigma(i)])``, stays above its reserve, and the
    batteries, node times, reassignments (``rotation_s`` each, when the assignment changes with
    no stop between) and totals are the route's."""
    sky, swarm, table = inst["sky"], inst["swarm"], inst["table"]
    planner = Planner(sky, swarm=swarm, table=table, mode=inst["mode"], assignment="best")
    model = sf.reference.selection._Model(swarm, table, "paper")
    svc = planner.services()
    cap = swarm.capacity_j
    reserve = np.asarray(swarm.reserve) * cap
    battery = list(np.asarray(swarm.battery_level) * cap)
    assert route.assignment is not None and route.assignment.shape == (len(route.nodes) - 1, 3)
    codes = sky.wind.codes_for(table)
    t = 0.0
    stops = {s.position: s for s in route.stops}
    last = None
    turns = 0
    for k in range(len(route.nodes)):
        if k in stops:
            last = None
            node = route.node_index[k]
            jobs = [(cap - b) / sky.charge_power_w[node] if b < cap else 0.0 for b in battery]
            assert math.isclose(stops[k].node_time_s, makespan(jobs, int(sky.pads[node])), rel_tol=1e-9, abs_tol=1e-9)
            t += stops[k].node_time_s
            battery = [cap] * 3
        if k + 1 < len(route.nodes):
            j = int(route.services[k])
            sigma = route.assignment[k].tolist()
            assert sorted(sigma) == [0, 1, 2], sigma
            if last is not None and sigma != last:
                turns += 1
                t += rotation_s
            assert bool(route.rotated[k]) == (last is not None and sigma != last), (k, sigma, last)
            last = sigma
            f = table.formations.index(route.formation[k])
            tt = sky.length_m[j] / model.v
            s = model.s(float(sky.wind.select_speed_mps[j]))
            d = int(codes[j])
            battery = [battery[i] - tt * (model.base[i] + s * model.aero[f][d][sigma[i]]) for i in range(3)]
            assert all(b >= r - 1e-6 for b, r in zip(battery, reserve, strict=True)), "a drone went below its reserve"
            np.testing.assert_allclose(route.battery_j[k], battery, rtol=1e-9, atol=1e-6)
            t += svc["travel_s"][j]
    assert math.isclose(t, route.total_time_s, rel_tol=1e-9, abs_tol=1e-9)
    assert route.rotation_time_s == turns * rotation_s
    rows = route.rows()
    assert math.isclose(rows[-1]["arrive_s"], route.total_time_s, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(sum(r["rotate_s"] for r in rows), route.rotation_time_s, rel_tol=1e-12, abs_tol=1e-12)


def test_rotation_equals_brute_force_over_every_assignment() -> None:
    checked = gained = 0
    for seed in range(N_INSTANCES):
        inst = instance(seed)
        kw = {"swarm": inst["swarm"], "table": inst["table"], "mode": inst["mode"]}
        best = Planner(inst["sky"], assignment="best", **kw)
        fixed = Planner(inst["sky"], **kw)
        for objective in ("time", "energy"):
            r = best.route(inst["source"], inst["target"], objective=objective)
            f = fixed.route(inst["source"], inst["target"], objective=objective)
            ref = brute_force(inst["sky"], inst["source"], inst["target"], objective=objective, assignment="best", **kw)
            assert r.feasible == ref.feasible, (seed, objective, r, ref)
            if f.feasible:
                assert r.feasible and r.value <= f.value * (1 + 1e-12), (seed, objective, r.value, f.value)
            if not ref.feasible:
                continue
            want = ref.total_time_s if objective == "time" else ref.total_energy_j
            assert math.isclose(r.value, want, rel_tol=REL, abs_tol=1e-9), (seed, objective, r.value, want)
            assert r.optimal and r.gap == 0.0, (seed, objective, r.gap)
            replay(inst, r)
            checked += 1
            gained += (not f.feasible) or r.value < f.value * (1 - 1e-9)
    assert checked >= 90, checked
    assert gained >= 5, gained


def test_rotation_cost_equals_brute_force() -> None:
    """``rotation_s`` > 0: the Rust search equals the reference enumeration that adds the cost to
    every hop flown under another permutation than the hop before (no stop between), is proven
    optimal, never slower than ``fixed`` (which never reassigns) nor faster than the free
    rotation, and its routes replay with their reassignments."""
    checked = changed = turned = 0
    for seed in range(N_INSTANCES):
        inst = instance(seed)
        cost = (2.0, 30.0, 1e6)[seed % 3]
        kw = {"swarm": inst["swarm"], "table": inst["table"], "mode": inst["mode"]}
        best = Planner(inst["sky"], assignment="best", rotation_s=cost, **kw)
        free = Planner(inst["sky"], assignment="best", **kw)
        fixed = Planner(inst["sky"], **kw)
        for objective in ("time", "energy"):
            r = best.route(inst["source"], inst["target"], objective=objective)
            ref = brute_force(inst["sky"], inst["source"], inst["target"], objective=objective, assignment="best",
                              rotation_s=cost, **kw)
            assert r.feasible == ref.feasible, (seed, objective, r, ref)
            f = fixed.route(inst["source"], inst["target"], objective=objective)
            if f.feasible:
                assert r.value <= f.value * (1 + 1e-12), (seed, objective, r.value, f.value)
            if not ref.feasible:
                continue
            want = ref.total_time_s if objective == "time" else ref.total_energy_j
            assert math.isclose(r.value, want, rel_tol=REL, abs_tol=1e-9), (seed, objective, cost, r.value, want)
            assert r.optimal and r.gap == 0.0, (seed, objective, r.gap)
            replay(inst, r, cost)
            checked += 1
            turned += r.rotation_time_s > 0
            if objective == "time":
                z = free.route(inst["source"], inst["target"], objective=objective)
                assert z.value <= r.value * (1 + 1e-12)
                changed += r.value > z.value * (1 + 1e-9)
    assert checked >= 90, checked
    assert changed >= 3, changed
    assert turned >= 3, turned


def test_rotation_cost_option() -> None:
    sky = sf.datasets.copenhagen()
    for bad in (-1.0, math.nan, math.inf, "5"):
        with pytest.raises(sf.InputError, match="rotation_s") as e:
            Planner(sky, assignment="best", rotation_s=bad)  # type: ignore[arg-type]
        assert e.value.arg == "rotation_s"
    p = Planner(sky, swarm=sf.Swarm(**ASSIGNMENT_SWARM), assignment="best", rotation_s=20.0)  # type: ignore[arg-type]
    assert p.options.rotation_s == 20.0 and p.rotation_s == 20.0
    q = pickle.loads(pickle.dumps(p))
    assert q.options.rotation_s == 20.0 and q.token() == p.token()
    zero = Planner(sky, swarm=sf.Swarm(**ASSIGNMENT_SWARM), assignment="best")  # type: ignore[arg-type]
    assert zero.token() != p.token()
    # rotation_s=0 is the default: the same planner, the same token as before the option
    assert Planner(sky, swarm=sf.Swarm(**ASSIGNMENT_SWARM), assignment="best", rotation_s=0.0).token() == zero.token()  # type: ignore[arg-type]
    ids = sky.node_ids
    a, b = p.route(ids[0], ids[500]), q.route(ids[0], ids[500])
    assert a.nodes == b.nodes and a.total_time_s == b.total_time_s and a.rotation_time_s == b.rotation_time_s
    z = zero.route(ids[0], ids[500])
    assert z.rotation_time_s == 0.0 and z.total_time_s <= a.total_time_s * (1 + 1e-12)
    assert "rotation_time_s" in a.geojson()["features"][0]["properties"]
    batch = p.route_many([(ids[0], ids[500]), (ids[0], ids[50])], full=True, progress=False)
    np.testing.assert_array_equal(batch.rotation_time_s, [r.rotation_time_s for r in batch])
    assert batch[0].rotation_time_s == a.rotation_time_s


def test_fixed_brute_force_is_unchanged_by_the_option() -> None:
    """``assignment="fixed"`` in the reference is the brute force of before (one assignment)."""
    for seed in range(12):
        inst = instance(seed)
        kw = {"swarm": inst["swarm"], "table": inst["table"], "mode": inst["mode"]}
        a = brute_force(inst["sky"], inst["source"], inst["target"], **kw)
        b = brute_force(inst["sky"], inst["source"], inst["target"], assignment="fixed", **kw)
        assert a == b
        r = Planner(inst["sky"], **kw).route(inst["source"], inst["target"])
        assert r.assignment is None
        assert r.feasible == a.feasible and (not a.feasible or math.isclose(r.total_time_s, a.total_time_s, rel_tol=REL))


@pytest.fixture(scope="module")
def copenhagen_pairs() -> tuple[sf.Skyway, Stations, list[tuple[int, int]]]:
    sky = sf.datasets.copenhagen()
    st = Stations.random(sky, seed=0)
    rng = np.random.default_rng(1)
    ids = sky.node_ids
    return sky, st, [(ids[a], ids[b]) for a, b in rng.integers(0, sky.n_nodes, size=(120, 2))]


def test_heterogeneous_swarm_on_copenhagen_gains_and_is_never_slower(copenhagen_pairs) -> None:
    """The issue's swarm (battery levels 0.5-1, mixed payloads; drone 1, the weakest, leads under
    ``fixed``): rotation is never slower on any request, and faster on some."""
    sky, st, pairs = copenhagen_pairs
    sw = sf.Swarm(**ASSIGNMENT_SWARM)  # type: ignore[arg-type]
    fixed = Planner(sky, swarm=sw, stations=st)
    best = Planner(sky, swarm=sw, stations=st, assignment="best", rotation_max_labels=0)
    faster = 0
    for s, t in pairs:
        f, b = fixed.route(s, t), best.route(s, t)
        if f.feasible:
            assert b.feasible and b.total_time_s <= f.total_time_s * (1 + 1e-12), (s, t)
        faster += b.feasible and (not f.feasible or b.total_time_s < f.total_time_s * (1 - 1e-9))
        if b.feasible:
            assert b.assignment is not None and b.assignment.shape == (len(b.nodes) - 1, 5)
            assert (np.sort(b.assignment, axis=1) == np.arange(5)).all()
            assert b.lower_bound <= b.total_time_s * (1 + 1e-12)
            # the bound holds for fixed's optimum too (rotation can only be faster)
            assert not f.feasible or b.lower_bound <= f.total_time_s * (1 + 1e-12)
    assert faster >= 2, faster


def test_alike_drones_full_battery_never_rotate_for_nothing(copenhagen_pairs) -> None:
    """The paper's swarm (five alike drones, full): rotation can change only the charging, so on
    requests that need no charge the route and its time are the fixed assignment's."""
    sky, st, pairs = copenhagen_pairs
    fixed = Planner(sky, stations=st)
    best = Planner(sky, stations=st, assignment="best")
    for s, t in pairs[:40]:
        f, b = fixed.route(s, t), best.route(s, t)
        if f.feasible and not f.stops:
            assert b.nodes == f.nodes and b.total_time_s == f.total_time_s
            assert b.optimal


def test_options_are_checked_and_the_planner_pickles() -> None:
    sky = sf.datasets.copenhagen()
    with pytest.raises(sf.InputError, match="assignment") as e:
        Planner(sky, assignment="rotate")  # type: ignore[arg-type]
    assert e.value.arg == "assignment"
    with pytest.raises(sf.InputError, match="rotation_max_labels"):
        Planner(sky, assignment="best", rotation_max_labels=-1)
    p = Planner(sky, swarm=sf.Swarm(**ASSIGNMENT_SWARM), assignment="best", rotation_max_labels=500)  # type: ignore[arg-type]
    assert p.options.assignment == "best" and p.options.rotation_max_labels == 500
    q = pickle.loads(pickle.dumps(p))
    assert q.options.assignment == "best" and q.token() == p.token()
    assert p.token() != Planner(sky, swarm=sf.Swarm(**ASSIGNMENT_SWARM)).token()  # type: ignore[arg-type]
    ids = sky.node_ids
    a, b = p.route(ids[0], ids[500]), q.route(ids[0], ids[500])
    assert a.nodes == b.nodes and a.total_time_s == b.total_time_s
    np.testing.assert_array_equal(a.assignment, b.assignment)


def test_default_budget_is_the_core_s() -> None:
    from sdaas_fast import _core

    assert sf.routing.DEFAULT_ROTATION_MAX_LABELS == _core.DEFAULT_ROTATION_MAX_LABELS == 2_000
    assert _core.ROTATION_ALL_MAX_DRONES == 6
    assert Planner(sf.datasets.copenhagen()).options.rotation_max_labels == _core.DEFAULT_ROTATION_MAX_LABELS
