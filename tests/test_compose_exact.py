"""The exact composition (Rust label setting) against the literal brute force
(:mod:`sdaas_fast.compose_reference`) on many small random instances: both objectives, Fixed and
Adaptive, 1 to n pads, random battery levels and reserves, unsafe wind, detours to chargers."""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sdaas_fast as sf
from sdaas_fast.routing import Planner, Stations, charge_schedule
from sdaas_fast.reference.routing import brute_force, makespan
from sdaas_fast.wind import ServiceWind

N_INSTANCES = int(os.environ.get("SDAAS_COMPOSE_INSTANCES", "520"))
REL = 1e-9


def instance(seed: int) -> dict:
    """A small random skyway with wind, stations and a swarm."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    roads = [(a, b) for a in range(n) for b in range(a + 1, n) if rng.random() < 0.55]
    if not roads:
        roads = [(0, 1)]
    u = np.array([a for a, _ in roads])
    v = np.array([b for _, b in roads])
    length = rng.uniform(150.0, 1500.0, len(roads))
    n_drones = 5
    pads = np.where(rng.random(n) < 0.45, rng.integers(1, n_drones + 1, n), 0)
    power = np.where(pads > 0, rng.uniform(40.0, 250.0, n), np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sky = sf.Skyway.from_arrays(u, v, length, node_ids=np.arange(n), pads=pads, charge_power_w=power)
    ns = sky.n_services
    speed = rng.uniform(0.0, 14.5, ns)  # some unsafe (>= 13.8)
    direction = rng.integers(0, 3, ns).astype(np.int8)
    head = np.where(direction == 0, speed, 0.0)
    cross = np.where(direction == 1, speed, np.where(direction == 2, -speed, 0.0))
    sky = sky.with_wind(ServiceWind(speed, direction, head, cross, "measured"))
    level = rng.uniform(0.3, 1.0, n_drones)
    reserve = np.where(rng.random(n_drones) < 0.5, 0.0, 0.1 * level)
    swarm = sf.Swarm(n_drones=n_drones, battery_level=level, reserve=reserve,
                     payload_kg=rng.choice([0.0, 0.2, 0.5], n_drones))
    return {
        "sky": sky,
        "swarm": swarm,
        "mode": "fixed" if seed % 2 else "adaptive",
        "formation_objective": "reserve" if seed % 7 == 3 else "energy",
        "source": int(rng.integers(0, n)),
        "target": int(rng.integers(0, n)),
    }


def check(inst: dict, objective: str) -> tuple[bool, int]:
    sky = inst["sky"]
    kw = {"swarm": inst["swarm"], "mode": inst["mode"], "formation_objective": inst["formation_objective"]}
    route = Planner(sky, **kw).route(inst["source"], inst["target"], objective=objective)
    ref = brute_force(sky, inst["source"], inst["target"], objective=objective, **kw)
    assert route.feasible == ref.feasible, (route, ref)
    if not ref.feasible:
        assert route.status in ("unreachable", "battery")
        return False, 0
    p, q = (route.total_time_s, route.total_energy_j) if objective == "time" else (route.total_energy_j, route.total_time_s)
    rp, rq = (ref.total_time_s, ref.total_energy_j) if objective == "time" else (ref.total_energy_j, ref.total_time_s)
    assert math.isclose(p, rp, rel_tol=REL, abs_tol=1e-9), (objective, p, rp, route, ref)
    if objective == "energy":
        # among the least-energy routes, the least time
        assert q <= rq * (1 + REL) + 1e-9, (q, rq, route, ref)
    # the reported route is consistent: replay it with the reference numbers
    replay(inst, route)
    # the exact route proves itself: its lower bound is its value
    assert route.optimal and route.lower_bound == p and route.gap == 0
    return True, len(route.stops)


def replay(inst: dict, route: sf.Route) -> None:
    """Flies the route again, literally, and checks its totals, batteries and node times."""
    sky, swarm = inst["sky"], inst["swarm"]
    planner = Planner(sky, swarm=swarm, mode=inst["mode"], formation_objective=inst["formation_objective"])
    svc = planner.services()
    cap = swarm.capacity_j
    reserve = np.asarray(swarm.reserve) * cap
    battery = list(np.asarray(swarm.battery_level) * cap)
    t = 0.0
    e = 0.0
    stops = {s.position: s for s in route.stops}
    for k in range(len(route.nodes)):
        if k in stops:
            s = stops[k]
            node = route.node_index[k]
            jobs = [(cap - b) / sky.charge_power_w[node] if b < cap else 0.0 for b in battery]
            np.testing.assert_allclose(s.job_s, jobs, rtol=1e-9, atol=1e-9)
            assert math.isclose(s.node_time_s, makespan(jobs, int(sky.pads[node])), rel_tol=1e-9, abs_tol=1e-9)
            t += s.node_time_s
            battery = [cap] * len(battery)
        if k + 1 < len(route.nodes):
            j = int(route.services[k])
            assert sky.u[j] == route.node_index[k] and sky.v[j] == route.node_index[k + 1]
            battery = [b - x for b, x in zip(battery, svc["drone_energy_j"][j], strict=True)]
            assert all(b >= r - 1e-6 for b, r in zip(battery, reserve, strict=True)), "a drone went below its reserve"
            np.testing.assert_allclose(route.battery_j[k], battery, rtol=1e-9, atol=1e-6)
            t += svc["travel_s"][j]
            e += svc["energy_j"][j]
    assert math.isclose(t, route.total_time_s, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(e, route.total_energy_j, rel_tol=1e-9, abs_tol=1e-9)


CHUNK = 40


@pytest.mark.parametrize("chunk", range((N_INSTANCES + CHUNK - 1) // CHUNK))
def test_exact_equals_brute_force(chunk: int) -> None:
    feasible = 0
    for seed in range(chunk * CHUNK, min((chunk + 1) * CHUNK, N_INSTANCES)):
        inst = instance(seed)
        for objective in ("time", "energy"):
            ok, _ = check(inst, objective)
            feasible += ok
    assert feasible > 0


def test_instances_cover_the_cases() -> None:
    """The random instances exercise charging stops, every pad count, both modes and infeasible
    queries (so the exactness tests mean something)."""
    stops = 0
    infeasible = 0
    pad_counts: set[int] = set()
    for seed in range(0, N_INSTANCES, 3):
        inst = instance(seed)
        ok, k = check(inst, "time")
        stops += k > 0
        infeasible += not ok
        pad_counts.update(int(p) for p in inst["sky"].pads if p > 0)
    assert stops >= 10, stops
    assert infeasible >= 5, infeasible
    assert pad_counts == {1, 2, 3, 4, 5}


@pytest.mark.parametrize("epsilon", [0.02, 0.3])
def test_epsilon_within_its_promise_of_brute_force(epsilon: float) -> None:
    """The bounded approximation against the brute force: never better than the optimum, never
    worse than (1 + epsilon) times it, and its lower bound is below the optimum."""
    checked = 0
    for seed in range(0, N_INSTANCES, 2):
        inst = instance(seed)
        sky = inst["sky"]
        kw = {"swarm": inst["swarm"], "mode": inst["mode"], "formation_objective": inst["formation_objective"]}
        for objective in ("time", "energy"):
            route = Planner(sky, **kw).route(inst["source"], inst["target"], objective=objective, epsilon=epsilon)
            ref = brute_force(sky, inst["source"], inst["target"], objective=objective, **kw)
            assert route.feasible == ref.feasible
            if not ref.feasible:
                continue
            opt = ref.total_time_s if objective == "time" else ref.total_energy_j
            assert opt * (1 - REL) - 1e-9 <= route.value <= opt * (1 + epsilon) * (1 + REL) + 1e-9, (route, ref)
            assert route.lower_bound <= opt * (1 + REL) + 1e-9
            assert route.lower_bound >= route.value / (1 + epsilon) * (1 - REL) - 1e-9
            replay(inst, route)
            checked += 1
    assert checked > 50


@given(seed=st.integers(10_000, 2**31))
def test_exact_equals_brute_force_hypothesis(seed: int) -> None:
    inst = instance(seed)
    for objective in ("time", "energy"):
        check(inst, objective)


def test_makespan_model_md_example() -> None:
    """docs/compose.md: charge times 60, 50, 40, 30, 20 min: 1 pad 200 min, 3 pads 70, 5 pads 60."""
    jobs = [60 * 60.0, 50 * 60.0, 40 * 60.0, 30 * 60.0, 20 * 60.0]
    for pads, minutes in ((1, 200), (3, 70), (5, 60), (2, 100), (8, 60)):
        assert charge_schedule(jobs, pads)[0] == minutes * 60.0
        assert makespan(jobs, min(pads, 5)) == minutes * 60.0


def test_makespan_exact_against_enumeration() -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        m = int(rng.integers(1, 8))
        k = int(rng.integers(1, 5))
        jobs = rng.integers(0, 40, m).astype(float).tolist()
        span, pad, start, exact = charge_schedule(jobs, k)
        assert exact
        assert span == makespan(jobs, k)
        # the schedule is valid: no two charges overlap on a pad, every charge ends by the makespan
        for p in range(k):
            mine = sorted((start[i], start[i] + jobs[i]) for i in range(m) if pad[i] == p)
            for (a0, a1), (b0, _) in zip(mine, mine[1:], strict=False):
                assert a1 <= b0 + 1e-12
            assert all(b <= span + 1e-9 for _, b in mine)
        assert all(pad[i] == -1 for i in range(m) if jobs[i] == 0)


def test_stations_kept_consistent_with_planner() -> None:
    inst = instance(3)
    st_ = Stations.from_skyway(inst["sky"])
    assert st_.n_stations == int(np.count_nonzero(inst["sky"].pads))
