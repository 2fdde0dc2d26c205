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
    pairs = _requests(1500, 5)  # (the Lagrangian bounds leave few requests of many labels)
    exact = p.route_many(pairs, by_index=True, full=False, progress=False)
    hard = np.argsort(-exact.labels)[:5]  # the requests with the most labels (each > 1,024 pops)
    assert exact.labels[hard].min() > 3500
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


def test_subnetwork_keeps_the_roads_between_the_nodes_given() -> None:
    import pytest

    sky = _sky()
    keep = np.arange(0, sky.n_nodes, 2)
    sub = sky.subnetwork(keep)
    assert sub.n_nodes == keep.size
    ids = set(sky.node_ids[keep].tolist())
    # every road of the sub-network is a road of the skyway between two kept nodes, and all are
    road_ids = {(sky.node_id(int(a)), sky.node_id(int(b))) for a, b in zip(sky.road_u, sky.road_v, strict=True)}
    got = {(sub.node_id(int(a)), sub.node_id(int(b))) for a, b in zip(sub.road_u, sub.road_v, strict=True)}
    want = {r for r in road_ids if r[0] in ids and r[1] in ids}
    assert got == want and sub.n_roads == len(want)
    assert len(sub.dropped["outside_subnetwork"]) == sky.n_nodes - keep.size
    assert sub.wind is not None and sub.wind.speed_mps.shape == (sub.n_services,)
    mask = np.zeros(sky.n_nodes, dtype=bool)
    mask[keep] = True
    assert sky.subnetwork(mask).token() == sub.token()
    for bad in (np.array([0, sky.n_nodes]), np.array([0.5]), np.zeros(3, dtype=bool), np.array([], dtype=np.int64)):
        with pytest.raises(sf.InputError) as e:
            sky.subnetwork(bad)
        assert e.value.arg == "nodes"


def test_tiled_city_is_one_network_of_k_squared_copies() -> None:
    from sdaas_fast.experiments.city_scale import ball, tile

    sky = sf.datasets.resolve("copenhagen-2732")
    big = tile(sky, 3, bridges=10)
    assert big.n_nodes == 9 * sky.n_nodes
    assert big.n_roads == 9 * sky.n_roads + 12 * 10  # 12 shared edges between neighbouring copies
    assert big.n_components == 1
    # each copy is the original, shifted
    n = sky.n_nodes
    np.testing.assert_allclose(np.diff(big.lon[[0, n, 2 * n]]), np.diff(big.lon[[0, n, 2 * n]])[0])
    np.testing.assert_array_equal(big.length_m[: sky.n_services], sky.length_m)
    small = ball(sky, 1000)
    assert 500 <= small.n_nodes <= 1000 and small.n_components == 1


def test_city_scale_measures_and_compares_answers(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import json

    from sdaas_fast.experiments import city_scale

    res = city_scale.measure(sf.datasets.resolve("copenhagen-2732"), n_requests=30, networkx_requests=10)
    e = res["exact"]
    assert res["requests"] == 30 and e["status"]["ok"] + e["status"]["battery"] + e["status"]["unreachable"] == 30
    assert e["proven_optimal"] == e["status"]["ok"] and e["max_gap"] == 0
    assert 0 < e["p50_ms"] <= e["p99_ms"] <= e["max_ms"] and res["networkx_dijkstra"]["requests"] == 10
    assert res["dijkstra_check"]["share_served"] <= 1
    same = city_scale.compare_answers(res, res)
    assert same["compared"] == 30 and not same["status_differs"] and not same["time_differs"]
    other = json.loads(json.dumps(res))
    k = next(i for i, s in enumerate(other["answers"]["status"]) if s == 0)
    other["answers"]["total_time_s"][k] *= 1.001
    other["answers"]["status"][(k + 1) % 30] = 2 if other["answers"]["status"][(k + 1) % 30] == 0 else 0
    diff = city_scale.compare_answers(res, other)
    assert diff["time_differs"] == [k] and diff["new_is_faster_route"] == [k] and len(diff["status_differs"]) == 1
    # the CLI writes what it measured, and compares against a file
    out = tmp_path / "c.json"
    assert city_scale.main(["--network", "copenhagen-2732", "--requests", "12", "--networkx-requests", "4",
                            "--json", str(out)]) == 0
    again = tmp_path / "d.json"
    assert city_scale.main(["--network", "copenhagen-2732", "--requests", "12", "--networkx-requests", "4",
                            "--json", str(again), "--compare", str(out)]) == 0
    cmp = json.loads(again.read_text())["comparison"]
    assert cmp["compared"] == 12 and not cmp["status_differs"] and not cmp["time_differs"]


def test_city_scale_scaling_figure(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import json

    from sdaas_fast.experiments import city_scale

    out, fig = tmp_path / "s.json", tmp_path / "s.png"
    assert city_scale.main(["--network", "copenhagen-2732", "--sizes", "800,1600", "--tile", "2", "--requests", "8",
                            "--json", str(out), "--plot", str(fig)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["label"] for r in rows] == ["ball 800", "ball 1600", "whole", "tiled 2x2"]
    assert rows[-1]["nodes"] == 4 * 2732 and fig.stat().st_size > 10_000
    # the per-request time limit and the station-graph budget reach every network's planner
    assert city_scale.main(["--network", "copenhagen-2732", "--sizes", "800", "--no-whole", "--requests", "4",
                            "--time-limit", "30", "--station-graph-max-entries", "12345",
                            "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["label"] for r in rows] == ["ball 800"]
    assert rows[0]["time_limit_s"] == 30 and rows[0]["station_graph_max_entries"] == 12345


def test_recorded_porto_runs_support_the_claims() -> None:
    """The raw numbers in docs/city_scale (measured, not re-run here): the exact answers on the
    1,000 Porto requests are those of 0.2.0, request by request, and epsilon=0.01 stays within
    its bound of the optimum."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    d = Path(__file__).resolve().parents[1] / "docs" / "city_scale"
    exact = json.loads((d / "porto_1000_exact.json").read_text())
    old = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    eps = json.loads((d / "porto_1000_epsilon_0.01.json").read_text())
    cmp = compare_answers(exact, old)
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert exact["exact"]["status"]["label limit"] == 0
    a = np.array(eps["answers"]["total_time_s"])
    b = np.array(exact["answers"]["total_time_s"])
    ok = ~np.isnan(b)
    np.testing.assert_array_equal(np.isnan(a), ~ok)
    assert (a[ok] >= b[ok] * (1 - 1e-12)).all() and (a[ok] <= b[ok] * 1.01 * (1 + 1e-12)).all()


def test_recorded_copenhagen_runs_support_the_claims() -> None:
    """docs/compose.md ("City scale"), measured, not re-run here: side by side on one core each,
    this version answers Copenhagen's 10,000 requests as 188bf25 did, request by request, in
    the recorded times; and the first 60 Porto requests as 0.2.0 did."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    d = Path(__file__).resolve().parents[1] / "docs" / "city_scale"
    old = json.loads((d / "copenhagen_10000_paired_188bf25.json").read_text())
    new = json.loads((d / "copenhagen_10000_paired_this_version.json").read_text())
    cmp = compare_answers(new, old)
    assert cmp["compared"] == 10_000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert new["exact"]["proven_optimal"] == old["exact"]["proven_optimal"] == 10_000
    doc = (Path(__file__).resolve().parents[1] / "docs" / "compose.md").read_text()
    for run in (old, new):
        e = run["exact"]
        row = f"| {e['batch_s']:.0f} s | {e['mean_ms']:.1f} ms | {e['p50_ms']:.1f} ms | {e['p90_ms']:.1f} ms |"
        assert row in doc, row
    assert f"{old['exact']['batch_s'] / new['exact']['batch_s']:.2f}x in all" in doc
    porto = json.loads((d / "porto_60_paired_2026-12-14.json").read_text())
    v020 = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    for run in (porto["2d44b71"], porto["this_version"]):
        cmp = compare_answers(run, {"status": v020["status"][:60], "total_time_s": v020["total_time_s"][:60]})
        assert cmp["compared"] == 60 and not cmp["status_differs"] and not cmp["time_differs"]


def test_recorded_node_numbering_runs_support_the_claims() -> None:
    """docs/compose.md ("The nodes numbered along a Hilbert curve"), measured, not re-run here:
    the 1,000 Porto answers with the new numbering are 0.2.0's, request by request; side by
    side, the two builds give the same labels, statuses and delivery times, and the table
    quotes the recorded times."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = (root / "docs" / "compose.md").read_text()
    new = json.loads((d / "porto_1000_exact_hilbert.json").read_text())
    v020 = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    cmp = compare_answers(new, v020)
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert new["exact"]["status"]["label limit"] == 0 and new["exact"]["proven_optimal"] == 994
    assert f"{new['exact']['ms_per_request']:.0f} ms a request in the batch" in doc
    base = json.loads((d / "porto_72_paired_hilbert_base.json").read_text())
    this = json.loads((d / "porto_72_paired_hilbert_new.json").read_text())
    for kind in ("light", "heavy"):
        assert base[kind]["index"] == this[kind]["index"]
        assert base[kind]["labels"] == this[kind]["labels"]
        assert base[kind]["status"] == this[kind]["status"]
        np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
    assert (len(this["light"]["index"]), len(this["heavy"]["index"])) == (60, 12)
    for run, name in ((base, "`a4e7eef`"), (this, "this version")):
        row = f"| {name} | {run['prepare_s']:.2f} s | {run['light']['wall_s']:.2f} s | {run['heavy']['wall_s']:.2f} s |"
        assert row in doc, row
    assert f"preparation is {base['prepare_s'] / this['prepare_s']:.2f}x faster" in doc
    labels = f"{sum(this['light']['labels']):,} and {sum(this['heavy']['labels']):,}"
    assert labels in doc, labels
    cb = json.loads((d / "copenhagen_10000_paired_hilbert_base.json").read_text())
    cn = json.loads((d / "copenhagen_10000_paired_hilbert_new.json").read_text())
    cmp = compare_answers(cn, cb)
    assert cmp["compared"] == 10_000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert cn["answers"]["labels"] == cb["answers"]["labels"]
    assert f"{cn['exact']['batch_s']:.1f} s against {cb['exact']['batch_s']:.1f} s" in doc


def test_the_planners_node_numbering_changes_no_route() -> None:
    """The planner hands the core a Hilbert numbering of the nodes (routing.planner.node_order);
    a core built in the skyway's own numbering gives the same routes, field for field, and a
    bad numbering is an InputError naming node_order."""
    import pytest

    from sdaas_fast import _core
    from sdaas_fast.errors import InputError
    from sdaas_fast.routing.planner import node_order, service_wind

    p = _planner()
    sky = p.skyway
    order = node_order(sky)
    assert order is not None and sorted(order.tolist()) == list(range(sky.n_nodes))
    assert not np.array_equal(order, np.arange(sky.n_nodes))
    speed, codes = service_wind(sky, None, p.table)

    def core(node_order_arg: np.ndarray | None) -> _core.Composer:
        return _core.Composer(p.model.handle, sky.n_nodes, np.asarray(sky.u, dtype=np.int64),
                              np.asarray(sky.v, dtype=np.int64), np.asarray(sky.length_m, dtype=np.float64),
                              speed, codes, np.asarray(p.stations.pads, dtype=np.int64),
                              np.asarray(p.stations.charge_power_w, dtype=np.float64), p.options, node_order_arg)

    given = core(None)
    pairs = _requests(40, 11)
    for method in ("exact", "dijkstra_check", "dijkstra_node_time"):
        for objective in ("time", "energy"):
            a = p._core.route_many(pairs[:, 0].copy(), pairs[:, 1].copy(), objective, method, True, None, 0.0, None)
            b = given.route_many(pairs[:, 0].copy(), pairs[:, 1].copy(), objective, method, True, None, 0.0, None)
            for ra, rb in zip(a["routes"], b["routes"]):
                assert ra.keys() == rb.keys()
                for key in ra:
                    if key == "stops":
                        assert len(ra[key]) == len(rb[key])
                        for sa, sb in zip(ra[key], rb[key]):
                            assert sa.keys() == sb.keys()
                            for f in sa:
                                np.testing.assert_array_equal(np.asarray(sa[f]), np.asarray(sb[f]), err_msg=f)
                    elif key != "elapsed_s":
                        np.testing.assert_array_equal(np.asarray(ra[key]), np.asarray(rb[key]), err_msg=key)
            assert sum(len(r["nodes"]) > 1 for r in a["routes"]) >= 20
    r = p._core.route(int(pairs[0, 0]), int(pairs[0, 1]))
    assert r["nodes"][0] == pairs[0, 0] and r["nodes"][-1] == pairs[0, 1]
    bad = order.copy()
    bad[3] = bad[4]
    for arg in (bad, order[:-1], np.where(order == 0, sky.n_nodes, order)):
        with pytest.raises(InputError, match="node_order"):
            core(np.ascontiguousarray(arg))


def test_recorded_million_node_run_supports_the_claims() -> None:
    """docs/compose.md ("A city of a million nodes") and the README, measured, not re-run here:
    Porto tiled 4 x 4, a 10 s limit per request, every request routed with a proven gap."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    row = json.loads((root / "docs" / "city_scale" / "tiled_4x4_time_limit_10s.json").read_text())["rows"][0]
    e = row["exact"]
    assert row["nodes"] == 1_004_224 and row["label"] == "tiled 4x4" and row["time_limit_s"] == 10
    assert e["status"]["ok"] == row["requests"] == 20 and e["proven_optimal"] == 5
    doc = (root / "docs" / "compose.md").read_text()
    readme = (root / "README.md").read_text()
    gap = f"{100 * e['max_gap']:.2f} %"
    for text in (doc, readme):
        assert gap in text and f"{row['prepare_s']:.0f} s" in text
        assert f"peak {row['peak_rss_mb_after_prepare'] / 1000:.1f} GB" in text or \
            f"peaked at {row['peak_rss_mb_after_prepare'] / 1000:.1f} GB" in text
    assert f"{row['station_legs']:,}" in doc
    assert f"{row['networkx_dijkstra']['mean_ms'] / 1000:.2f} s a request" in doc


def test_recorded_chain_runs_support_the_claims() -> None:
    """docs/compose.md ("Pendant trees, U-turns and chains"), measured, not re-run here: the
    1,000 Porto answers are 0.2.0's, request by request, with none at a cap; side by side, the
    two builds give the same statuses and delivery times with fewer labels; the Copenhagen
    answers are the same; and the text quotes the recorded numbers."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    new = json.loads((d / "porto_1000_exact_chains.json").read_text())
    v020 = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    cmp = compare_answers(new, v020)
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert new["exact"]["status"]["label limit"] == 0 and new["exact"]["proven_optimal"] == 994
    assert f"{new['exact']['ms_per_request']:.0f} ms a request in the batch" in doc
    base = json.loads((d / "porto_72_paired_chains_base.json").read_text())
    this = json.loads((d / "porto_72_paired_chains_new.json").read_text())
    for kind in ("light", "heavy"):
        assert base[kind]["index"] == this[kind]["index"]
        assert base[kind]["status"] == this[kind]["status"]
        np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
        assert sum(this[kind]["labels"]) < sum(base[kind]["labels"])
        assert all(a <= b for a, b in zip(this[kind]["labels"], base[kind]["labels"]))
    for run, name in ((base, "`b402bf8`"), (this, "this version")):
        row = (f"| {name} | {run['prepare_s']:.2f} s | {run['light']['wall_s']:.2f} s | "
               f"{run['heavy']['wall_s']:.2f} s | {sum(run['light']['labels']):,} and "
               f"{sum(run['heavy']['labels']):,} |")
        assert row in doc, row
    cb = json.loads((d / "copenhagen_10000_paired_chains_base.json").read_text())
    cn = json.loads((d / "copenhagen_10000_paired_chains_new.json").read_text())
    cmp = compare_answers(cn, cb)
    assert cmp["compared"] == 10_000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert f"{cn['exact']['batch_s']:.1f} s against {cb['exact']['batch_s']:.1f} s" in doc
    prep = json.loads((d / "porto_prepare_alternating_contracted.json").read_text())["runs"]
    pn = [r["prepare_s"] for r in prep if r["build"] == "this version"]
    pb = [r["prepare_s"] for r in prep if r["build"] == "base"]
    assert len(pn) == len(pb) == 2 and max(pn) < min(pb)
    assert f"{min(pn):.2f}-{max(pn):.2f} s against {min(pb):.2f}-{max(pb):.2f} s" in doc


def test_recorded_radix_and_filter_runs_support_the_claims() -> None:
    """docs/compose.md ("A radix heap, local regions and a 16-bit dominance filter"), measured,
    not re-run here: the 1,000 Porto answers are 0.2.0's, request by request, with none at a
    cap; side by side the two builds give the same statuses, delivery times and label counts;
    the Copenhagen answers are the same; preparation is faster in every alternating run; and
    the text (and the scaling table) quotes the recorded numbers."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    new = json.loads((d / "porto_1000_exact_q16.json").read_text())
    v020 = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    cmp = compare_answers(new, v020)
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    ex = new["exact"]
    assert ex["status"]["label limit"] == 0 and ex["status"]["time limit"] == 0 and ex["proven_optimal"] == 994
    assert f"{ex['ms_per_request']:.0f} ms a request in the batch, mean {ex['mean_ms']:.0f} ms" in doc
    assert f"max {ex['max_ms'] / 1e3:.1f} s" in doc and f"| exact (before exact legs) | {ex['ms_per_request']:.0f} ms |" in readme
    assert f"networkx's Dijkstra {new['networkx_dijkstra']['mean_ms']:.0f} ms" in doc
    base = json.loads((d / "porto_72_paired_q16_base.json").read_text())
    this = json.loads((d / "porto_72_paired_q16_new.json").read_text())
    for kind in ("light", "heavy"):
        for field in ("index", "status", "labels"):
            assert base[kind][field] == this[kind][field], (kind, field)
        np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
    assert this["heavy"]["wall_s"] < base["heavy"]["wall_s"] and this["prepare_s"] < base["prepare_s"]
    for run, name in ((base, "`484a84f`"), (this, "this version")):
        row = (f"| {name} | {run['prepare_s']:.2f} s | {run['light']['wall_s']:.2f} s | "
               f"{run['heavy']['wall_s']:.2f} s | {sum(run['light']['labels']):,} and "
               f"{sum(run['heavy']['labels']):,} |")
        assert row in doc, row
    speedup = base["heavy"]["wall_s"] / this["heavy"]["wall_s"]
    assert f"heavy requests are {speedup:.2f}x faster" in doc and f"{speedup:.2f}x faster" in readme
    cb = json.loads((d / "copenhagen_10000_paired_q16_base.json").read_text())
    cn = json.loads((d / "copenhagen_10000_paired_q16_new.json").read_text())
    cmp = compare_answers(cn, cb)
    assert cmp["compared"] == 10_000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert f"{cn['exact']['batch_s']:.1f} s against {cb['exact']['batch_s']:.1f} s" in doc
    c2 = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    assert compare_answers(c2, cn)["time_differs"] == []
    assert f"{c2['exact']['batch_s']:.1f} s alone on 2 cores" in readme
    prep = json.loads((d / "porto_prepare_alternating_radix.json").read_text())["runs"]
    pn = [r["prepare_s"] for r in prep if r["build"] == "this version"]
    pb = [r["prepare_s"] for r in prep if r["build"] == "base"]
    assert len(pn) == len(pb) == 2 and max(pn) < min(pb)
    assert f"{min(pn):.2f}-{max(pn):.2f} s against {min(pb):.2f}-{max(pb):.2f} s" in doc
    # epsilon 0.01 with this version: every answer within its bound of the exact one, proven
    eps = json.loads((d / "porto_1000_epsilon_0.01_q16.json").read_text())
    a, b = np.array(eps["answers"]["total_time_s"]), np.array(new["answers"]["total_time_s"])
    ok = ~np.isnan(b)
    np.testing.assert_array_equal(np.isnan(a), ~ok)
    assert (a[ok] >= b[ok] * (1 - 1e-12)).all() and (a[ok] <= b[ok] * 1.01 * (1 + 1e-12)).all()
    assert eps["exact"]["max_gap"] <= 0.01 / 1.01 + 1e-12 and eps["exact"]["status"] == ex["status"]
    worst = float((a[ok] / b[ok] - 1).max())
    assert f"within {worst * 100:.2f} % of the exact" in doc
    assert f"| exact, `epsilon=0.01` | {eps['exact']['ms_per_request']:.0f} ms |" in readme
    rows = json.loads((d / "scaling.json").read_text())["rows"]
    assert [r["nodes"] for r in rows] == [4992, 9957, 19952, 39932, 62764]
    for r in rows:
        e = r["exact"]
        assert e["status"]["label limit"] == e["status"]["time limit"] == 0  # every one proven
        assert e["status"]["ok"] == e["proven_optimal"] and sum(e["status"].values()) == r["requests"]
        cells = f"| {e['ms_per_request']:.1f} ms | {e['mean_ms']:.1f} ms |" if r["nodes"] < 62764 else f"| {e['ms_per_request']:.1f} ms |"
        assert cells in doc, (r["nodes"], cells)


def test_recorded_million_node_run_with_this_version_supports_the_claims() -> None:
    """The million-node run again, with the radix heap and the 16-bit filter (docs/compose.md,
    the README): every request routed within its 10 s with a proven gap, more of them proven
    optimal than on 2026-12-14, and the text quotes the recorded numbers."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    row = json.loads((d / "tiled_4x4_time_limit_10s_q16.json").read_text())["rows"][0]
    before = json.loads((d / "tiled_4x4_time_limit_10s.json").read_text())["rows"][0]
    e = row["exact"]
    assert row["nodes"] == before["nodes"] == 1_004_224 and row["time_limit_s"] == 10
    assert e["status"]["ok"] == row["requests"] == 20 and e["max_gap"] < 0.01
    assert e["proven_optimal"] > before["exact"]["proven_optimal"]
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    for text in (doc, readme):
        assert f"{100 * e['max_gap']:.2f} %" in text and f"{row['prepare_s']:.0f} s" in text
        assert f"peak {row['peak_rss_mb_after_prepare'] / 1000:.1f} GB" in text or \
            f"peaked at {row['peak_rss_mb_after_prepare'] / 1000:.1f} GB" in text
        assert f"{e['proven_optimal']} proven optimal" in text
    assert f"({row['station_legs']:,} legs)" in doc
    assert f"{e['ms_per_request'] / 1000:.2f} s a request in the batch" in doc
    assert f"{row['networkx_dijkstra']['mean_ms'] / 1000:.2f} s a request in that run" in doc


def test_recorded_prefetch_runs_support_the_claims() -> None:
    """docs/compose.md (the prefetch, after "A radix heap ..."): two side-by-side pairs with the
    same answers and labels, the heavy requests faster in both, and the 1,000 Porto answers with
    it are 0.2.0's; the text quotes the recorded times."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    for k in ("", "2"):
        base = json.loads((d / f"porto_72_paired_prefetch_base{k}.json").read_text())
        this = json.loads((d / f"porto_72_paired_prefetch_new{k}.json").read_text())
        for kind in ("light", "heavy"):
            for field in ("index", "status", "labels"):
                assert base[kind][field] == this[kind][field], (k, kind, field)
            np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
        assert this["heavy"]["wall_s"] < base["heavy"]["wall_s"]
        assert f"{this['heavy']['wall_s']:.2f} s against {base['heavy']['wall_s']:.2f} s" in doc
        assert f"{this['light']['wall_s']:.2f} s against {base['light']['wall_s']:.2f} s" in doc
    run = json.loads((d / "porto_1000_exact_prefetch.json").read_text())
    cmp = compare_answers(run, json.loads((d / "porto_1000_answers_v0.2.0.json").read_text()))
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert run["exact"]["status"]["label limit"] == 0 and run["exact"]["proven_optimal"] == 994
    assert f"at {run['exact']['ms_per_request']:.1f} ms a request in the batch" in doc
    assert f"networkx's Dijkstra {run['networkx_dijkstra']['mean_ms']:.1f} ms" in doc


def test_recorded_exact_leg_runs_support_the_claims() -> None:
    """docs/compose.md ("Exact legs"), measured, not re-run here: all 10,000 Porto requests are
    proven (optimal or infeasible) with none at a cap, with the delivery times of the run before
    request by request and the one status that differs a request the run before left at its
    cap; the 1,000 are 0.2.0's; side by side the statuses and delivery times are the base's with
    fewer labels; the Copenhagen answers are the same; the scaling slopes and every number the
    text and the README quote are the recorded ones."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    new = json.loads((d / "porto_10000_exact_legs.json").read_text())
    old = json.loads((d / "porto_10000_answers_q16.json").read_text())
    cmp = compare_answers(new, old)
    assert cmp["compared"] == 10_000 and not cmp["time_differs"] and cmp["status_differs"] == [5567]
    assert old["answers"]["status"][5567] == 3 and old["answers"]["labels"][5567] > 5_000_000  # the cap
    assert new["answers"]["optimal"][5567] and new["answers"]["labels"][5567] == 4054
    ex = new["exact"]
    assert ex["status"]["label limit"] == 0 and ex["status"]["time limit"] == 0
    assert ex["proven_optimal"] == 9963 and ex["status"]["battery"] == 37 and ex["status"]["ok"] == 9963
    assert ex["max_gap"] == 0.0
    assert (f"read {ex['ms_per_request']:.1f} ms, a mean of {ex['mean_ms']:.1f} ms, p99 {ex['p99_ms']:.0f} ms "
            f"and max {ex['max_ms']:.0f} ms") in readme
    run2 = json.loads((d / "porto_10000_exact_legs_run2.json").read_text())
    cmp2 = compare_answers(run2, old)
    assert cmp2["compared"] == 10_000 and not cmp2["time_differs"] and cmp2["status_differs"] == [5567]
    assert run2["answers"]["labels"] == new["answers"]["labels"]
    e2 = run2["exact"]
    assert e2["proven_optimal"] == 9963 and e2["status"]["label limit"] == 0 and e2["mean_ms"] <= 40
    assert e2["p99_ms"] <= 500 and e2["max_ms"] <= 3000 and run2["prepare_s"] > 5
    row = (f"| exact legs, all 10,000 (the run before the lanes) | {e2['ms_per_request']:.1f} ms | {e2['mean_ms']:.1f} ms | "
           f"{e2['p50_ms']:.1f} ms | {e2['p99_ms']:.0f} ms | {e2['max_ms']:.0f} ms |")
    assert row in readme, row
    assert (f"{e2['ms_per_request']:.1f} ms a request in the batch (192 s in all), a mean of {e2['mean_ms']:.1f} ms"
            in doc)
    nx1, nx2 = new["networkx_dijkstra"]["mean_ms"], run2["networkx_dijkstra"]["mean_ms"]
    assert f"networkx's Dijkstra is {(nx1 / nx2 - 1) * 100:.0f} % faster in that run" in doc
    assert (f"{ex['ms_per_request']:.1f} ms a request in the batch (214 s in all), a mean of "
            f"{ex['mean_ms']:.1f} ms") in doc
    assert f"p99 {ex['p99_ms']:.0f} ms, max {ex['max_ms']:.0f} ms" in doc
    assert f"preparation {new['prepare_s']:.1f} s, peak memory {new['peak_rss_mb_after_prepare']:.0f} MB" in doc
    assert ex["p99_ms"] <= 500 and ex["max_ms"] <= 3000 and ex["ms_per_request"] <= 40 and ex["mean_ms"] > 40
    assert new["prepare_s"] > 5
    one = json.loads((d / "porto_1000_exact_legs.json").read_text())
    v020 = json.loads((d / "porto_1000_answers_v0.2.0.json").read_text())
    cmp = compare_answers(one, v020)
    assert cmp["compared"] == 1000 and not cmp["status_differs"] and not cmp["time_differs"]
    e1 = one["exact"]
    assert f"| exact, the first 1,000 | {e1['ms_per_request']:.1f} ms | {e1['mean_ms']:.1f} ms |" in readme
    base = json.loads((d / "porto_72_paired_legs_base.json").read_text())
    this = json.loads((d / "porto_72_paired_legs_new.json").read_text())
    for kind in ("light", "heavy"):
        for field in ("index", "status"):
            assert base[kind][field] == this[kind][field], (kind, field)
        np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
        assert sum(this[kind]["labels"]) < sum(base[kind]["labels"])
    for run, name in ((base, "`d86cd65`"), (this, "exact legs")):
        row = (f"| {name} | {run['prepare_s']:.2f} s | {run['light']['wall_s']:.2f} s | "
               f"{run['heavy']['wall_s']:.2f} s | {sum(run['light']['labels']):,} and "
               f"{sum(run['heavy']['labels']):,} |")
        assert row in doc, row
    speedup = base["heavy"]["wall_s"] / this["heavy"]["wall_s"]
    fewer = sum(base["heavy"]["labels"]) / sum(this["heavy"]["labels"])
    assert f"{fewer:.0f}x fewer labels and are {speedup:.2f}x faster" in doc
    assert f"{speedup:.2f}x faster" in readme and f"{fewer:.0f}x fewer labels" in readme
    rows = json.loads((d / "scaling_legs.json").read_text())["rows"]
    n = np.log([r["nodes"] for r in rows])
    for key, text in (("mean_ms", "the mean grows as nodes^"), ("p99_ms", "the p99 as nodes^")):
        slope = np.polyfit(n, np.log([r["exact"][key] for r in rows]), 1)[0]
        assert f"{text}{slope:.2f}" in doc, (key, slope)
    slope = np.polyfit(n, np.log([r["networkx_dijkstra"]["mean_ms"] for r in rows]), 1)[0]
    assert f"against nodes^{slope:.2f} for networkx's Dijkstra in the same run (1.26" in doc
    assert all(r["exact"]["mean_ms"] < r["networkx_dijkstra"]["mean_ms"] for r in rows[1:])
    assert rows[0]["exact"]["mean_ms"] > rows[0]["networkx_dijkstra"]["mean_ms"]
    cph = json.loads((d / "copenhagen_10000_exact_legs.json").read_text())
    c16 = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    cmp = compare_answers(cph, c16)
    assert cmp["compared"] == 10_000 and not cmp["status_differs"] and not cmp["time_differs"]
    assert f"in {cph['exact']['batch_s']:.1f} s (5.5 s in a second run) against {c16['exact']['batch_s']:.1f} s" in doc
    c2 = json.loads((d / "copenhagen_10000_exact_legs_run2.json").read_text())
    assert compare_answers(c2, c16)["time_differs"] == [] and f"_run2.json`: {c2['exact']['batch_s']:.1f} s)" in doc


def test_recorded_million_node_run_with_exact_legs_supports_the_claims() -> None:
    """docs/compose.md ("Exact legs"): Porto tiled 4 x 4 with a 10 s limit, every request
    proven optimal; the text and the README quote the recorded numbers."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    row = json.loads((root / "docs" / "city_scale" / "tiled_4x4_legs.json").read_text())["rows"][0]
    ex = row["exact"]
    assert row["nodes"] == 1_004_224 and row["time_limit_s"] == 10
    assert ex["proven_optimal"] == 20 and ex["status"]["ok"] == 20 and ex["max_gap"] == 0.0
    for text in (doc, readme):
        assert f"{ex['ms_per_request']:.0f} ms a request in the batch" in text
        assert f"max {ex['max_ms'] / 1e3:.1f} s" in text
        assert f"{row['networkx_dijkstra']['mean_ms'] / 1e3:.2f} s" in text
        assert f"{row['prepare_s']:.0f} s" in text and f"{ex['peak_rss_mb'] / 1000:.1f} GB over the run" in text
    assert f"at {row['peak_rss_mb_after_prepare'] / 1000:.1f} GB after it" in doc
    assert f"a mean of {ex['mean_ms']:.0f} ms, p50 {ex['p50_ms']:.0f} ms" in doc
    assert f"{row['station_legs']:,} legs" in doc and f"labels p50 {ex['labels_p50']:,.0f}" in doc


def test_recorded_lane_runs_support_the_claims() -> None:
    """docs/compose.md ("Lanes"), measured, not re-run here: with the searches over several lanes
    the 10,000 Porto requests keep every delivery time, the one differing status and every label
    count of the runs before, request by request, and Copenhagen's 10,000 their answers and labels;
    the paired runs keep the base's statuses, delivery times and labels; every number the text,
    its targets table and the README quote is the recorded one, and the table's verdicts follow
    from them."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    new = json.loads((d / "porto_10000_lanes.json").read_text())
    old = json.loads((d / "porto_10000_answers_q16.json").read_text())
    before = json.loads((d / "porto_10000_exact_legs_run2.json").read_text())
    cmp = compare_answers(new, old)
    assert cmp["compared"] == 10_000 and not cmp["time_differs"] and cmp["status_differs"] == [5567]
    assert new["answers"]["labels"] == before["answers"]["labels"]
    ex = new["exact"]
    assert ex["status"]["label limit"] == 0 and ex["status"]["time limit"] == 0 and ex["max_gap"] == 0.0
    assert ex["proven_optimal"] == 9963 and ex["status"]["battery"] == 37
    row = (f"| exact, all 10,000 seeded requests | {ex['ms_per_request']:.1f} ms | {ex['mean_ms']:.1f} ms | "
           f"{ex['p50_ms']:.1f} ms | {ex['p99_ms']:.0f} ms | {ex['max_ms']:.0f} ms |")
    assert row in readme, row
    assert (f"{ex['ms_per_request']:.1f} ms a request in the batch, a mean of {ex['mean_ms']:.1f} ms, p50 "
            f"{ex['p50_ms']:.1f} ms, p99 {ex['p99_ms']:.0f} ms, max {ex['max_ms']:.0f} ms") in doc
    nx = new["networkx_dijkstra"]["mean_ms"]
    assert f"preparation {new['prepare_s']:.2f} s; networkx's Dijkstra {nx:.1f} ms" in doc
    assert f"{new['prepare_s']:.2f} s in the 10,000-request run" in doc
    assert f"peak memory {new['peak_rss_mb_after_prepare']:.0f} MB" in doc
    assert f"networkx's Dijkstra 8 % slower ({nx:.1f} ms)" in readme
    assert round((nx / before["networkx_dijkstra"]["mean_ms"] - 1) * 100) == 8
    # the verdicts: p99 and max held, the mean not in this run, the preparation just above 5 s
    assert ex["p99_ms"] <= 500 and ex["max_ms"] <= 3000 and ex["mean_ms"] > 40 and new["prepare_s"] > 5
    again = json.loads((d / "porto_10000_lanes_run2.json").read_text())
    cmp = compare_answers(again, old)
    assert not cmp["time_differs"] and cmp["status_differs"] == [5567]
    assert again["answers"]["labels"] == before["answers"]["labels"]
    e3, nx3 = again["exact"], again["networkx_dijkstra"]["mean_ms"]
    assert e3["proven_optimal"] == 9963 and e3["status"]["label limit"] == 0 and e3["max_gap"] == 0.0
    assert (f"networkx's Dijkstra {nx3:.1f} ms): the same answers and labels; {e3['ms_per_request']:.1f} ms a "
            f"request in the batch, a mean of {e3['mean_ms']:.1f} ms, p99 {e3['p99_ms']:.0f} ms, max "
            f"{e3['max_ms']:.0f} ms; preparation {again['prepare_s']:.2f} s, the process at "
            f"{again['peak_rss_mb_after_prepare']:.0f} MB after it") in doc
    assert (f"| Porto mean | 40 ms | {ex['mean_ms']:.1f} and {e3['mean_ms']:.1f} ms per request in these runs "
            f"({ex['ms_per_request']:.1f} and {e3['ms_per_request']:.1f} ms a request in the batch), with "
            f"networkx's Dijkstra at {nx:.1f} and {nx3:.1f} ms") in doc
    assert ex["mean_ms"] > 40 and e3["mean_ms"] > 40 and e3["p99_ms"] <= 500 and e3["max_ms"] <= 3000
    assert f"| Porto p99 | 500 ms | {ex['p99_ms']:.0f} and {e3['p99_ms']:.0f} ms | yes |" in doc
    assert f"| Porto slowest | 3 s | {ex['max_ms']:.0f} and {e3['max_ms']:.0f} ms | yes |" in doc
    assert again["prepare_s"] <= 5 and f"{new['prepare_s']:.2f} and {again['prepare_s']:.2f} s in the 10,000-request runs" in doc
    # every class of request slower than the run before by the range quoted
    e_new, e_old = np.array(new["answers"]["elapsed_s"]), np.array(before["answers"]["elapsed_s"])
    labels = np.array(new["answers"]["labels"])
    ratios = [e_new[m].sum() / e_old[m].sum()
              for m in ((labels < 1000), (labels >= 1000) & (labels < 10_000),
                        (labels >= 10_000) & (labels < 100_000), labels >= 100_000)]
    assert f"{(min(ratios) - 1) * 100:.0f}-{(max(ratios) - 1) * 100:.0f} % slower" in doc
    dropped = json.loads((d / "porto_10000_time_lane_67ca086.json").read_text())
    cmp = compare_answers(dropped, old)
    assert not cmp["time_differs"] and cmp["status_differs"] == [5567]
    assert dropped["exact"]["mean_ms"] > ex["mean_ms"]
    assert (f"Porto's mean went to {dropped['exact']['mean_ms']:.1f} ms (networkx's Dijkstra "
            f"{dropped['networkx_dijkstra']['mean_ms']:.1f} ms in that run)") in doc
    c_old = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    c_before = json.loads((d / "copenhagen_10000_exact_legs_run2.json").read_text())
    batch = []
    for name in ("copenhagen_10000_lanes.json", "copenhagen_10000_lanes_run2.json"):
        c = json.loads((d / name).read_text())
        cmp = compare_answers(c, c_old)
        assert cmp["compared"] == 10_000 and not cmp["time_differs"] and not cmp["status_differs"]
        assert c["answers"]["labels"] == c_before["answers"]["labels"]
        assert c["exact"]["proven_optimal"] == 10_000
        batch.append(c["exact"]["batch_s"])
    assert f"{batch[0]:.2f} s and {batch[1]:.2f} s, against {c_before['exact']['batch_s']:.2f} s" in doc
    assert f"| Copenhagen, 10,000 requests | 2 s | {min(batch):.2f}-{max(batch):.2f} s | no |" in doc
    assert min(batch) > 2
    for run in ("", "_run2"):
        base = json.loads((d / f"porto_72_paired_lanes_base{run}.json").read_text())
        this = json.loads((d / f"porto_72_paired_lanes_new{run}.json").read_text())
        for kind in ("light", "heavy"):
            for field in ("index", "status", "labels"):
                assert base[kind][field] == this[kind][field], (run, kind, field)
            np.testing.assert_array_equal(base[kind]["total_time_s"], this[kind]["total_time_s"])
        assert this["prepare_s"] < base["prepare_s"]
        label = "run 1" if not run else "run 2"
        assert (f"| `4f518bc`, {label} | {base['prepare_s']:.2f} s | {base['light']['wall_s']:.2f} s | "
                f"{base['heavy']['wall_s']:.2f} s |") in doc
        assert (f"| this version, {label} | {this['prepare_s']:.2f} s | {this['light']['wall_s']:.2f} s | "
                f"{this['heavy']['wall_s']:.2f} s |") in doc


def test_recorded_lagrange_runs_support_the_claims() -> None:
    """docs/compose.md ("Lagrangian bounds"), measured, not re-run here: with the Lagrangian
    bounds the 10,000 Porto requests keep every delivery time and the one differing status, with
    fewer labels; Copenhagen's 10,000 keep every answer; every number the text, its targets table
    and the README quote is the recorded one, and the verdicts follow from them."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    new = json.loads((d / "porto_10000_lagrange.json").read_text())
    old = json.loads((d / "porto_10000_answers_q16.json").read_text())
    lanes = json.loads((d / "porto_10000_lanes_run2.json").read_text())
    cmp = compare_answers(new, old)
    assert cmp["compared"] == 10_000 and not cmp["time_differs"] and cmp["status_differs"] == [5567]
    ex = new["exact"]
    assert ex["status"]["label limit"] == 0 and ex["status"]["time limit"] == 0 and ex["max_gap"] == 0.0
    assert ex["proven_optimal"] == 9963 and ex["status"]["battery"] == 37
    labels, before = sum(new["answers"]["labels"]), sum(lanes["answers"]["labels"])
    assert (labels, before) == (53_125_508, 65_212_517) and f"{labels:,}" in doc and f"{before:,}" in doc
    assert round((1 - labels / before) * 100) == 19 and "19 % fewer labels" in readme
    row = (f"| exact with the Lagrangian bounds, all 10,000 seeded requests | {ex['ms_per_request']:.1f} ms | "
           f"{ex['mean_ms']:.1f} ms | {ex['p50_ms']:.1f} ms | {ex['p99_ms']:.0f} ms | {ex['max_ms']:.0f} ms |")
    assert row in readme, row
    nx = new["networkx_dijkstra"]["mean_ms"]
    assert (f"mean {ex['mean_ms']:.1f} ms, p99 {ex['p99_ms']:.0f} ms, max {ex['max_ms']:.0f} ms, "
            f"{ex['ms_per_request']:.1f} ms a request in the batch, with networkx at {nx:.1f} ms") in doc
    assert f"Preparation took {new['prepare_s']:.2f} s, with {new['peak_rss_mb_after_prepare']:.0f} MB peak" in doc
    assert f"| Porto mean | 40 ms | {ex['mean_ms']:.1f} ms (networkx's Dijkstra {nx:.1f} ms in the same run) | yes |" in doc
    assert f"| Porto p99 | 500 ms | {ex['p99_ms']:.0f} ms | yes |" in doc
    assert f"| Porto slowest | 3 s | {ex['max_ms']:.0f} ms | yes |" in doc
    assert f"| Porto preparation | 5 s | {new['prepare_s']:.2f} s in this run" in doc
    # the verdicts: mean, p99 and max held; the preparation not in this run
    assert ex["mean_ms"] <= 40 and ex["p99_ms"] <= 500 and ex["max_ms"] <= 3000 and new["prepare_s"] > 5
    # Copenhagen: two runs, every answer the same, the 2 s target not met
    ref = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    runs = [json.loads((d / f"copenhagen_10000_lagrange{s}.json").read_text()) for s in ("", "_run2")]
    for r in runs:
        c = compare_answers(r, ref)
        assert c["compared"] == 10_000 and not c["time_differs"] and not c["status_differs"]
        assert r["exact"]["proven_optimal"] == 10_000 and sum(r["answers"]["labels"]) == 2_189_170
        assert r["exact"]["batch_s"] > 2
    old_labels = sum(json.loads((d / "copenhagen_10000_lanes_run2.json").read_text())["answers"]["labels"])
    assert old_labels == 10_463_795 and "10,463,795 labels became 2,189,170" in doc
    b = [f"{r['exact']['batch_s']:.2f}" for r in runs]
    n = [f"{r['networkx_dijkstra']['mean_ms']:.2f}" for r in runs]
    assert f"2 s | {b[0]} and {b[1]} s (4.12-4.48 s before)" in doc
    assert f"take {b[0]} and {b[1]} s in all" in readme and f"{n[0]} and {n[1]} ms a request" in readme
    assert f"{b[0]} and {b[1]} s in all, a mean of" in doc and f"Dijkstra took {n[0]} and {n[1]} ms" in doc


def test_recorded_leg_cache_runs_support_the_claims() -> None:
    """docs/compose.md ("The leg cache"), measured, not re-run here: with the leg cache and one
    core call per batch, Porto's 10,000 keep every delivery time, the one differing status and
    every label count of the Lagrangian run (with the pendant trees left out, all but request
    9394's); Copenhagen's 10,000 keep every answer and label; the README's row, the text and the
    targets table quote the recorded numbers, and the verdicts follow from them."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"
    doc = " ".join((root / "docs" / "compose.md").read_text().split())
    readme = " ".join((root / "README.md").read_text().split())
    old = json.loads((d / "porto_10000_answers_q16.json").read_text())
    lag = json.loads((d / "porto_10000_lagrange.json").read_text())
    runs = {name: json.loads((d / f"porto_10000_{name}.json").read_text())
            for name in ("onecall", "leg_cache", "binary_heap", "pendant")}
    for name, run in runs.items():
        cmp = compare_answers(run, old)
        assert cmp["compared"] == 10_000 and not cmp["time_differs"] and cmp["status_differs"] == [5567], name
        changed = [k for k, (a, b) in enumerate(zip(run["answers"]["labels"], lag["answers"]["labels"])) if a != b]
        assert changed == ([9394] if name == "pendant" else []), name
        ex = run["exact"]
        assert ex["proven_optimal"] == 9963 and ex["status"]["battery"] == 37 and ex["status"]["label limit"] == 0
        nx = run["networkx_dijkstra"]["mean_ms"]
        assert (f"mean {ex['mean_ms']:.1f} ms, p99 {ex['p99_ms']:.0f} ms, max {ex['max_ms']:.0f} ms, "
                f"{ex['ms_per_request']:.1f} ms a request in the batch, with networkx at {nx:.1f} ms; "
                f"preparation {run['prepare_s']:.2f} s") in doc, name
    new = runs["pendant"]
    assert new["answers"]["labels"][9394] - lag["answers"]["labels"][9394] == 134 and "134 more" in doc
    ex, nx = new["exact"], new["networkx_dijkstra"]["mean_ms"]
    row = (f"| exact with the leg cache and one call per batch, all 10,000 seeded requests | {ex['ms_per_request']:.1f} ms | "
           f"{ex['mean_ms']:.1f} ms | {ex['p50_ms']:.1f} ms | {ex['p99_ms']:.0f} ms | {ex['max_ms']:.0f} ms |")
    assert row in readme, row
    assert f"| Porto mean | 40 ms | {ex['mean_ms']:.1f} ms (networkx's Dijkstra {nx:.1f} ms in the same run) | yes |" in doc
    assert f"| Porto p99 | 500 ms | {ex['p99_ms']:.0f} ms | yes |" in doc
    assert f"| Porto slowest | 3 s | {ex['max_ms']:.0f} ms | yes |" in doc
    assert f"| Porto preparation | 5 s | {new['prepare_s']:.2f} s in this run" in doc
    assert f"the preparation took {new['prepare_s']:.2f} s: every Porto target of issue 12 held in that run" in readme
    # the verdicts: in the last run every Porto target held; the preparation did not in the three before
    assert ex["mean_ms"] <= 40 and ex["p99_ms"] <= 500 and ex["max_ms"] <= 3000 and new["prepare_s"] <= 5
    assert all(runs[k]["prepare_s"] > 5 for k in ("onecall", "leg_cache", "binary_heap"))
    # Copenhagen: every answer and label the same, the 2 s target not met
    ref = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    cph = [json.loads((d / f"copenhagen_10000_{s}.json").read_text())
           for s in ("onecall", "binary_heap", "binary_heap_run2", "pendant", "pendant_run2")]
    for r in cph:
        c = compare_answers(r, ref)
        assert c["compared"] == 10_000 and not c["time_differs"] and not c["status_differs"]
        assert r["exact"]["proven_optimal"] == 10_000 and sum(r["answers"]["labels"]) == 2_189_170
        assert r["exact"]["batch_s"] > 2
    a, b = cph[3]["exact"]["batch_s"], cph[4]["exact"]["batch_s"]
    assert f"| Copenhagen, 10,000 requests | 2 s | {a:.2f} and {b:.2f} s (networkx" in doc


def test_recorded_shared_search_runs_support_the_claims() -> None:
    """docs/compose.md ("The target's travel time in the Lagrangian lanes' search"), measured,
    not re-run here: Porto's 10,000 keep every delivery time, the one differing status and every
    label of the pendant run; Copenhagen's 10,000 keep every answer and label; the targets table,
    the README and the changelog quote the recorded numbers, and the verdicts follow from them."""
    import json
    from pathlib import Path

    from sdaas_fast.experiments.city_scale import compare_answers

    root = Path(__file__).resolve().parents[1]
    d = root / "docs" / "city_scale"

    def flat(p: Path) -> str:
        return " ".join(p.read_text().split())

    doc, readme, changes = flat(root / "docs" / "compose.md"), flat(root / "README.md"), flat(root / "CHANGELOG.md")
    old = json.loads((d / "porto_10000_answers_q16.json").read_text())
    pendant = json.loads((d / "porto_10000_pendant.json").read_text())
    porto = {name: json.loads((d / f"porto_10000_{name}.json").read_text())
             for name in ("shared_queue", "shared", "shared_run2", "shared_run3")}
    for name, run in porto.items():
        cmp = compare_answers(run, old)
        assert cmp["compared"] == 10_000 and not cmp["time_differs"] and cmp["status_differs"] == [5567], name
        assert run["answers"]["labels"] == pendant["answers"]["labels"], name
        ex = run["exact"]
        assert ex["proven_optimal"] == 9963 and ex["status"]["battery"] == 37 and ex["status"]["label limit"] == 0
        assert ex["mean_ms"] <= 40 and ex["p99_ms"] <= 500 and ex["max_ms"] <= 3000, name
    q, a, b = porto["shared_queue"], porto["shared"], porto["shared_run2"]
    # the targets table quotes the runs
    def nx(r: dict) -> str:
        return f"{r['networkx_dijkstra']['mean_ms']:.1f}"
    assert (f"| Porto mean | 40 ms | {q['exact']['mean_ms']:.1f} ms at `54be26a` (networkx's Dijkstra {nx(q)} ms in "
            f"the same run); {a['exact']['mean_ms']:.1f} and {b['exact']['mean_ms']:.1f} ms at `6be82cd` "
            f"({nx(a)} and {nx(b)} ms) | yes |") in doc
    assert (f"| Porto p99 | 500 ms | {q['exact']['p99_ms']:.0f} ms; {a['exact']['p99_ms']:.0f} and "
            f"{b['exact']['p99_ms']:.0f} ms | yes |") in doc
    assert (f"| Porto slowest | 3 s | {q['exact']['max_ms']:.0f} ms; {a['exact']['max_ms']:.0f} and "
            f"{b['exact']['max_ms']:.0f} ms | yes |") in doc
    assert (f"| Porto preparation | 5 s | {q['prepare_s']:.2f} s at `54be26a`, peak memory "
            f"{q['peak_rss_mb_after_prepare']:.0f} MB after it and {q['exact']['peak_rss_mb']:.0f} MB over the run; "
            f"{a['prepare_s']:.2f} and {b['prepare_s']:.2f} s at `6be82cd`") in doc
    # the verdict on the preparation: held at 54be26a, not in the slow spell
    c = porto["shared_run3"]
    assert q["prepare_s"] <= 5 and a["prepare_s"] > 5 and b["prepare_s"] > 5 and c["prepare_s"] > 5
    assert (f"networkx's Dijkstra {nx(c)} ms a request): mean {c['exact']['mean_ms']:.1f} ms, p99 "
            f"{c['exact']['p99_ms']:.0f} ms, max {c['exact']['max_ms']:.0f} ms, every answer the same, and the "
            f"preparation {c['prepare_s']:.2f} s") in doc
    assert f"({c['prepare_s']:.2f} s in a third run)" in readme
    ex = a["exact"]
    row = (f"| exact with the target's shared search, all 10,000 seeded requests (a slower spell) | "
           f"{ex['ms_per_request']:.1f} ms | {ex['mean_ms']:.1f} ms | {ex['p50_ms']:.1f} ms | {ex['p99_ms']:.0f} ms | "
           f"{ex['max_ms']:.0f} ms |")
    assert row in readme, row
    assert (f"took {a['prepare_s']:.2f} and {b['prepare_s']:.2f} s ({porto['shared_run3']['prepare_s']:.2f} s in a "
            f"third run) against {q['prepare_s']:.2f} s at `54be26a`") in readme
    # Copenhagen: every answer and label the same, under 2 s at both commits, the build before over it
    ref = json.loads((d / "copenhagen_10000_exact_q16.json").read_text())
    cph = {s: json.loads((d / f"copenhagen_10000_{s}.json").read_text())
           for s in ("shared_queue", "shared_queue_run2", "shared", "shared_run2", "base_8dd1510",
                     "base_8dd1510_run2")}
    for s, r in cph.items():
        c = compare_answers(r, ref)
        assert c["compared"] == 10_000 and not c["time_differs"] and not c["status_differs"], s
        assert r["exact"]["proven_optimal"] == 10_000 and sum(r["answers"]["labels"]) == 2_189_170, s
        assert (r["exact"]["batch_s"] <= 2) == (not s.startswith("base")), s
    t = {s: f"{r['exact']['batch_s']:.2f}" for s, r in cph.items()}
    assert (f"| Copenhagen, 10,000 requests | 2 s | {t['shared_queue']} and {t['shared_queue_run2']} s at `54be26a`; "
            f"{t['shared']} and {t['shared_run2']} s at `6be82cd`") in doc
    assert f"`8dd1510` in the same session {t['base_8dd1510']} and {t['base_8dd1510_run2']} s" in doc
    assert f"Copenhagen's 10,000 take {t['shared']} and {t['shared_run2']} s in all" in readme
    assert f"Copenhagen's 10,000: {t['shared']} and {t['shared_run2']} s ({t['shared_queue']} and" in changes
    # the A/B files: the same labels and answers in every round of both builds
    for f in sorted(d.glob("*_ab_*.json")) + sorted(d.glob("*_paired_8dd1510*.json")) + sorted(d.glob("*_paired_d8e9482*.json")):
        r = json.loads(f.read_text())
        assert r["rounds_agree"] and r["labels"] == (2_189_170 if r["network"].startswith("copenhagen") else 10_815_439), f
