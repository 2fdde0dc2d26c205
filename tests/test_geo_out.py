"""Issue 11, geo out: osmnx graphs (`to_networkx(multigraph=True)` through `ox.plot_graph`,
`ox.graph_to_gdfs` and `ox.routing.shortest_path`), services and routes as GeoJSON,
GeoDataFrame and GeoParquet, and coordinates in the result table."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import sdaas_fast as sf


@pytest.fixture(scope="module")
def sky() -> sf.Skyway:
    return sf.datasets.copenhagen().paper_wind(seed=0)


@pytest.fixture(scope="module")
def res(sky: sf.Skyway) -> sf.SelectionResult:
    return sf.select(sky)


def test_to_networkx_multigraph_works_with_osmnx(sky: sf.Skyway, res: sf.SelectionResult) -> None:
    ox = pytest.importorskip("osmnx")
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    G = sf.io.to_networkx(sky, res, multigraph=True)
    assert isinstance(G, nx.MultiDiGraph) and G.graph["crs"] == "EPSG:4326"
    assert G.number_of_edges() == sky.n_services and G.number_of_nodes() == sky.n_nodes
    u, v = sky.node_id(int(sky.u[0])), sky.node_id(int(sky.v[0]))
    d = G.edges[u, v, 0]
    assert d["length"] == sky.length_m[0] and d["formation"] == res.formation_names[0] and d["osmid"] == 0
    assert G.nodes[u]["x"] == sky.lon[sky.u[0]] and G.nodes[u]["y"] == sky.lat[sky.u[0]]
    nodes, edges = ox.graph_to_gdfs(G)
    assert len(nodes) == sky.n_nodes and len(edges) == sky.n_services and str(edges.crs) == "EPSG:4326"
    assert edges.index.names == ["u", "v", "key"] and "formation" in edges.columns
    fig, ax = ox.plot_graph(G, show=False, close=True)
    assert fig is not None
    path = ox.routing.shortest_path(G, 0, 1500, weight="length")
    ref = nx.shortest_path(sf.io.to_networkx(sky), 0, 1500, weight="length")
    assert path[0] == 0 and path[-1] == 1500
    assert sum(G.edges[a, b, 0]["length"] for a, b in zip(path, path[1:])) == pytest.approx(
        sum(G.edges[a, b, 0]["length"] for a, b in zip(ref, ref[1:])))
    # the default stays the 0.2 DiGraph, and a skyway comes back from the osmnx graph
    assert type(sf.io.to_networkx(sky)) is nx.DiGraph
    back = sf.io.from_networkx(G)
    assert back.n_services == sky.n_services and np.array_equal(np.sort(back.length_m), np.sort(sky.length_m))
    with pytest.raises(TypeError, match="multigraph: expected True or False"):
        sf.io.to_networkx(sky, multigraph="yes")  # type: ignore[arg-type]


def test_result_table_has_coordinates(sky: sf.Skyway, res: sf.SelectionResult) -> None:
    t = sf.io.result_table(sky, res)
    assert np.array_equal(t["u_lat"], sky.lat[sky.u]) and np.array_equal(t["v_lon"], sky.lon[sky.v])
    mid_lat, mid_lon = sky.service_midpoints()
    assert np.array_equal(t["mid_lat"], mid_lat) and np.array_equal(t["mid_lon"], mid_lon)
    bare = sf.Skyway.from_arrays([0, 1], [1, 2], [10.0, 20.0])
    assert "u_lat" not in sf.io.result_table(bare)


def test_services_and_routes_as_geojson(sky: sf.Skyway, res: sf.SelectionResult, tmp_path: Path) -> None:
    p = sf.io.write(tmp_path / "s.geojson", sky, res)
    gj = json.loads(p.read_text())
    assert gj["type"] == "FeatureCollection" and len(gj["features"]) == sky.n_services
    f = gj["features"][3]
    assert f["geometry"]["coordinates"] == [[float(sky.lon[sky.u[3]]), float(sky.lat[sky.u[3]])],
                                            [float(sky.lon[sky.v[3]]), float(sky.lat[sky.v[3]])]]
    assert f["properties"]["formation"] == res.formation_names[3] and f["properties"]["service"] == 3
    st = sf.Stations.random(sky, seed=0)
    routes = sf.compose_many(sky, [(0, 1500), (2189, 2311)], stations=st)
    q = sf.io.write(tmp_path / "r.geojson", sky, routes)
    rg = json.loads(q.read_text())
    lines = [f for f in rg["features"] if f["geometry"]["type"] == "LineString"]
    assert [f["properties"]["route"] for f in lines] == [0, 1]
    assert lines[0]["properties"]["nodes"] == routes[0].nodes
    one = json.loads(sf.io.write(tmp_path / "one.geojson", sky, routes[1]).read_text())
    assert one["features"][0]["properties"]["nodes"] == routes[1].nodes
    with pytest.raises(sf.InputError, match="routes are written as .geojson or .geoparquet"):
        sf.io.write(tmp_path / "r.csv", sky, routes)
    # no coordinates: a warning, never a silent empty map
    bare = sf.Skyway.from_arrays([0, 1], [1, 2], [100.0, 200.0])
    with pytest.warns(sf.SkywayWarning, match="no node coordinates"):
        g = json.loads(sf.io.write(tmp_path / "bare.geojson", bare).read_text())
    assert g["features"][0]["geometry"] is None
    r = sf.compose(bare, 0, 2)
    with pytest.warns(sf.SkywayWarning, match="1 feasible route on a network without node coordinates"):
        sf.io.write(tmp_path / "bare_r.geojson", bare, r)


def test_geodataframe_and_geoparquet(sky: sf.Skyway, res: sf.SelectionResult, tmp_path: Path) -> None:
    gpd = pytest.importorskip("geopandas")
    gdf = sf.io.to_geodataframe(sky, res)
    assert len(gdf) == sky.n_services and str(gdf.crs) == "EPSG:4326"
    assert gdf.geometry.iloc[0].geom_type == "LineString" and (gdf["formation"].to_numpy() == res.formation_names).all()
    p = sf.io.write(tmp_path / "s.geoparquet", sky, res)
    back = gpd.read_parquet(p)
    assert len(back) == sky.n_services and np.allclose(back["energy_j"].to_numpy(), res.energy_j, equal_nan=True)
    r = sf.compose(sky, 0, 1500, stations=sf.Stations.random(sky, seed=0))
    rg = sf.io.to_geodataframe(sky, r)
    assert rg.geometry.iloc[0].geom_type == "LineString" and json.loads(rg["nodes"].iloc[0]) == r.nodes
    assert len(gpd.read_parquet(sf.io.write(tmp_path / "r.geoparquet", sky, r))) == len(rg)


def test_cli_select_writes_geojson(tmp_path: Path) -> None:
    out = tmp_path / "s.geojson"
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "select", "-o", str(out)], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert len(json.loads(out.read_text())["features"]) == 7488
    nodes, edges = tmp_path / "n_nodes.csv", tmp_path / "n_edges.csv"
    nodes.write_text("id\n0\n1\n2\n")
    edges.write_text("u,v,length_m\n0,1,100\n1,2,100\n")
    rj = tmp_path / "r.geojson"
    q = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "route", "0", "2", "--network", str(edges), "--calm",
                        "-o", str(rj)], capture_output=True, text=True, timeout=300)
    assert q.returncode == 0 and "sdaas: warning:" in q.stderr and "no node coordinates" in q.stderr, q.stderr
    assert json.loads(rj.read_text())["features"] == []
