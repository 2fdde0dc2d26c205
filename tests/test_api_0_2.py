"""The 0.2 API of issue 9: the immutable skyway, removed members and moved modules that name
their replacement, one resolver for every network, one error family, one energy model."""

from __future__ import annotations

import bz2
import gzip
import importlib
import json
import os
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import datasets, errors
from sdaas_fast._moved import MOVED
from sdaas_fast.errors import InputError
from sdaas_fast.experiments.reproduce import connected_subnetwork
from sdaas_fast.routing import Planner, Stations

NETWORKS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "networks"


def small() -> sf.Skyway:
    return connected_subnetwork(datasets.copenhagen("2732"), 40, name="cph40")


def sdaas(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sdaas_fast.cli", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


# ----------------------------------------------------------------------------- immutability
def test_skyway_is_immutable() -> None:
    sky = small()
    w = sf.paper_wind(sky, seed=1)
    with pytest.raises(AttributeError, match=r"sky = sky.with_wind\(w\)"):
        sky.wind = w  # type: ignore[misc]
    for name in ("name", "length_m", "n_components", "dropped", "anything"):
        with pytest.raises(AttributeError, match="immutable"):
            setattr(sky, name, None)
    with pytest.raises(AttributeError, match="immutable"):
        del sky.name
    arrays = {k: v for k, v in vars(sky).items() if isinstance(v, np.ndarray)}
    assert {"node_ids", "lat", "lon", "pads", "charge_power_w", "u", "v", "length_m", "heading_deg", "road", "road_u",
            "road_v", "csr_services", "indptr", "component", "zero_length_roads"} <= set(arrays)
    for k, a in arrays.items():
        assert not a.flags.writeable, k
        with pytest.raises(ValueError, match="read-only"):
            a[...] = a
    with pytest.raises(TypeError):
        sky.dropped["x"] = []  # type: ignore[index]


def test_with_wind_returns_a_new_value_and_leaves_the_old_one() -> None:
    sky = small()
    assert sky.wind is None
    w = sf.paper_wind(sky, seed=1)
    windy = sky.with_wind(w)
    assert windy is not sky and windy.wind is w and sky.wind is None
    assert windy.length_m is sky.length_m  # arrays are shared, read-only
    again = windy.paper_wind(seed=2)
    assert again.wind is not None and windy.wind is w and again.wind is not w
    assert windy.with_wind(None).wind is None and windy.wind is w
    field = sky.field_wind(speed_mps=8, from_bearing_deg=270, seed=0)
    measured = sky.measured_wind(np.full(sky.n_services, 3.0), direction=np.zeros(sky.n_services, dtype=int))
    assert field.wind is not None and field.wind.model == "field" and measured.wind is not None and sky.wind is None
    np.testing.assert_array_equal(sf.select(windy).energy_j, sf.select(sky.with_wind(w)).energy_j)
    assert windy.largest_component().wind is not None


@pytest.mark.parametrize("name,new", [
    ("select", r"sdaas_fast.select\(sky, ...\)"),
    ("write", r"sdaas_fast.io.write\(path, sky, result\)"),
    ("to_networkx", r"sdaas_fast.io.to_networkx\(sky, result\)"),
    ("result_table", r"sdaas_fast.io.result_table\(sky, result\)"),
    ("result", r"result = sdaas_fast.select\(sky"),
    ("from_networkx", r"sdaas_fast.io.from_networkx\(G\)"),
    ("from_csv", r"sdaas_fast.io.read_csv\(nodes, edges\)"),
    ("read_graphml", r"sdaas_fast.io.read_graphml\(path\)"),
])
def test_removed_members_name_the_new_call(name: str, new: str) -> None:
    sky = small()
    with pytest.raises(AttributeError, match=new):
        getattr(sky, name)
    with pytest.raises(AttributeError, match=new):
        getattr(sf.Skyway, name)
    with pytest.raises(AttributeError, match="has no attribute 'nonsense'"):
        sky.nonsense  # type: ignore[attr-defined]  # noqa: B018
    assert not hasattr(sky, "nonsense") and not hasattr(sf.Skyway, "nonsense")


@pytest.mark.parametrize("old,new", sorted(MOVED.items()))
def test_old_module_paths_name_the_new_one(old: str, new: str) -> None:
    with pytest.raises(ModuleNotFoundError, match=new.replace(".", r"\.")) as e:
        importlib.import_module(old)
    assert e.value.name == old
    importlib.import_module(new)  # and the new path exists


def test_old_imports_of_the_readme() -> None:
    with pytest.raises(ModuleNotFoundError, match=r"sdaas_fast\.routing"):
        from sdaas_fast.compose import Stations  # type: ignore[import-not-found]  # noqa: F401
    from sdaas_fast.routing import Stations as S  # noqa: F401
    import sdaas_fast.routing as r

    assert r.__name__ == "sdaas_fast.routing" and callable(r.compose)
    assert sf.compose is r.compose and sf.select is sf.selection.select
    from sdaas_fast.skyway import EARTH_RADIUS_M, bearing_deg, haversine_m  # still there  # noqa: F401


# ----------------------------------------------------------------------------- datasets.resolve
def _write_pair(sky: sf.Skyway, folder: Path, stem: str, gz: bool) -> tuple[Path, Path]:
    ext = ".csv.gz" if gz else ".csv"
    nodes, edges = folder / f"{stem}_nodes{ext}", folder / f"{stem}_edges{ext}"
    node_rows = ["id,lat,lon"] + [f"{i},{la!r},{lo!r}" for i, la, lo in
                                  zip(sky.node_ids.tolist(), sky.lat.tolist(), sky.lon.tolist(), strict=True)]
    ids = sky.node_ids
    edge_rows = ["u,v,length_m"] + [f"{ids[a]},{ids[b]},{ln!r}" for a, b, ln in
                                    zip(sky.road_u.tolist(), sky.road_v.tolist(), sky.length_m[0::2].tolist(), strict=True)]
    for p, rows in ((nodes, node_rows), (edges, edge_rows)):
        text = "\n".join(rows) + "\n"
        if gz:
            p.write_bytes(gzip.compress(text.encode()))
        else:
            p.write_text(text)
    return nodes, edges


@pytest.mark.parametrize("spec,nodes", [("copenhagen", 2732), ("copenhagen-2732", 2732), ("copenhagen-full", 4679)])
def test_resolve_shipped_names(spec: str, nodes: int) -> None:
    sky = datasets.resolve(spec)
    assert sky.n_nodes == nodes and sky.wind is None


def test_resolve_porto_through_the_setting(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(datasets.NETWORKS_ENV, raising=False)
    with pytest.raises(FileNotFoundError, match="SDAAS_NETWORKS is not set"):
        datasets.resolve("porto")
    monkeypatch.setenv(datasets.NETWORKS_ENV, str(tmp_path))
    with pytest.raises(FileNotFoundError, match=r"not in .*; set SDAAS_NETWORKS"):
        datasets.resolve("porto")
    # a stand-in Porto in a second folder of the setting: found, and named porto
    _write_pair(small(), tmp_path, "porto_drive", gz=True)
    monkeypatch.setenv(datasets.NETWORKS_ENV, os.pathsep.join([str(tmp_path / "missing"), str(tmp_path)]))
    sky = datasets.resolve("porto")
    assert sky.name == "porto" and sky.n_nodes == 40
    assert datasets.search_path() == [tmp_path / "missing", tmp_path]


def test_resolve_the_real_porto(monkeypatch: pytest.MonkeyPatch) -> None:
    from conftest import network_file

    edges = network_file("porto_drive_edges.csv.gz")
    if edges is None:
        pytest.skip("porto_drive: not in ../shared/data/networks or tests/data/networks")
    monkeypatch.setenv(datasets.NETWORKS_ENV, str(edges.parent))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sf.SkywayWarning)
        sky = datasets.resolve("porto")
    assert (sky.name, sky.n_nodes, sky.n_roads) == ("porto", 62_764, 82_377)


@pytest.mark.parametrize("gz", [False, True])
def test_resolve_csv_pairs(tmp_path: Path, gz: bool) -> None:
    base = small()
    nodes, edges = _write_pair(base, tmp_path, "net", gz)
    for spec in (edges, str(edges), nodes, tmp_path / "net"):
        sky = datasets.resolve(spec)
        assert (sky.n_nodes, sky.n_roads, sky.has_coordinates) == (40, base.n_roads, True), spec
        np.testing.assert_allclose(np.sort(sky.length_m), np.sort(base.length_m))
    alone = tmp_path / "other_edges.csv"
    alone.write_text("u,v,length_m\n1,2,5\n2,3,6\n")
    assert datasets.resolve(alone).n_roads == 2 and not datasets.resolve(alone).has_coordinates


def test_resolve_graphml(tmp_path: Path) -> None:
    base = small()
    for name in ("net.graphml", "net.graphml.gz"):
        p = sf.io.write(tmp_path / name, base)
        sky = datasets.resolve(p)
        assert (sky.n_nodes, sky.n_roads) == (base.n_nodes, base.n_roads)


OSM_XML = """<?xml version="1.0" encoding="UTF-8"?>
<osm version="0.6" generator="sdaas_fast tests">
{nodes}
{ways}
</osm>
"""


def _osm_grid(path: Path) -> None:
    nodes, ways = [], []
    for i in range(3):
        for j in range(3):
            nodes.append(f'  <node id="{10 * i + j + 1}" lat="{55.67 + 0.001 * i:.4f}" lon="{12.55 + 0.0015 * j:.4f}" version="1"/>')
    k = 100
    for i in range(3):
        refs = "".join(f'<nd ref="{10 * i + j + 1}"/>' for j in range(3))
        ways.append(f'  <way id="{k}" version="1">{refs}<tag k="highway" v="residential"/></way>')
        k += 1
    for j in range(3):
        refs = "".join(f'<nd ref="{10 * i + j + 1}"/>' for i in range(3))
        ways.append(f'  <way id="{k}" version="1">{refs}<tag k="highway" v="residential"/></way>')
        k += 1
    text = OSM_XML.format(nodes="\n".join(nodes), ways="\n".join(ways)).encode()
    if path.name.endswith(".bz2"):
        path.write_bytes(bz2.compress(text))
    elif path.name.endswith(".gz"):
        path.write_bytes(gzip.compress(text))
    else:
        path.write_bytes(text)


def test_resolve_osm_xml_plain_bz2_gz(tmp_path: Path) -> None:
    pytest.importorskip("osmnx")
    got = []
    for name in ("grid.osm", "grid.osm.bz2", "grid.osm.gz"):
        p = tmp_path / name
        _osm_grid(p)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sky = datasets.resolve(p)
            direct = sf.io.read_osm(p)
        assert sky.name == "grid" and sky.has_coordinates and sky.n_roads > 0
        assert (direct.n_nodes, direct.n_roads) == (sky.n_nodes, sky.n_roads)
        got.append((sky.n_nodes, sky.n_roads))
    assert got[0] == got[1] == got[2]


def test_resolve_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="atlantis: no such file, and not a shipped network"):
        datasets.resolve("atlantis")
    bad = tmp_path / "x.txt"
    bad.write_text("hello")
    with pytest.raises(InputError, match="unknown network format") as e:
        datasets.resolve(bad)
    assert e.value.arg == "spec"
    with pytest.raises(TypeError, match="spec"):
        datasets.resolve(3)  # type: ignore[arg-type]
    with pytest.raises(FileNotFoundError, match="no such file"):
        sf.io.read_osm(tmp_path / "none.osm")


def test_every_command_accepts_the_same_networks(tmp_path: Path) -> None:
    nodes, edges = _write_pair(small(), tmp_path, "net", gz=False)
    env = {datasets.NETWORKS_ENV: str(tmp_path)}
    (tmp_path / "porto_drive_edges.csv").unlink(missing_ok=True)
    _write_pair(small(), tmp_path, "porto_drive", gz=True)
    for spec in ("copenhagen", "porto", str(edges)):
        p = sdaas("info", spec, "--json", env=env)
        assert p.returncode == 0, p.stderr
        assert json.loads(p.stdout)["nodes"] in (2732, 40)
        p = sdaas("select", spec, "--json", env=env)
        assert p.returncode == 0, p.stderr
        first = "0" if spec == "copenhagen" else str(small().node_ids[0])
        last = "1500" if spec == "copenhagen" else str(small().node_ids[5])
        p = sdaas("route", first, last, "--network", spec, "--json", env=env)
        assert p.returncode in (0, 1) and "Traceback" not in p.stderr, p.stderr
        assert "feasible" in json.loads(p.stdout)
    out = subprocess.run([sys.executable, "-m", "sdaas_fast.experiments.baselines", "--network", "porto", "--requests", "20"],
                         capture_output=True, text=True, timeout=300, env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    assert "porto: 40 nodes" in out.stdout


# ----------------------------------------------------------------------------- errors
def test_input_error_is_one_valueerror_family() -> None:
    e = InputError("x: bad", arg="x", index=3)
    assert isinstance(e, ValueError) and str(e) == "x: bad" and (e.arg, e.index) == ("x", 3)
    assert sf.InputError is errors.InputError
    plain = InputError("no argument")
    assert plain.arg is None and plain.index is None
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is InputError and (str(back), back.arg, back.index) == ("x: bad", "x", 3)
    with pytest.raises(TypeError):
        InputError("m", "x")  # type: ignore[misc]


def _err(fn, *args, **kwargs) -> InputError:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError) as e:
        fn(*args, **kwargs)
    return e.value


def test_python_side_errors_carry_arg_and_index() -> None:
    sky = small()
    n = sky.n_nodes
    # Stations
    e = _err(Stations, np.array([0, 2, -1]), np.array([np.nan, 100.0, 100.0]))
    assert (e.arg, e.index) == ("pads", 2)
    e = _err(Stations, np.array([0, 2]), np.array([np.nan, -5.0]))
    assert (e.arg, e.index) == ("charge_power_w", 1)
    e = _err(Stations.random, sky, share=2.0)
    assert e.arg == "share"
    e = _err(Planner, sky, stations=Stations.none(n + 1))
    assert e.arg == "stations"
    # Skyway
    e = _err(sf.Skyway.from_arrays, [1, 2], [2, 3], [5.0, -1.0])
    assert (e.arg, e.index) == ("length", 1)
    e = _err(sf.Skyway.from_arrays, [1, 2], [2, 3], [5.0, 5.0], node_ids=[1, 2, 3], pads=[0, 1.5, 0])
    assert (e.arg, e.index) == ("pads", 1)
    e = _err(sf.Skyway.from_arrays, [1, 9], [2, 3], node_ids=[1, 2, 3], lat=[55.0] * 3, lon=[12.0, 12.1, 12.2])
    assert (e.arg, e.index) == ("u", 1)
    e = _err(sky.with_wind, sf.paper_wind(3, seed=0))
    assert e.arg == "wind"
    # wind
    e = _err(sf.measured_wind, sky, np.r_[np.ones(5), -1.0, np.ones(sky.n_services - 6)], direction=np.zeros(sky.n_services, int))
    assert (e.arg, e.index) == ("speed_mps", 5)
    e = _err(sf.measured_wind, 3, [1.0, 1.0, 1.0], direction=["front", "up", "left"])
    assert (e.arg, e.index) == ("direction", 1)
    e = _err(sf.paper_wind, 10, seed=0, weights=[1, 2])
    assert e.arg == "weights"
    e = _err(sf.WindField, speed_mps=-1.0, from_bearing_deg=0.0)
    assert e.arg == "speed_mps"
    e = _err(sf.wind_factor, 5.0, scaling="cubic")  # type: ignore[arg-type]
    assert e.arg == "wind_scaling"
    # datasets
    e = _err(datasets.copenhagen, "half")  # type: ignore[arg-type]
    assert e.arg == "part"
    e = _err(datasets.files, "london")
    assert e.arg == "name"
    # selection input, checked in Python
    length = np.ones(30)
    length[17] = np.nan
    e = _err(sf.reference.select, length, np.zeros(30), np.zeros(30, int))
    assert (e.arg, e.index) == ("length_m", 17) and str(e).startswith("length_m[17] = NaN")
    e = _err(sf.select, [1.0], [1.0], [0], mode="sideways")  # type: ignore[arg-type]
    assert e.arg == "mode"
    # the core's errors come out as the same class (arg/index from the new bindings)
    e = _err(sf.select, length, np.zeros(30), np.zeros(30, int))
    assert isinstance(e, sf.InputError) and str(e).startswith("length_m[17] = NaN")
    e = _err(sf.routing.charge_schedule, [1.0, 2.0], 0)
    assert e.arg == "pads"


# ----------------------------------------------------------------------------- the energy model
def test_one_energy_model_for_selection_and_routing() -> None:
    swarm = sf.Swarm(payload_kg=0.3, battery_level=0.8)
    model = sf.EnergyModel(sf.FormationTable.paper(), swarm, "quadratic")
    assert model.swarm is swarm and model.wind_scaling == "quadratic" and model.n_drones == 5
    assert model.wind_factor(9.35) == 1.0 and model.capacity_j == pytest.approx(swarm.capacity_j)
    with pytest.raises(AttributeError, match="immutable"):
        model.swarm = sf.Swarm()  # type: ignore[misc]
    sky = datasets.copenhagen().paper_wind(seed=0)
    a = sf.select(sky, model=model)
    b = sf.select(sky, swarm=swarm, wind_scaling="quadratic")
    np.testing.assert_array_equal(a.energy_j, b.energy_j)
    assert a.wind_scaling == "quadratic"
    with pytest.raises(InputError, match="either model= or swarm="):
        sf.select(sky, model=model, swarm=swarm)
    p = Planner(sky, model=model, stations=Stations.random(sky, seed=0))
    q = Planner(sky, swarm=swarm, wind_scaling="quadratic", stations=Stations.random(sky, seed=0))
    assert p.model is model and p.swarm is swarm
    r1, r2 = p.route(0, 1500), q.route(0, 1500)
    assert r1.total_time_s == r2.total_time_s and r1.nodes == r2.nodes
    r3 = sf.compose(sky, 0, 1500, model=model, stations=Stations.random(sky, seed=0))
    assert r3.total_time_s == r1.total_time_s
    assert sf.energy_model(wind_scaling="quadratic").wind_factor(9.35) == 1.0


# ----------------------------------------------------------------------------- writers
def test_write_is_atomic_and_takes_the_wind(tmp_path: Path) -> None:
    sky = small().paper_wind(seed=4)
    res = sf.select(sky)
    out = sf.io.write(tmp_path / "s.csv", sky, res)
    assert out.is_file() and [p.name for p in tmp_path.iterdir()] == ["s.csv"]
    calm_table = sf.io.result_table(sky.with_wind(None), res)
    assert "wind_speed_mps" not in calm_table and "selected" in calm_table
    other = sf.paper_wind(sky, seed=5)
    t = sf.io.result_table(sky, None, other)
    np.testing.assert_array_equal(t["wind_speed_mps"], other.speed_mps)
    with pytest.raises(InputError, match="format: expected one of"):
        sf.io.write(tmp_path / "t.csv", sky, format="xlsx")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="result: has 3 services"):
        sf.io.write(tmp_path / "u.csv", sky, sf.select([1.0, 1.0, 1.0], [0.0] * 3, [0] * 3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]  # nothing half-written left behind
