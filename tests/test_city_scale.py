"""Routing at city scale (issue 12): the one-off calls reuse a cached planner, and the
per-request controls (proven gap, time limit, bounded approximation) keep their promises."""

from __future__ import annotations

import numpy as np

import sdaas_fast as sf
from sdaas_fast.routing import Planner, Stations, cached_planner, clear_planner_cache, compose, compose_many, \
    planner_cache_info


def _sky() -> sf.Skyway:
    return sf.datasets.resolve("copenhagen-2732").paper_wind(seed=0)


def test_compose_reuses_one_planner_per_content() -> None:
    sky = _sky()
    st = Stations.random(sky, seed=0)
    clear_planner_cache()
    first = compose(sky, 0, 2500, stations=st)
    assert planner_cache_info()["builds"] == 1
    again = compose(sky, 0, 2500, stations=st)
    other = compose(sky, 5, 2000, stations=st)
    assert planner_cache_info()["builds"] == 1 and planner_cache_info()["hits"] == 2
    # an equal skyway built again (a new object) has the same content: same planner
    sky2 = _sky()
    compose(sky2, 0, 2500, stations=Stations.random(sky2, seed=0))
    assert planner_cache_info()["builds"] == 1
    # the answers are those of a fresh planner
    fresh = Planner(sky, stations=st)
    assert again.total_time_s == first.total_time_s == fresh.route(0, 2500).total_time_s
    assert other.total_time_s == fresh.route(5, 2000).total_time_s
    # anything that changes the answer changes the key
    compose(sky, 0, 2500, stations=Stations.random(sky, seed=1))
    compose(sky, 0, 2500, stations=st, swarm=sf.Swarm(reserve=0.5))
    compose(sky.paper_wind(seed=1), 0, 2500, stations=st)
    assert planner_cache_info()["builds"] == 5  # with `fresh`
    b = compose_many(sky, [(0, 2500), (5, 2000)], stations=st, progress=False)
    assert planner_cache_info()["builds"] == 5
    assert [r.total_time_s for r in b] == [first.total_time_s, other.total_time_s]


def test_the_cache_is_bounded() -> None:
    from sdaas_fast.routing.planner import PLANNER_CACHE_SIZE

    sky = _sky()
    clear_planner_cache()
    for seed in range(PLANNER_CACHE_SIZE + 3):
        cached_planner(sky, stations=Stations.random(sky, seed=seed))
    info = planner_cache_info()
    assert info["builds"] == PLANNER_CACHE_SIZE + 3 and info["cached"] == PLANNER_CACHE_SIZE
    # the oldest were dropped, the newest kept
    cached_planner(sky, stations=Stations.random(sky, seed=PLANNER_CACHE_SIZE + 2))
    assert planner_cache_info()["builds"] == PLANNER_CACHE_SIZE + 3
    cached_planner(sky, stations=Stations.random(sky, seed=0))
    assert planner_cache_info()["builds"] == PLANNER_CACHE_SIZE + 4
    clear_planner_cache()
    assert planner_cache_info()["cached"] == 0


def _planner() -> Planner:
    sky = _sky()
    return Planner(sky, stations=Stations.random(sky, seed=0))


def _requests(n: int, seed: int) -> np.ndarray:
    from sdaas_fast.experiments.baselines import random_requests

    return random_requests(2732, n, seed=seed)


def test_exact_routes_carry_a_zero_gap() -> None:
    p = _planner()
    b = p.route_many(_requests(40, 3), by_index=True, full=False, progress=False)
    ok = b.feasible & b.optimal
    assert ok.sum() > 30
    np.testing.assert_array_equal(b.lower_bound[ok], b.total_time_s[ok])
    assert (b.gap()[ok] == 0).all()
    assert np.isnan(b.lower_bound[~b.feasible]).all()
    # the energy objective: the bound is in J
    r = p.route(p.skyway.node_id(1), p.skyway.node_id(2000), objective="energy")
    assert r.optimal and r.lower_bound == r.total_energy_j and np.isnan(r.lower_bound_s) and r.gap == 0


def test_epsilon_is_within_its_bound_and_proves_it() -> None:
    p = _planner()
    pairs = _requests(60, 4)
    exact = p.route_many(pairs, by_index=True, full=False, progress=False)
    for eps in (0.01, 0.1, 0.5):
        b = p.route_many(pairs, by_index=True, full=False, progress=False, epsilon=eps)
        np.testing.assert_array_equal(b.status, exact.status)  # feasibility is never approximated
        ok = exact.feasible
        opt = exact.total_time_s[ok]
        got = b.total_time_s[ok]
        assert (got >= opt * (1 - 1e-12)).all()  # never better than the optimum
        assert (got <= opt * (1 + eps) * (1 + 1e-9)).all()  # within its promise
        lb = b.lower_bound[ok]
        assert (lb <= opt * (1 + 1e-12)).all()  # the bound is a bound
        assert (lb >= got / (1 + eps) * (1 - 1e-12)).all()  # and it proves the promise
        assert (b.gap()[ok] <= eps / (1 + eps) + 1e-12).all()


def test_a_time_limit_returns_the_best_known_route_with_its_bound() -> None:
    p = _planner()
    p.prepare()
    pairs = _requests(60, 5)
    exact = p.route_many(pairs, by_index=True, full=False, progress=False)
    hard = np.argsort(-exact.labels)[:5]  # the requests with the most labels (each > 1,024 pops)
    assert exact.labels[hard].min() > 2000
    b = p.route_many(pairs[hard], by_index=True, full=False, progress=False, time_limit_s=1e-9)
    for k in range(len(hard)):
        opt = exact.total_time_s[hard[k]]
        if b.status[k] == 0:
            assert not b.optimal[k]
            assert b.total_time_s[k] >= opt * (1 - 1e-12)  # a baseline's route
            assert b.lower_bound[k] <= opt * (1 + 1e-12) and 0 <= b.gap()[k] < 1
        else:
            assert b.status[k] == 4 and np.isnan(b.lower_bound[k])  # 'time limit': no route known
    r = p.route(p.skyway.node_id(int(pairs[hard[0], 0])), p.skyway.node_id(int(pairs[hard[0], 1])), time_limit_s=60.0)
    assert r.optimal and r.total_time_s == exact.total_time_s[hard[0]]  # a generous limit changes nothing


def test_bad_limits_name_the_argument() -> None:
    import pytest

    p = _planner()
    for kw, arg in [({"epsilon": -0.1}, "epsilon"), ({"epsilon": float("nan")}, "epsilon"),
                    ({"epsilon": True}, "epsilon"), ({"time_limit_s": 0}, "time_limit_s"),
                    ({"time_limit_s": float("nan")}, "time_limit_s"), ({"time_limit_s": "1"}, "time_limit_s")]:
        with pytest.raises(sf.InputError) as e:
            p.route(p.skyway.node_id(0), p.skyway.node_id(5), **kw)
        assert e.value.arg == arg
        with pytest.raises(sf.InputError):
            p.route_many([(0, 5)], by_index=True, progress=False, **kw)
    with pytest.raises(sf.InputError) as e:  # the core checks too
        p._core.route(0, 5, "time", "exact", -1.0, None)
    assert e.value.arg == "epsilon"
