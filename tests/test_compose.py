"""The composition API: hand-made routes with known answers, errors, batch, baselines, CLI."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast.cli import route as cli_route
from sdaas_fast.experiments.baselines import compare, format_comparison, random_requests
from sdaas_fast.routing import Planner, Stations, charge_schedule
from sdaas_fast.wind import ServiceWind


def line_skyway(n: int = 4, length: float = 800.0, wind: float = 9.35, pads: dict[int, int] | None = None,
                power: float = 100.0) -> sf.Skyway:
    u = np.arange(n - 1)
    p = np.zeros(n, dtype=np.int64)
    for k, v in (pads or {}).items():
        p[k] = v
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sky = sf.Skyway.from_arrays(u, u + 1, np.full(n - 1, length), node_ids=np.arange(n), pads=p,
                                    charge_power_w=np.where(p > 0, power, np.nan))
    ns = sky.n_services
    sp = np.full(ns, wind)
    sky = sky.with_wind(ServiceWind(sp, np.zeros(ns, dtype=np.int8), sp.copy(), np.zeros(ns), "measured"))
    return sky


def test_direct_route_in_calm_air() -> None:
    sky = line_skyway(wind=0.0)
    sky = sky.with_wind(None)  # calm by default
    r = sf.compose(sky, 0, 3)
    assert r.feasible and r.status == "ok" and r.nodes == [0, 1, 2, 3]
    assert math.isclose(r.total_time_s, 3 * 800 / 15.6)
    assert r.stops == ()
    assert r.battery_j.shape == (3, 5)
    assert np.all(np.diff(r.battery_level[:, 0]) < 0)


def test_charging_stop_with_two_pads() -> None:
    sky = line_skyway(pads={2: 2})
    r = sf.compose(sky, 0, 3)
    assert r.feasible, r
    assert len(r.stops) == 1 and r.stops[0].node == 2 and r.stops[0].position == 2
    s = r.stops[0]
    span = charge_schedule(s.job_s, 2)[0]
    assert math.isclose(s.node_time_s, span)
    assert math.isclose(s.charge_s, float(np.max(s.job_s)))
    assert s.wait_s > 0  # 5 drones on 2 pads wait
    assert math.isclose(r.total_time_s, r.travel_time_s + span)
    assert r.charge_s[2] == s.charge_s and r.wait_s[2] == s.wait_s
    # more pads: less waiting, never more time
    r5 = sf.compose(sky, 0, 3, stations={2: (5, 100.0)})
    assert r5.stops[0].wait_s == 0.0
    assert r5.total_time_s < r.total_time_s
    # energy objective: the same path, the same stop (charging is the only way)
    re = sf.compose(sky, 0, 3, objective="energy")
    assert re.nodes == r.nodes and math.isclose(re.total_energy_j, r.total_energy_j)


def test_infeasible_reasons() -> None:
    sky = line_skyway()
    r = sf.compose(sky, 0, 3)
    assert not r.feasible and r.status == "battery" and "battery" in r.reason
    assert math.isnan(r.total_time_s) and r.nodes == []
    assert "no route" in r.table()
    sky = line_skyway(wind=13.9)
    r = sf.compose(sky, 0, 1)
    assert r.status == "unreachable" and "unreachable" in r.reason
    assert not r


def test_unknown_node_is_a_key_error_naming_it() -> None:
    sky = line_skyway()
    with pytest.raises(KeyError, match="source: node 42"):
        sf.compose(sky, 42, 1)
    with pytest.raises(KeyError, match="target: node 'x'"):
        sf.compose(sky, 0, "x")
    with pytest.raises(KeyError, match=r"pairs\[1\] target"):
        sf.compose_many(sky, [(0, 1), (0, 9)])


def test_bad_options_name_the_argument() -> None:
    sky = line_skyway()
    for kw, msg in (({"objective": "speed"}, "objective"), ({"mode": "x"}, "mode"), ({"method": "astar"}, "method"),
                    ({"formation_objective": "x"}, "formation_objective"), ({"formation": "vee"}, "formation"),
                    ({"max_labels": 0}, "max_labels")):
        with pytest.raises(ValueError, match=msg):
            sf.compose(sky, 0, 1, **kw)
    with pytest.raises(TypeError, match="stations"):
        sf.compose(sky, 0, 1, stations=[1, 2])
    with pytest.raises(ValueError, match=r"stations.charge_power_w\[1\]"):
        Stations(np.array([0, 2, 0, 0]), np.array([np.nan, np.nan, 1.0, 1.0]))
    with pytest.raises(TypeError, match="skyway"):
        sf.compose("net", 0, 1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="threads"):
        Planner(sky).route_many([(0, 1)], threads=0)


def test_fixed_mode_uses_one_formation() -> None:
    sky = sf.datasets.copenhagen()
    sky = sky.paper_wind(seed=1)
    p = Planner(sky, mode="fixed", stations=Stations.random(sky, seed=1))
    assert p.fixed_formation in sf.select(sky, mode="fixed").formations
    assert p.fixed_formation == sf.select(sky, mode="fixed").fixed_formation_name
    r = p.route(sky.node_ids[0], sky.node_ids[900])
    assert r.feasible and set(r.formation) == {p.fixed_formation}
    r = sf.compose(sky, sky.node_ids[0], sky.node_ids[900], mode="fixed", formation="column")
    assert set(r.formation) <= {"column"}


def test_batch_matches_single_and_threads() -> None:
    sky = sf.datasets.copenhagen()
    sky = sky.paper_wind(seed=0)
    st = Stations.random(sky, seed=0)
    p = Planner(sky, stations=st)
    pairs = random_requests(sky.n_nodes, 60, seed=3)
    ids = [(sky.node_ids[a].item(), sky.node_ids[b].item()) for a, b in pairs]
    many = sf.compose_many(sky, ids, stations=st)
    b1 = p.route_many(pairs, by_index=True, full=False, threads=1)
    b2 = p.route_many(pairs, by_index=True, full=False, threads=2)
    np.testing.assert_array_equal(b1.total_time_s, b2.total_time_s)
    np.testing.assert_array_equal(b1.status, b2.status)
    for k in (0, 17, 59):
        one = p.route(*ids[k])
        assert one.nodes == many[k].nodes
        assert one.total_time_s == many[k].total_time_s == b1.total_time_s[k]


def test_geojson_and_rows() -> None:
    sky = sf.datasets.copenhagen()
    sky = sky.paper_wind(seed=0)
    r = sf.compose(sky, 2189, 2311, stations=Stations.random(sky, seed=0))
    assert r.feasible and len(r.stops) >= 1
    g = r.geojson()
    assert g["type"] == "FeatureCollection"
    line = g["features"][0]
    assert line["geometry"]["type"] == "LineString" and len(line["geometry"]["coordinates"]) == len(r.nodes)
    assert sum(f["geometry"]["type"] == "Point" for f in g["features"]) == len(r.stops)
    json.dumps(g)
    rows = r.rows()
    assert math.isclose(rows[-1]["depart_s"], r.total_time_s, rel_tol=1e-12)


def test_baselines_never_beat_exact_and_serve_less() -> None:
    sky = sf.datasets.copenhagen()
    sky = sky.paper_wind(seed=0)
    res = compare(sky, n_requests=300, seed=1, stations=Stations.random(sky, seed=1))
    ms = res["methods"]
    assert ms["exact"]["served"] >= ms["dijkstra_check"]["served"]
    assert ms["exact"]["served"] >= ms["dijkstra_node_time"]["served"]
    assert ms["dijkstra_check"]["time_vs_exact_mean"] >= 1.0 - 1e-12
    assert ms["dijkstra_node_time"]["time_vs_exact_mean"] >= 1.0 - 1e-12
    assert "exact label setting" in format_comparison(res)


def test_comparison_command_writes_json_and_plot(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("matplotlib")
    from sdaas_fast.experiments import baselines

    js, png = tmp_path / "c.json", tmp_path / "c.png"
    assert baselines.main(["--requests", "60", "--json", str(js), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "| exact label setting |" in out and f"wrote {png}" in out
    res = json.loads(js.read_text())
    assert res["requests"] == 60 and set(res["methods"]) == {"exact", "dijkstra_check", "dijkstra_node_time"}
    assert res["methods"]["exact"]["proven_optimal"] == res["methods"]["exact"]["served"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_cli_route(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "r.geojson"
    rc = cli_route.main(["2189", "2311", "-o", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "total:" in text and "charge_s" in text
    g = json.loads(out.read_text())
    assert g["features"][0]["geometry"]["type"] == "LineString"
    # 55.70,12.52 is 1.6 km from the 2,732-node piece: refused since issue 11, unless --max-snap allows it
    assert cli_route.main(["55.68,12.57", "55.70,12.52", "--json"]) == 2
    assert "1,638 m from the nearest node" in capsys.readouterr().err
    assert cli_route.main(["55.68,12.57", "55.70,12.52", "--json", "--max-snap", "2000"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is True and 1600 < out["snap_m"]["target"] < 1700
    assert cli_route.main(["0", "999999"]) == 2
    assert "target: node '999999'" in capsys.readouterr().err


def test_optimality_flag_and_incumbent_at_the_label_cap() -> None:
    """The exact search proves its routes optimal; at the label cap it returns the better
    baseline route, flagged not proven optimal, rather than nothing."""
    sky = sf.datasets.copenhagen("2732").paper_wind(seed=0)
    st = Stations.random(sky, seed=0)
    exact = sf.compose(sky, 0, 1500, stations=st)
    assert exact.feasible and exact.optimal
    for method in ("dijkstra_check", "dijkstra_node_time"):
        b = sf.compose(sky, 0, 1500, stations=st, method=method)
        assert b.feasible and not b.optimal
        assert b.total_time_s >= exact.total_time_s * (1 - 1e-12)
    capped = sf.compose(sky, 0, 2000, stations=st, max_labels=1)
    assert capped.status == "ok" and capped.feasible and not capped.optimal
    best = min(sf.compose(sky, 0, 2000, stations=st, method=m).total_time_s for m in ("dijkstra_check", "dijkstra_node_time"))
    assert capped.total_time_s == best
    full = sf.compose(sky, 0, 2000, stations=st)
    assert full.optimal and full.total_time_s <= capped.total_time_s
    batch = Planner(sky, stations=st, max_labels=1).route_many([(0, 2000), (5, 1700)])
    assert batch.optimal.dtype == bool and not batch.optimal.any() and batch.feasible.all()


def test_multi_stop_routes_are_proven_with_the_station_graph() -> None:
    """With 40 % of the battery usable (reserve 0.6), Copenhagen trips need several stops: the
    stop-aware bounds (the station graph, built once by ``prepare``) keep every route exact and
    proven, never worse than a baseline, and literally consistent (batteries, reserves, totals)."""
    sky = sf.datasets.copenhagen("2732").paper_wind(seed=0)
    st = Stations.random(sky, seed=0)
    swarm = sf.Swarm(reserve=0.6)
    pl = Planner(sky, stations=st, swarm=swarm)
    legs = pl.prepare()
    assert legs > 0 and pl.prepare() == legs
    pairs = random_requests(sky.n_nodes, 40, seed=3)
    batch = pl.route_many(pairs, by_index=True)
    ok = batch.feasible
    assert ok.sum() >= 30 and batch.optimal[ok].all()
    assert (batch.n_stops[ok] >= 2).sum() >= 5
    for m in ("dijkstra_check", "dijkstra_node_time"):
        b = pl.route_many(pairs, by_index=True, method=m, full=False)
        both = ok & b.feasible
        assert (b.total_time_s[both] >= batch.total_time_s[both] * (1 - 1e-12)).all()
        assert not (b.feasible & ~ok).any()
    reserve = 0.6 * swarm.capacity_j
    for r in batch.routes:
        if not r.feasible:
            continue
        assert (r.battery_j >= reserve - 1e-6).all()
        assert math.isclose(r.total_time_s, r.travel_time_s + r.node_time_s, rel_tol=1e-12)
        assert math.isclose(r.travel_time_s, float(np.sum(r.travel_s)), rel_tol=1e-12)


def test_station_graph_budget_keeps_the_answers() -> None:
    """Over its memory budget the station graph is dropped (prepare() says 0) and the search runs
    with its other bounds: the same optimal times, more labels."""
    sky = sf.datasets.copenhagen("2732").paper_wind(seed=0)
    st = Stations.random(sky, seed=0)
    swarm = sf.Swarm(reserve=0.6)
    pairs = random_requests(sky.n_nodes, 12, seed=5)
    full = Planner(sky, stations=st, swarm=swarm)
    tight = Planner(sky, stations=st, swarm=swarm, station_graph_max_entries=10)
    assert full.prepare() > 0 and tight.prepare() == 0
    a = full.route_many(pairs, by_index=True, full=False)
    b = tight.route_many(pairs, by_index=True, full=False)
    assert (a.status == b.status).all() and a.optimal[a.feasible].all() and b.optimal[b.feasible].all()
    np.testing.assert_allclose(a.total_time_s[a.feasible], b.total_time_s[b.feasible], rtol=1e-9)
    assert a.labels.sum() < b.labels.sum()
    with pytest.raises(ValueError, match="station_graph_max_entries"):
        Planner(sky, stations=st, station_graph_max_entries=-1)
