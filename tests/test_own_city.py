"""Issue 11, "your own city": places (lat, lon) snapped safely, `sdaas route` on a par with
`sdaas select` (every network spec, wind, swarm option, formation table and a stations file),
and measured wind from a table (`sdaas_fast.read_wind`). The CLI is run through subprocess."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import InputError

OSM = Path(__file__).resolve().parent / "data" / "osm" / "west_oakland.osm.bz2"


def sdaas(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sdaas_fast.cli", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


def user_error(p: subprocess.CompletedProcess[str], text: str) -> None:
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert "Traceback" not in p.stderr and text in p.stderr, p.stderr
    assert p.stderr.startswith("sdaas: error:") and len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.fixture(scope="module")
def cph() -> sf.Skyway:
    return sf.datasets.copenhagen()


def small_no_coords() -> sf.Skyway:
    return sf.Skyway.from_arrays([0, 1, 2], [1, 2, 0], [100.0, 120.0, 90.0])


# ----------------------------------------------------------------------------- places
def test_nearest_node(cph: sf.Skyway) -> None:
    node, d = cph.nearest_node(55.68, 12.57)
    i = cph.node_index(node)
    assert d == pytest.approx(float(sf.skyway.haversine_m(55.68, 12.57, cph.lat[i], cph.lon[i])))
    assert np.all(sf.skyway.haversine_m(55.68, 12.57, cph.lat, cph.lon) >= d)
    # a node's own place is itself at 0 m
    assert cph.nearest_node(float(cph.lat[5]), float(cph.lon[5])) == (cph.node_id(5), 0.0)
    with pytest.raises(InputError, match="not a valid latitude") as e:
        cph.nearest_node(91.0, 0.0)
    assert e.value.arg == "point"
    with pytest.raises(TypeError, match="lon must be a real number"):
        cph.nearest_node(55.0, "12")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="no node coordinates; give a node id"):
        small_no_coords().nearest_node(0.0, 0.0)


def test_compose_takes_places_and_reports_the_snap(cph: sf.Skyway) -> None:
    sky = cph.paper_wind(seed=0)
    r = sf.compose(sky, (55.68, 12.57), (55.69, 12.55))
    s, ds = sky.nearest_node(55.68, 12.57)
    t, dt = sky.nearest_node(55.69, 12.55)
    assert (r.source, r.target, r.source_snap_m, r.target_snap_m) == (s, t, ds, dt)
    same = sf.compose(sky, s, t)
    assert same.nodes == r.nodes and same.total_time_s == r.total_time_s
    assert same.source_snap_m is None and same.target_snap_m is None
    p = sf.routing.Planner(sky)
    assert p.route([55.68, 12.57], t).source_snap_m == ds  # a list is a place too


def test_a_far_place_is_refused_naming_the_distance(cph: sf.Skyway) -> None:
    with pytest.raises(InputError, match=r"source: \(40.7128, -74.006\) is 6,18\d\.\d km from the nearest node") as e:
        sf.compose(cph, (40.7128, -74.0060), 0)
    assert e.value.arg == "source"
    with pytest.raises(InputError, match=r"target: \(0, 0\) is [\d,.]+ km .* max_snap_m = 500 m"):
        sf.compose(cph, 0, (0.0, 0.0))
    # 55.70,12.52 is 1.6 km away: refused at the default, snapped when allowed
    with pytest.raises(InputError, match="1,638 m from the nearest node"):
        sf.compose(cph, 0, (55.70, 12.52))
    r = sf.compose(cph, 0, (55.70, 12.52), max_snap_m=2000)
    assert r.target_snap_m is not None and 1600 < r.target_snap_m < 1700
    assert sf.routing.Planner(cph, max_snap_m=math.inf).route(0, (0.0, 0.0)).target_snap_m > 1e6
    with pytest.raises(InputError, match="max_snap_m: expected a distance >= 0"):
        sf.routing.Planner(cph, max_snap_m=-1)
    with pytest.raises(InputError, match="no node coordinates"):
        sf.compose(small_no_coords(), (0.0, 0.0), 1)


def test_cli_places_negative_coordinates_and_snap_in_json(tmp_path: Path) -> None:
    p = sdaas("route", "55.68,12.57", "55.69,12.55", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["source_given"] == [55.68, 12.57] and 0 < r["snap_m"]["source"] < 100 and 0 < r["snap_m"]["target"] < 300
    assert r["source"] == sf.datasets.copenhagen().nearest_node(55.68, 12.57)[0]
    table = sdaas("route", "55.68,12.57", "55.69,12.55")
    assert table.returncode == 0 and "source 55.68,12.57 snapped 68 m to node" in table.stdout
    # New York and the southern hemisphere, as typed: parsed, then refused naming the distance
    user_error(sdaas("route", "40.7128,-74.0060", "37.819,-122.292"), "source: (40.7128, -74.006) is 6,18")
    user_error(sdaas("route", "55.68,12.57", "-37.8,122.3"), "target: (-37.8, 122.3) is 14,568.0 km from the nearest node")
    user_error(sdaas("route", "-37.8,-122.3", "0", "--payload", "0.1"), "source: (-37.8, -122.3)")
    user_error(sdaas("route", "0,0", "0"), "max_snap_m = 500 m")
    ok = sdaas("route", "0", "55.70,12.52", "--max-snap", "2000", "--json")
    assert ok.returncode == 0 and 1600 < json.loads(ok.stdout)["snap_m"]["target"] < 1700
    user_error(sdaas("route", "0", "1", "--max-snap", "-5"), "--max-snap: expected a distance >= 0")
    # a network without coordinates refuses places clearly
    nodes, edges = tmp_path / "n_nodes.csv", tmp_path / "n_edges.csv"
    nodes.write_text("id\n0\n1\n2\n")
    edges.write_text("u,v,length_m\n0,1,100\n1,2,100\n")
    user_error(sdaas("route", "55.6,12.5", "2", "--network", str(edges), "--calm"), "no node coordinates; give a node id")
    h = sdaas("route", "--help")
    assert "40.7,-74.0 -37.8,122.3" in " ".join(h.stdout.split())


# ----------------------------------------------------------------------------- sdaas route on a par with select
def test_cli_route_every_network_spec(tmp_path: Path) -> None:
    gml = tmp_path / "c.graphml"
    assert sdaas("select", "-o", str(gml)).returncode == 0
    g = sdaas("route", "0", "1500", "--network", str(gml), "--json", "--calm")
    assert g.returncode == 0, g.stderr
    c = sdaas("route", "0", "1500", "--network", "copenhagen", "--json", "--calm")
    assert json.loads(g.stdout)["total_time_s"] == pytest.approx(json.loads(c.stdout)["total_time_s"])
    lo = sdaas("route", "51.5155,-0.0922", "51.5138,-0.0984", "--network", "london-2732", "--json")
    assert lo.returncode == 0, lo.stderr
    assert json.loads(lo.stdout)["feasible"] is True
    user_error(sdaas("route", "0", "1", "--network", str(tmp_path / "nofile.csv")), "nofile.csv: no such file")


def test_cli_route_on_an_osm_extract(tmp_path: Path) -> None:
    pytest.importorskip("osmnx")
    sky = sf.io.read_osm(OSM)
    a, b = sky.node_id(0), sky.node_id(sky.n_nodes - 1)
    p = sdaas("route", str(a), str(b), "--network", str(OSM), "--wind", "field", "--json", "--max-snap", "inf")
    assert p.returncode in (0, 1), p.stderr
    assert "Traceback" not in p.stderr and json.loads(p.stdout)["source"] == a
    lat, lon = float(sky.lat[10]), float(sky.lon[10])
    q = sdaas("route", f"{lat},{lon}", str(b), "--network", str(OSM), "--calm", "--json")
    assert q.returncode in (0, 1) and json.loads(q.stdout)["snap_m"]["source"] == 0.0


def test_cli_route_wind_swarm_table_and_outputs(tmp_path: Path) -> None:
    base = ["route", "0", "1500", "--json"]
    runs = {
        "paper": sdaas(*base),
        "seed": sdaas(*base, "--seed", "4"),
        "wind_seed": sdaas(*base, "--wind-seed", "4"),
        "field": sdaas(*base, "--wind", "field", "--wind-speed", "9", "--wind-from", "250"),
        "calm": sdaas(*base, "--calm"),
        "calm2": sdaas(*base, "--wind", "calm"),
        "payload": sdaas(*base, "--payload", "0.2,0.5,0,0,0", "--battery-level", "0.9", "--speed", "14",
                         "--base-power", "180", "--voltage", "15.2", "--battery-mah", "4480", "--drone-mass", "1.28"),
        "quad": sdaas(*base, "--wind-scaling", "quadratic", "--formation-objective", "reserve"),
    }
    out = {k: json.loads(p.stdout) for k, p in runs.items() if p.returncode == 0}
    assert set(out) == set(runs), {k: p.stderr for k, p in runs.items()}
    assert out["seed"] == out["wind_seed"] and out["calm"] == out["calm2"]
    sky = sf.datasets.copenhagen()
    for key, kw in (("paper", {"wind": sf.paper_wind(sky, seed=0)}), ("seed", {"wind": sf.paper_wind(sky, seed=4)}),
                    ("calm", {})):
        r = sf.compose(sky, 0, 1500, stations=sf.Stations.random(sky, seed=0), **kw)  # type: ignore[arg-type]
        assert out[key]["total_time_s"] == pytest.approx(r.total_time_s) and out[key]["nodes"] == r.nodes
    sw = sf.Swarm(payload_kg=[0.2, 0.5, 0, 0, 0], battery_level=0.9, speed_mps=14, base_power_w=180)
    r = sf.compose(sky.paper_wind(seed=0), 0, 1500, swarm=sw, stations=sf.Stations.random(sky, seed=0))
    assert out["payload"]["total_energy_j"] == pytest.approx(r.total_energy_j)
    # a formation table file: the paper's own, written out, gives the paper's result
    tbl = tmp_path / "t.json"
    tbl.write_text(json.dumps(sf.FormationTable.paper().to_dict()))
    t = sdaas(*base, "--table", str(tbl))
    assert t.returncode == 0, t.stderr
    assert json.loads(t.stdout)["total_energy_j"] == out["paper"]["total_energy_j"]
    user_error(sdaas(*base, "--table", str(tmp_path / "none.json")), "none.json")
    user_error(sdaas(*base, "--calm", "--wind", "field"), "--calm and --wind field contradict")
    user_error(sdaas(*base, "--wind", "measured"), "--wind measured needs --wind-file")
    # JSON and GeoJSON files, written atomically (nothing left beside them)
    gj, js = tmp_path / "r.geojson", tmp_path / "r.json"
    w = sdaas("route", "0", "1500", "-o", str(gj), "-o", str(js))
    assert w.returncode == 0, w.stderr
    assert json.loads(js.read_text())["nodes"] == out["paper"]["nodes"]
    assert json.loads(gj.read_text())["features"][0]["geometry"]["type"] == "LineString"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r.geojson", "r.json", "t.json"]
    user_error(sdaas("route", "0", "1", "-o", str(tmp_path / "r.txt")), "unknown format; use a .geojson or .json")
    user_error(sdaas("route", "0", "1", "-o", str(tmp_path / "no" / "r.json")), "output folder does not exist")


def test_cli_route_stations_file(tmp_path: Path) -> None:
    sky = sf.datasets.copenhagen()
    far = sky.paper_wind(seed=0)
    st = tmp_path / "st.csv"
    # no stations: a long trip the battery cannot do alone
    base = sdaas("route", "0", "2700", "--no-stations", "--json", "--battery-level", "0.3")
    assert base.returncode == 1 and json.loads(base.stdout)["status"] == "battery"
    r0 = sf.compose(far, 0, 2700, swarm=sf.Swarm(battery_level=0.3), stations=sf.Stations.random(sky, share=0.3, seed=1))
    assert r0.feasible and r0.stops
    ids = [s.node for s in r0.stops]
    st.write_text("node,pads,charge_power_w\n" + "".join(f"{n},2,150\n" for n in ids))
    p = sdaas("route", "0", "2700", "--stations", str(st), "--json", "--battery-level", "0.3")
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    assert got["stops"] and {s["node"] for s in got["stops"]} <= set(ids)
    assert all(s["pads"] == 2 and s["charge_power_w"] == 150 for s in got["stops"])
    # the same stations by place
    rows = ["lat,lon,pads"] + [f"{float(sky.lat[sky.node_index(n)])!r},{float(sky.lon[sky.node_index(n)])!r},2" for n in ids]
    st.write_text("\n".join(rows) + "\n")
    q = sdaas("route", "0", "2700", "--stations", str(st), "--json", "--battery-level", "0.3")
    assert q.returncode == 0, q.stderr
    assert json.loads(q.stdout)["nodes"] == sf.compose(
        far, 0, 2700, swarm=sf.Swarm(battery_level=0.3), stations={n: 2 for n in ids}).nodes
    st.write_text("lat,lon\n40.7,-74.0\n")
    user_error(sdaas("route", "0", "1", "--stations", str(st)), "row 1: (40.7, -74) is 6,1")
    st.write_text("node\n0\n0\n")
    user_error(sdaas("route", "0", "1", "--stations", str(st)), "rows 1 and 2 are both at node 0")
    st.write_text("pads\n2\n")
    user_error(sdaas("route", "0", "1", "--stations", str(st)), "needs a 'node' column")
    st.write_text("node\n999999\n")
    user_error(sdaas("route", "0", "1", "--stations", str(st)), "999999")
    st.write_text("node,pads\n0,-1\n")
    user_error(sdaas("route", "0", "1", "--stations", str(st)), "pads -1 must be an integer")


def test_read_stations_in_python(cph: sf.Skyway) -> None:
    pd = pytest.importorskip("pandas")
    a = sf.io.read_stations(cph, pd.DataFrame({"node": [0, 5], "pads": [1, 3]}))
    assert a.n_stations == 2 and a.pads[cph.node_index(5)] == 3
    assert a.charge_power_w[cph.node_index(0)] == sf.routing.DEFAULT_CHARGE_POWER_W
    b = sf.io.read_stations(cph, {"lat": [float(cph.lat[7])], "lon": [float(cph.lon[7])]}, pads=4, charge_power_w=99.0)
    assert b.pads[7] == 4 and b.charge_power_w[7] == 99.0


# ----------------------------------------------------------------------------- wind from a table
def _wind_rows(sky: sf.Skyway, w: sf.ServiceWind, order: np.ndarray, bearing: bool) -> str:
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["u", "v", "speed_mps", "from_bearing_deg" if bearing else "direction"])
    for i in order.tolist():
        d = repr(float(w.from_bearing_deg[i])) if bearing and w.from_bearing_deg is not None else w.direction_names[i]
        wr.writerow([sky.node_ids[sky.u[i]], sky.node_ids[sky.v[i]], repr(float(w.speed_mps[i])), d])
    return buf.getvalue()


def test_read_wind_keyed_by_uv_and_by_road(cph: sf.Skyway, tmp_path: Path) -> None:
    sky = cph
    w = sf.field_wind(sky, speed_mps=8.0, from_bearing_deg=250.0, seed=1)
    order = np.random.default_rng(0).permutation(sky.n_services)
    p = tmp_path / "w.csv"
    p.write_text(_wind_rows(sky, w, order, bearing=True))
    got = sf.read_wind(sky, p)
    assert np.array_equal(got.speed_mps, w.speed_mps) and np.array_equal(got.direction, w.direction)
    # per road (one direction only, either way round): an absolute wind holds both ways
    fwd = np.arange(0, sky.n_services, 2)
    per_road_w = sf.measured_wind(sky, w.speed_mps[fwd], from_bearing_deg=w.from_bearing_deg[fwd])  # type: ignore[index]
    either = np.where(np.arange(fwd.size) % 2 == 0, fwd, fwd + 1)
    rows = _wind_rows(sky, per_road_w, either, bearing=True)
    p.write_text(rows)
    got = sf.read_wind(sky, p)
    assert np.array_equal(got.speed_mps, per_road_w.speed_mps) and np.array_equal(got.direction, per_road_w.direction)
    # a road column, and a DataFrame
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"road": np.arange(sky.n_roads)[::-1], "speed_mps": per_road_w.speed_mps[fwd][::-1],
                       "from_bearing_deg": per_road_w.from_bearing_deg[fwd][::-1]})  # type: ignore[index]
    got = sf.read_wind(sky, df)
    assert np.array_equal(got.direction, per_road_w.direction)
    assert sf.read_wind(sky, {k: df[k].to_numpy() for k in df.columns}).model == "measured"
    # relative directions by (u, v), from a DataFrame with ids as integers
    rel = sf.paper_wind(sky, seed=3)
    df = pd.DataFrame({"u": sky.node_ids[sky.u], "v": sky.node_ids[sky.v], "speed": rel.speed_mps,
                       "wind_dir": rel.direction})
    got = sf.read_wind(sky, df.sample(frac=1.0, random_state=1))
    assert np.array_equal(got.direction, rel.direction) and np.array_equal(got.speed_mps, rel.speed_mps)


def test_read_wind_errors_name_what_is_missing(cph: sf.Skyway, tmp_path: Path) -> None:
    sky = cph
    rel = sf.paper_wind(sky, seed=3)
    p = tmp_path / "w.csv"
    p.write_text(_wind_rows(sky, rel, np.arange(0, sky.n_services - 2), bearing=False))
    with pytest.raises(InputError, match=r"no wind for 2 of 7488 services, e\.g\. \(\d+, \d+\), \(\d+, \d+\) "
                                         r"\(relative directions are per service") as e:
        sf.read_wind(sky, p)
    assert e.value.arg == "source"
    with pytest.raises(InputError, match="holds compass bearings .* name it 'from_bearing_deg'") as e:
        sf.read_wind(sky, {"speed_mps": np.ones(sky.n_services), "direction": np.full(sky.n_services, 270.0)})
    p.write_text("speed_mps,direction\n" + "".join(f"5,{b}\n" for b in [90.5] * sky.n_services))
    with pytest.raises(InputError, match="row 1: '90.5' is not a direction code 0..2"):
        sf.read_wind(sky, p)
    # the same file, told the column holds bearings
    assert sf.read_wind(sky, p, from_bearing_deg="direction").from_bearing_deg[0] == 90.5  # type: ignore[index]
    with pytest.raises(InputError, match="needs exactly one of the columns 'direction'"):
        sf.read_wind(sky, {"speed_mps": [1.0]})
    with pytest.raises(InputError, match="missing column 'speed_mps'"):
        sf.read_wind(sky, {"speed_kmh": [1.0]})
    with pytest.raises(InputError, match="rows keyed by road need from_bearing_deg"):
        sf.read_wind(sky, {"road": [0], "speed_mps": [1.0], "direction": ["front"]})
    with pytest.raises(InputError, match=r"row 1 \(0, 999999\) is not a service|999999"):
        sf.read_wind(sky, {"u": [0], "v": [999999], "speed_mps": [1.0], "direction": ["front"]})
    with pytest.raises(TypeError, match="source: expected a CSV path, a pandas DataFrame or a mapping"):
        sf.read_wind(sky, 5)


def test_cli_measured_wind_per_road_file(tmp_path: Path) -> None:
    sky = sf.datasets.copenhagen()
    w = sf.field_wind(sky, speed_mps=8.0, from_bearing_deg=250.0, seed=1)
    fwd = np.arange(0, sky.n_services, 2)
    p = tmp_path / "road_wind.csv"
    p.write_text("road,speed_mps,from_bearing_deg\n" + "".join(
        f"{k},{float(w.speed_mps[s])!r},{float(w.from_bearing_deg[s])!r}\n" for k, s in enumerate(fwd.tolist())))  # type: ignore[index]
    sel = sdaas("select", "--wind", "measured", "--wind-file", str(p), "--json")
    assert sel.returncode == 0, sel.stderr
    ref = sf.select(sky.with_wind(sf.read_wind(sky, p)))
    assert json.loads(sel.stdout)["counts"] == ref.counts()
    rt = sdaas("route", "0", "1500", "--wind-file", str(p), "--json")
    assert rt.returncode == 0, rt.stderr
    r = sf.compose(sky.with_wind(sf.read_wind(sky, p)), 0, 1500, stations=sf.Stations.random(sky, seed=0))
    assert json.loads(rt.stdout)["total_time_s"] == pytest.approx(r.total_time_s)
    p.write_text("road,speed_mps,direction\n0,1,270\n")
    user_error(sdaas("select", "--wind-file", str(p)), "name it 'from_bearing_deg'")
