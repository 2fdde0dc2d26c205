"""Scenario sweeps on the local executor (threads, no Dask), the grid's checks, the GRID.toml
file, the sweep and route-batch commands, and pickle round trips of every value type."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast.routing import Planner, RouteBatch, Stations, clear_planner_cache, planner_cache_info
from sdaas_fast.scenarios import build_grid, load_grid, read_requests

pd = pytest.importorskip("pandas", reason="sweeps return pandas DataFrames: pip install 'sdaas-fast[distributed]'")

ROOT = Path(__file__).resolve().parents[1]
WINDS = [{"kind": "paper"}, {"kind": "field", "speed_mps": 8, "from_bearing_deg": 270}, "calm"]


@pytest.fixture(scope="module")
def sky() -> sf.Skyway:
    return sf.datasets.resolve("copenhagen")


@pytest.fixture(scope="module")
def frame(sky: sf.Skyway):  # type: ignore[no-untyped-def]
    return sf.sweep(sky, seeds=[0, 1], modes=["adaptive", "fixed"], objectives=["energy", "reserve"], wind=WINDS,
                    swarms=[None, {"name": "loaded", "payload_kg": 0.6, "battery_level": [1, 1, .8, .9, 1],
                                   "reserve": 0.1}])


# ----------------------------------------------------------------------------- the grid
def test_grid_is_the_cartesian_product_in_order(sky: sf.Skyway, frame) -> None:  # type: ignore[no-untyped-def]
    assert len(frame) == 3 * 2 * 2 * 2 * 2
    assert frame["scenario"].tolist() == list(range(48))
    first = frame.iloc[:4]
    assert first["mode"].tolist() == ["adaptive", "adaptive", "fixed", "fixed"]
    assert first["objective"].tolist() == ["energy", "reserve", "energy", "reserve"]
    assert (frame["wind_kind"].iloc[:16] == "paper").all() and (frame["wind_kind"].iloc[32:] == "calm").all()
    assert frame["swarm"].iloc[4] == "loaded" and frame["seed"].iloc[8] == 1
    assert frame.loc[frame["wind_kind"] == "field", "wind_speed_mps"].eq(8).all()
    assert frame.loc[frame["wind_kind"] == "paper", "wind_speed_mps"].isna().all()
    assert (frame["network"] == "copenhagen-2732").all()


def test_a_row_is_the_selection_it_describes(sky: sf.Skyway, frame) -> None:  # type: ignore[no-untyped-def]
    swarm = sf.Swarm(payload_kg=0.6, battery_level=[1, 1, .8, .9, 1], reserve=0.1)
    for i in (6, 22, 13):
        row = frame.iloc[i]
        w = sky.paper_wind(seed=int(row["seed"])) if row["wind_kind"] == "paper" else sky.field_wind(
            speed_mps=8, from_bearing_deg=270, seed=int(row["seed"]))
        r = sf.select(w, mode=row["mode"], objective=row["objective"],
                      swarm=swarm if row["swarm"] == "loaded" else None)
        c = r.counts()
        assert (row["selected"], row["battery"], row["unsafe_wind"], row["services"]) == (
            c["selected"], c["battery"], c["unsafe wind"], c["total"])
        # the aggregate's total, in the documented summation order; numpy's pairwise sum to 1e-12
        assert row["energy_total_j"] == sf.selection.ordered_energy_sum(r.energy_j, r.selected)
        assert row["energy_total_j"] == pytest.approx(r.total_energy_j(), rel=1e-12)
        assert row["worst_fraction_max"] == r.worst_fraction[r.selected].max()
        assert row["min_reserve_min_j"] == r.min_reserve_j[r.selected].min()
        names, counts = np.unique(r.formation_names[r.selected], return_counts=True)
        for name in r.formations:
            assert row[f"formation_{name}"] == dict(zip(names, counts, strict=True)).get(name, 0)
        if row["mode"] == "fixed":
            assert row["fixed_formation"] == r.fixed_formation_name
            assert row["fixed_wind_speed_mps"] == r.fixed_wind_speed
            assert row["fixed_wind_dir"] == r.directions[r.fixed_wind_dir]
        else:
            assert pd.isna(row["fixed_formation"]) and np.isnan(row["fixed_wind_speed_mps"])


def test_calm_rows_have_no_wind(frame) -> None:  # type: ignore[no-untyped-def]
    calm = frame[frame["wind_kind"] == "calm"]
    assert (calm["wind_mean_mps"] == 0).all() and (calm["unsafe_wind"] == 0).all()


def test_rows_are_the_same_whatever_the_local_executor(sky: sf.Skyway, frame) -> None:  # type: ignore[no-untyped-def]
    kw = dict(seeds=[0, 1], modes=["adaptive", "fixed"], objectives=["energy", "reserve"], wind=WINDS,
              swarms=[None, {"name": "loaded", "payload_kg": 0.6, "battery_level": [1, 1, .8, .9, 1], "reserve": 0.1}])
    pd.testing.assert_frame_equal(sf.sweep(sky, **kw, workers=1), frame)
    pd.testing.assert_frame_equal(sf.sweep(sky, **kw, workers=2, chunk_size=5), frame)


def test_routing_sweep_rows(sky: sf.Skyway) -> None:
    st = Stations.random(sky, seed=3)
    df = sf.sweep(sky, seeds=[0], modes=["adaptive", "fixed"], requests=6, requests_seed=1, stations=st)
    assert df["route_requests"].tolist() == [6, 6]
    src, tgt = sf.scenarios.random_requests(sky.n_nodes, 6, 1)
    assert (src != tgt).all()
    for k, mode in enumerate(("adaptive", "fixed")):
        b = Planner(sky, wind=sky.paper_wind(seed=0).wind, stations=st, mode=mode).route_many(
            np.stack([src, tgt], 1), by_index=True, full=False)
        ok = b.status == 0
        row = df.iloc[k]
        assert row["route_served"] == ok.sum() and row["route_served_share"] == ok.mean()
        assert row["route_time_mean_s"] == pytest.approx(b.total_time_s[ok].mean(), rel=1e-12)
        assert row["route_time_median_s"] == np.median(b.total_time_s[ok])
        assert row["route_stops_mean"] == b.n_stops[ok].mean()
        assert row["route_optimal"] == b.optimal[ok].sum()
        assert row["route_stations"] == f"{st.n_stations} stations"


def test_routing_sweep_with_node_pairs(sky: sf.Skyway) -> None:
    pairs = [(sky.node_id(0), sky.node_id(100)), (sky.node_id(5), sky.node_id(50))]
    df = sf.sweep(sky, requests=pairs, stations={"share": 0.1, "pads": 2, "seed": 0})
    assert df["route_requests"].tolist() == [2]


# ----------------------------------------------------------------------------- checks before work
def _calls() -> tuple[list[int], object]:
    seen: list[int] = []
    return seen, seen.append


@pytest.mark.parametrize(("kw", "index", "arg", "words"), [
    ({"modes": ["adaptive", "sideways"]}, 1, "modes", "mode"),
    ({"wind": [{"kind": "paper"}, {"kind": "field", "speed_mps": -3, "from_bearing_deg": 0}]}, 2, "wind", "speed_mps"),
    ({"swarms": [None, sf.Swarm(n_drones=4)]}, 1, "swarms", "4 drones"),
    ({"swarms": [{"name": "x", "payload": 1}]}, 0, "swarms", "payload"),
    ({"wind": ["paper", {"kind": "hurricane"}]}, 2, "wind", "hurricane"),
    ({"wind": [{"kind": "field", "speed_mps": 3}]}, 0, "wind", "from_bearing_deg"),
    ({"seeds": [0, -1]}, 1, "seeds", "seed"),
    ({"objectives": ["energy", "speed"]}, 1, "objectives", "objective"),
    ({"wind_scalings": ["cubic"]}, 0, "wind_scalings", "wind_scaling"),
    ({"wind": [{"kind": "paper", "weights": [1, 2]}]}, 0, "wind", "weights"),
    ({"wind": ["skyway"]}, 0, "wind", "carries no wind"),
])
def test_a_bad_scenario_is_named_before_any_work(sky: sf.Skyway, kw: dict, index: int, arg: str, words: str) -> None:  # type: ignore[type-arg]
    base = {"seeds": [0, 1]}
    seen, tick = _calls()
    with pytest.raises(sf.InputError) as e:
        sf.sweep(sky, **{**base, **kw}, progress=tick)  # type: ignore[arg-type]
    assert e.value.index == index and e.value.arg == arg, (e.value.index, e.value.arg, str(e.value))
    assert str(e.value).startswith(f"scenario {index} (") and words in str(e.value)
    assert seen == []


def test_other_bad_arguments(sky: sf.Skyway) -> None:
    with pytest.raises(sf.InputError, match="requests"):
        sf.sweep(sky, requests=0)
    with pytest.raises(sf.InputError, match=r"requests\[1\]"):
        sf.sweep(sky, requests=[(sky.node_id(0), sky.node_id(1)), (sky.node_id(0), "nowhere")])
    with pytest.raises(sf.InputError, match="stations"):
        sf.sweep(sky, stations={"share": 0.1})
    with pytest.raises(sf.InputError, match="unknown key"):
        sf.sweep(sky, requests=2, stations={"shares": 0.1})
    with pytest.raises(sf.InputError, match="workers"):
        sf.sweep(sky, workers=0)
    with pytest.raises(sf.InputError, match="chunk_size"):
        sf.sweep(sky, chunk_size=0)
    with pytest.raises(sf.InputError, match="out"):
        sf.sweep(sky, out="rows.xlsx")
    with pytest.raises(sf.InputError, match="at least one"):
        sf.sweep(sky, modes=[])
    with pytest.raises(TypeError, match="distributed.Client"):
        sf.sweep(sky, client=object())


def test_measured_wind_through_the_skyway_kind(sky: sf.Skyway) -> None:
    w = sky.paper_wind(seed=7)
    df = sf.sweep(w, wind=["skyway"], seeds=[0])
    r = sf.select(w)
    assert df["energy_total_j"].iloc[0] == sf.selection.ordered_energy_sum(r.energy_j, r.selected)


# ----------------------------------------------------------------------------- outputs
def test_out_writes_parquet_and_csv_atomically(sky: sf.Skyway, tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    df = sf.sweep(sky, seeds=[0, 1], modes=["adaptive", "fixed"], out=tmp_path / "rows.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "rows.parquet"), df)
    sf.sweep(sky, seeds=[0, 1], modes=["adaptive", "fixed"], out=tmp_path / "rows.csv")
    back = pd.read_csv(tmp_path / "rows.csv")
    assert back["energy_total_j"].tolist() == df["energy_total_j"].tolist()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.csv", "rows.parquet"]  # no temporary files left


def test_progress_counts_every_scenario(sky: sf.Skyway) -> None:
    seen, tick = _calls()
    sf.sweep(sky, seeds=[0, 1, 2], modes=["adaptive", "fixed"], progress=tick, chunk_size=2)  # type: ignore[arg-type]
    assert sum(seen) == 6


def test_without_dask_the_client_option_says_how_to_install(monkeypatch: pytest.MonkeyPatch, sky: sf.Skyway) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"sdaas-fast\[distributed\]"):
        sf.sweep(sky, client=object())
    p = Planner(sky)
    with pytest.raises(ImportError, match=r"sdaas-fast\[distributed\]"):
        p.route_many([(sky.node_id(0), sky.node_id(1))], client=object())
    assert len(sf.sweep(sky)) == 1  # the local executor needs no Dask


# ----------------------------------------------------------------------------- GRID.toml and the commands
def test_the_example_grid_loads(sky: sf.Skyway) -> None:
    g = load_grid(ROOT / "docs" / "sweep_grid.toml")
    assert g.network == "copenhagen"
    grid = build_grid(sky, **g.sweep_kwargs(sky))
    assert len(grid.scenarios) == 24 and grid.routing and grid.src is not None and len(grid.src) == 40


def test_grid_file_errors(tmp_path: Path) -> None:
    p = tmp_path / "g.toml"
    p.write_text('modes = ["adaptive"]\ncolour = "red"\n')
    with pytest.raises(sf.InputError, match="colour"):
        load_grid(p)
    p.write_text('[routing]\nrequest = 5\n')
    with pytest.raises(sf.InputError, match="request"):
        load_grid(p)
    p.write_text("seeds = [\n")
    with pytest.raises(sf.InputError, match="TOML"):
        load_grid(p)
    p.write_text("seeds = 3\n")
    assert load_grid(p).kwargs["seeds"] == [0, 1, 2]


def test_requests_csv(sky: sf.Skyway, tmp_path: Path) -> None:
    a, b, c = sky.node_id(0), sky.node_id(10), sky.node_id(20)
    p = tmp_path / "req.csv"
    p.write_text(f"id,source,target\n1,{a},{b}\n2,{b},{c}\n\n")
    assert read_requests(p, sky) == [(a, b), (b, c)]
    p.write_text(f"source,target\n{a},999999999\n")
    with pytest.raises(sf.InputError, match="req.csv:2"):
        read_requests(p, sky)


def _small_grid(tmp_path: Path, routing: bool) -> Path:
    g = tmp_path / "grid.toml"
    text = 'network = "copenhagen"\nseeds = 2\nmodes = ["adaptive", "fixed"]\n[[wind]]\nkind = "paper"\n'
    if routing:
        text += '[routing]\nrequests = 3\n'
    g.write_text(text)
    return g


def test_sweep_command_writes_rows_and_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    pytest.importorskip("pyarrow")
    from sdaas_fast.cli import main

    out = tmp_path / "out"
    assert main(["sweep", str(_small_grid(tmp_path, True)), "--out", str(out), "--no-progress"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv", "sweep.parquet", "sweep.png"]
    df = pd.read_parquet(out / "sweep.parquet")
    assert len(df) == 4 and "route_served_share" in df.columns
    assert "4 scenarios" in capsys.readouterr().out


def test_sweep_command_bad_grid_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from sdaas_fast.cli import main

    g = tmp_path / "bad.toml"
    g.write_text('modes = ["adaptive", "upside-down"]\n')
    assert main(["sweep", str(g), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sdaas: error: scenario 1 (") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_help_documents_the_grid(capsys: pytest.CaptureFixture[str]) -> None:
    from sdaas_fast.cli import main

    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    out = capsys.readouterr().out
    assert "[[wind]]" in out and "--scheduler" in out and "--workers" in out and "dask-jobqueue" in out
    with pytest.raises(SystemExit):
        main(["route-batch", "--help"])
    assert "--chunk-size" in capsys.readouterr().out


def test_route_batch_command(sky: sf.Skyway, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from sdaas_fast.cli import main

    pairs = [(sky.node_id(0), sky.node_id(100)), (sky.node_id(5), sky.node_id(2000)), (sky.node_id(7), sky.node_id(7))]
    req = tmp_path / "req.csv"
    req.write_text("source,target\n" + "".join(f"{a},{b}\n" for a, b in pairs))
    out = tmp_path / "routes.csv"
    assert main(["route-batch", str(req), "-o", str(out), "--no-progress", "--chunk-size", "2"]) == 0
    got = pd.read_csv(out)
    ref = Planner(sky.paper_wind(seed=0), stations=Stations.random(sky)).route_many(pairs, full=False)
    assert got["source"].tolist() == [a for a, _ in pairs] and got["target"].tolist() == [b for _, b in pairs]
    np.testing.assert_array_equal(got["total_time_s"].to_numpy(), ref.total_time_s)
    assert got["n_stops"].tolist() == ref.n_stops.tolist() and got["status"].tolist() == ["ok"] * 3
    assert "3 requests" in capsys.readouterr().out


def test_route_batch_with_rotation_in_flight(sky: sf.Skyway, tmp_path: Path) -> None:
    """``--assignment best`` reaches the planner: the rows equal ``Planner(assignment="best")``'s, and no
    request is slower than with the default; a bad budget is a one-line error naming the option."""
    from sdaas_fast.cli import main

    pairs = [(sky.node_id(0), sky.node_id(k)) for k in (100, 900, 1700, 2500)]
    req = tmp_path / "req.csv"
    req.write_text("source,target\n" + "".join(f"{a},{b}\n" for a, b in pairs))
    swarm = ["--battery-level", "0.5,0.625,0.75,0.875,1", "--payload", "0.5,0,0.25,0.5,0"]
    outs = {}
    for a in ("fixed", "best"):
        outs[a] = tmp_path / f"{a}.csv"
        assert main(["route-batch", str(req), "-o", str(outs[a]), "--no-progress", "--assignment", a, *swarm]) == 0
    fixed, best = pd.read_csv(outs["fixed"]), pd.read_csv(outs["best"])
    sw = sf.Swarm(battery_level=[0.5, 0.625, 0.75, 0.875, 1], payload_kg=[0.5, 0, 0.25, 0.5, 0])
    ref = Planner(sky.paper_wind(seed=0), swarm=sw, stations=Stations.random(sky),
                  assignment="best").route_many(pairs, full=False)
    np.testing.assert_array_equal(best["total_time_s"].to_numpy(), ref.total_time_s)
    ok = fixed["feasible"].to_numpy()
    assert ok.any() and (best["total_time_s"].to_numpy()[ok] <= fixed["total_time_s"].to_numpy()[ok]).all()
    # --rotation-s reaches the planner: its column is the planner's rotation time per request
    cost = tmp_path / "cost.csv"
    assert main(["route-batch", str(req), "-o", str(cost), "--no-progress", "--assignment", "best",
                 "--rotation-s", "1", *swarm]) == 0
    ref1 = Planner(sky.paper_wind(seed=0), swarm=sw, stations=Stations.random(sky), assignment="best",
                   rotation_s=1.0).route_many(pairs, full=False)
    got = pd.read_csv(cost)
    np.testing.assert_array_equal(got["rotation_time_s"].to_numpy(), ref1.rotation_time_s)
    np.testing.assert_array_equal(got["total_time_s"].to_numpy(), ref1.total_time_s)
    assert (best["rotation_time_s"].to_numpy()[ok] == 0).all()
    err = tmp_path / "never.csv"
    with pytest.raises(SystemExit):
        main(["route-batch", str(req), "-o", str(err), "--no-progress", "--assignment", "best",
              "--rotation-max-labels", "x"])
    assert not err.exists()


# ----------------------------------------------------------------------------- pickles
def _rt(x):  # type: ignore[no-untyped-def]
    return pickle.loads(pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL))


def test_pickle_skyway_and_wind(sky: sf.Skyway) -> None:
    for s in (sky, sky.paper_wind(seed=3), sky.field_wind(speed_mps=9, from_bearing_deg=250, seed=1)):
        back = _rt(s)
        assert back.token() == s.token() and repr(back) == repr(s)
        for name in ("node_ids", "u", "v", "length_m", "heading_deg", "csr_services", "indptr", "component", "lat"):
            np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
            assert not getattr(back, name).flags.writeable
        assert back.node_index(s.node_id(17)) == 17 and dict(back.dropped) == dict(s.dropped)
        if s.wind is not None:
            w, w2 = s.wind, back.wind
            assert w2 is not None and w2.model == w.model and w2.params == w.params
            np.testing.assert_array_equal(w2.select_speed_mps, w.select_speed_mps)
            assert not w2.speed_mps.flags.writeable
            a, b = sf.select(s), sf.select(back)
            np.testing.assert_array_equal(a.energy_j, b.energy_j)
        w3 = _rt(sf.paper_wind(s, seed=1))
        np.testing.assert_array_equal(w3.direction, sf.paper_wind(s, seed=1).direction)


def test_pickle_string_ids_and_no_coordinates() -> None:
    s = sf.Skyway.from_arrays(["a", "b", "c"], ["b", "c", "a"], [10.0, 20.0, 30.0], name="tri")
    back = _rt(s)
    assert back.node_ids.tolist() == ["a", "b", "c"] and back.token() == s.token() and not back.has_coordinates


def test_pickle_tables_swarms_models() -> None:
    t = sf.FormationTable.paper()
    assert _rt(t) is t
    own = sf.FormationTable(("a", "b"), ("front", "right", "left"), np.ones((2, 3, 3)), np.zeros(2), source="mine")
    back = _rt(own)
    np.testing.assert_array_equal(back.drag_n, own.drag_n)
    assert back.formations == own.formations and back.token() == own.token() and back.source == "mine"
    sw = sf.Swarm(payload_kg=[0.1, 0.2, 0.3, 0.4, 0.5], battery_level=0.9, reserve=0.1)
    sw2 = _rt(sw)
    assert sw2.token() == sw.token() and repr(sw2) == repr(sw) and not sw2.payload_kg.flags.writeable
    m = sf.EnergyModel(swarm=sw, wind_scaling="quadratic")
    m2 = _rt(m)
    assert m2.token() == m.token() and m2.wind_scaling == "quadratic"
    rng = np.random.default_rng(0)
    args = (rng.uniform(10, 900, 500), rng.uniform(0, 14, 500), rng.integers(0, 3, 500))
    a, b = sf.select(*args, model=m), sf.select(*args, model=m2)
    np.testing.assert_array_equal(a.energy_j, b.energy_j)
    np.testing.assert_array_equal(a.formation, b.formation)


def test_pickle_selection_result(sky: sf.Skyway) -> None:
    r = sf.select(sky.paper_wind(seed=0), mode="fixed", return_drone_energy=True)
    back = _rt(r)
    for name in ("selected", "formation", "energy_j", "reason", "worst_fraction", "min_reserve_j", "drone_energy_j"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert (back.fixed_formation_name, back.fixed_wind_speed, back.counts()) == (r.fixed_formation_name,
                                                                               r.fixed_wind_speed, r.counts())


def test_pickle_stations_routes_batches(sky: sf.Skyway) -> None:
    st = Stations.random(sky, seed=2)
    st2 = _rt(st)
    np.testing.assert_array_equal(st2.pads, st.pads)
    assert st2.token() == st.token() and not st2.pads.flags.writeable
    p = Planner(sky.paper_wind(seed=1), stations=st)
    pairs = [(sky.node_id(3), sky.node_id(2500)), (sky.node_id(9), sky.node_id(1200))]
    b = p.route_many(pairs)
    b2 = _rt(b)
    assert isinstance(b2, RouteBatch) and len(b2) == 2
    np.testing.assert_array_equal(b2.total_time_s, b.total_time_s)
    assert b.routes is not None and b2.routes is not None
    for r, r2 in zip(b.routes, b2.routes, strict=True):
        assert r2.nodes == r.nodes and r2.table() == r.table() and r2.geojson() == r.geojson()
        assert [s.node_time_s for s in r2.stops] == [s.node_time_s for s in r.stops]


def test_pickle_planner_rebuilds_once_per_process(sky: sf.Skyway) -> None:
    clear_planner_cache()
    p = Planner(sky.paper_wind(seed=4), stations=Stations.random(sky, seed=0), mode="fixed", max_labels=100_000)
    blob = pickle.dumps(p)
    q1, q2 = pickle.loads(blob), pickle.loads(blob)
    assert q1 is q2 and q1 is not p and q1.token() == p.token()
    info = planner_cache_info()
    assert (info["builds"], info["restores"], info["hits"]) == (2, 2, 1)  # p itself, and q1 once
    pairs = [(sky.node_id(1), sky.node_id(1700)), (sky.node_id(400), sky.node_id(30))]
    a, b = p.route_many(pairs), q1.route_many(pairs)
    np.testing.assert_array_equal(a.total_time_s, b.total_time_s)
    assert a.routes is not None and b.routes is not None and [r.nodes for r in a.routes] == [r.nodes for r in b.routes]
    assert q1.fixed_formation == p.fixed_formation and q1.options.max_labels == 100_000
    other = Planner(sky.paper_wind(seed=5), stations=Stations.random(sky, seed=0), mode="fixed", max_labels=100_000)
    assert other.token() != p.token()


def test_local_chunks_give_the_same_batch(sky: sf.Skyway) -> None:
    p = Planner(sky.paper_wind(seed=0), stations=Stations.random(sky, seed=0))
    rng = np.random.default_rng(5)
    idx = rng.integers(0, sky.n_nodes, (23, 2))
    whole = p.route_many(idx, by_index=True)
    seen, tick = _calls()
    parts = p.route_many(idx, by_index=True, chunk_size=5, progress=tick)  # type: ignore[arg-type]
    assert seen == [5, 5, 5, 5, 3]
    for name in ("source", "target", "status", "total_time_s", "n_stops", "labels", "optimal"):
        np.testing.assert_array_equal(getattr(parts, name), getattr(whole, name))
    assert parts.routes is not None and whole.routes is not None
    assert [r.nodes for r in parts.routes] == [r.nodes for r in whole.routes]
