"""Skyway: construction from networkx / CSV / GraphML / osmnx, bad input, outputs, real networks."""

from __future__ import annotations

import bz2
import csv
import gzip
import math
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import sdaas_fast
from sdaas_fast import Skyway, SkywayWarning
from sdaas_fast.skyway import EARTH_RADIUS_M, bearing_deg, haversine_m

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
NETWORKS = SHARED / "data" / "networks"
OSM = Path(__file__).resolve().parent / "data" / "osm" / "west_oakland.osm.bz2"  # ODbL; tests/data/osm/README.md


def shared_pair(stem: str) -> tuple[Path, Path]:
    from conftest import network_file

    nodes, edges = network_file(f"{stem}_nodes.csv.gz"), network_file(f"{stem}_edges.csv.gz")
    if nodes is None or edges is None:
        pytest.skip(f"{stem}: not in ../shared/data/networks, the package or tests/data/networks")
    return nodes, edges


def square() -> nx.Graph:
    """Four nodes on a small square near Copenhagen, lengths from coordinates."""
    G = nx.Graph()
    G.add_node(1, x=12.50, y=55.60)
    G.add_node(2, x=12.50, y=55.61)  # north of 1
    G.add_node(3, x=12.51, y=55.61)  # east of 2
    G.add_node(4, x=12.51, y=55.60)
    G.add_edges_from([(1, 2), (2, 3), (3, 4), (4, 1)])
    return G


# ----------------------------------------------------------------------------- geometry
def test_haversine_and_bearing_known_values() -> None:
    assert haversine_m(0.0, 0.0, 1.0, 0.0) == pytest.approx(EARTH_RADIUS_M * math.pi / 180, rel=1e-12)
    assert bearing_deg(0.0, 0.0, 1.0, 0.0) == pytest.approx(0.0)
    assert bearing_deg(0.0, 0.0, 0.0, 1.0) == pytest.approx(90.0)
    assert bearing_deg(0.0, 0.0, -1.0, 0.0) == pytest.approx(180.0)
    assert bearing_deg(0.0, 0.0, 0.0, -1.0) == pytest.approx(270.0)
    assert np.isnan(bearing_deg(10.0, 10.0, 10.0, 10.0))
    # Copenhagen -> Porto initial bearing is towards the south-west
    b = float(bearing_deg(55.676, 12.568, 41.15, -8.61))
    assert 220 < b < 250


def test_square_services_lengths_headings_csr() -> None:
    sky = sdaas_fast.io.from_networkx(square())
    assert (sky.n_nodes, sky.n_roads, sky.n_services) == (4, 4, 8)
    assert sky.has_coordinates and sky.n_components == 1
    # service 2k is road k forward, 2k+1 backward
    np.testing.assert_array_equal(sky.u[0::2], sky.v[1::2])
    np.testing.assert_array_equal(sky.length_m[0::2], sky.length_m[1::2])
    ids = sky.node_ids
    first = (ids[sky.u[0]], ids[sky.v[0]])
    assert first == (1, 2)
    assert sky.length_m[0] == pytest.approx(0.01 * EARTH_RADIUS_M * math.pi / 180, rel=1e-9)
    assert sky.heading_deg[0] == pytest.approx(0.0, abs=1e-9)  # 1 -> 2 is due north
    assert sky.heading_deg[1] == pytest.approx(180.0, abs=1e-9)
    assert sky.heading_deg[2] == pytest.approx(90.0, abs=0.01)  # 2 -> 3 is (nearly) due east
    # CSR: every service leaving node i starts at i, and every service is listed once
    for i in range(sky.n_nodes):
        out = sky.out_services(i)
        assert np.all(sky.u[out] == i)
        assert out.size == 2
    assert sorted(sky.csr_services.tolist()) == list(range(8))
    assert sky.node_index(3) == 2
    with pytest.raises(KeyError, match="node 99"):
        sky.node_index(99)
    assert not sky.length_m.flags.writeable


def test_lon_lat_attributes_and_numeric_strings() -> None:
    G = nx.Graph()
    G.add_node("a", lon="12.5", lat="55.6")
    G.add_node("b", lon="12.5", lat="55.601")
    G.add_edge("a", "b", length="120.5")
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.node_ids.dtype == object
    assert sky.length_m.tolist() == [120.5, 120.5]
    assert sky.heading_deg[0] == pytest.approx(0.0, abs=1e-9)


def test_lengths_without_coordinates() -> None:
    G = nx.path_graph(4)
    nx.set_edge_attributes(G, 50.0, "length")
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_services == 6 and not sky.has_coordinates
    assert np.all(np.isnan(sky.heading_deg))
    sky = sky.paper_wind(seed=1)
    assert sdaas_fast.select(sky).n_selected == 6
    with pytest.raises(ValueError, match="coordinates"):
        sky.field_wind(speed_mps=5, from_bearing_deg=0, seed=0)


# ----------------------------------------------------------------------------- bad input
def test_neither_coordinates_nor_lengths() -> None:
    with pytest.raises(ValueError, match="neither node coordinates .* nor edge lengths"):
        sdaas_fast.io.from_networkx(nx.path_graph(3))


def test_some_lengths_missing_and_no_coordinates() -> None:
    G = nx.path_graph(3)
    G.edges[0, 1]["length"] = 10.0
    with pytest.raises(ValueError, match=r"1 edges have no length .* edge \(1, 2\)"):
        sdaas_fast.io.from_networkx(G)


@pytest.mark.parametrize("bad", ["abc", [1, 2], {"m": 3}, True])
def test_non_numeric_length(bad: object) -> None:
    G = square()
    G.edges[2, 3]["length"] = bad
    with pytest.raises(ValueError, match=r"length: edge \(2, 3\) has a non-numeric"):
        sdaas_fast.io.from_networkx(G)


@pytest.mark.parametrize("bad", [-1.0, float("inf")])
def test_negative_or_infinite_length(bad: float) -> None:
    G = square()
    G.edges[3, 4]["length"] = bad
    with pytest.raises(ValueError, match=r"negative or infinite length .* edge \(3, 4\)"):
        sdaas_fast.io.from_networkx(G)


def test_nan_length_is_missing_and_computed() -> None:
    G = square()
    G.edges[1, 2]["length"] = float("nan")
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.length_m[0] == pytest.approx(haversine_m(55.60, 12.50, 55.61, 12.50))


def test_self_loops_dropped_with_warning_and_record() -> None:
    G = square()
    G.add_edge(1, 1, length=5.0)
    G.add_edge(3, 3)
    with pytest.warns(SkywayWarning, match=r"dropped 2 self-loops .*\(1, 1, 5 m\)") as rec:
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_roads == 4
    assert [x[:2] for x in sky.dropped["self_loops"]] == [(1, 1), (3, 3)]
    # the warning points at the caller, not into the package
    assert Path(rec[0].filename).name == "test_skyway.py"


def test_zero_length_segments_kept_with_warning() -> None:
    G = square()
    G.add_node(5, x=12.51, y=55.60)  # same place as node 4
    G.add_edge(4, 5)
    with pytest.warns(SkywayWarning, match=r"1 zero-length segments kept .*\(4, 5\)"):
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_roads == 5
    assert sky.zero_length_roads.tolist() == [4]
    assert np.isnan(sky.heading_deg[8]) and sky.length_m[8] == 0.0
    sky = sky.paper_wind(seed=0)
    r = sdaas_fast.select(sky)
    assert r.selected[8] and r.energy_j[8] == 0.0


def test_multigraph_duplicates_keep_the_shortest() -> None:
    G = nx.MultiGraph(square())
    G.add_edge(2, 1, length=500.0)
    G.add_edge(1, 2, length=7.0)
    with pytest.warns(SkywayWarning, match="merged 2 duplicate edges"):
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_roads == 4 and sky.n_services == 8
    road = [k for k in range(4) if {sky.node_ids[sky.road_u[k]], sky.node_ids[sky.road_v[k]]} == {1, 2}][0]
    assert sky.length_m[2 * road] == sky.length_m[2 * road + 1] == 7.0
    lengths = sorted(x[2] for x in sky.dropped["duplicate_edges"])
    assert lengths[0] == 500.0 and lengths[1] == pytest.approx(1111.95, abs=0.01)  # the haversine one and the long one


def test_duplicate_rows_in_arrays() -> None:
    with pytest.warns(SkywayWarning, match=r"merged 1 duplicate edges .*\(10, 20, 5 m\)"):
        sky = Skyway.from_arrays([10, 20, 20], [20, 30, 10], [5.0, 6.0, 4.0])
    assert sky.n_roads == 2
    assert sky.length_m.tolist() == [4.0, 4.0, 6.0, 6.0]  # both directions of 10-20 take the shortest
    assert sky.dropped["duplicate_edges"] == [(10, 20, 5.0)]


def test_digraph_directions_keep_their_own_length() -> None:
    G = nx.DiGraph()
    G.add_edge("a", "b", length=100.0)
    G.add_edge("b", "a", length=110.0)  # the other direction of the same road
    G.add_edge("b", "c", length=50.0)  # one way: flown back at the same length
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_roads == 2 and sky.n_services == 4 and sky.dropped == {}
    pairs = {(sky.node_ids[u], sky.node_ids[v]): float(ln) for u, v, ln in zip(sky.u, sky.v, sky.length_m)}
    assert pairs == {("a", "b"): 100.0, ("b", "a"): 110.0, ("b", "c"): 50.0, ("c", "b"): 50.0}


def test_multidigraph_parallels_in_one_direction() -> None:
    G = nx.MultiDiGraph()
    G.add_edge(1, 2, length=100.0)
    G.add_edge(1, 2, length=90.0)
    G.add_edge(2, 1, length=95.0)
    with pytest.warns(SkywayWarning, match="merged 1 duplicate edges .*same direction"):
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.length_m.tolist() == [100.0 if False else 90.0, 95.0]
    assert sky.dropped["duplicate_edges"] == [(1, 2, 100.0)]


def test_mixed_node_id_types() -> None:
    G = nx.Graph()
    G.add_edge(1, "2", length=3.0)
    G.add_edge("2", 3, length=3.0)
    with pytest.raises(TypeError, match=r"node ids of mixed types \(2 int .*; 1 str"):
        sdaas_fast.io.from_networkx(G)


def test_tuple_node_ids_of_one_type_are_fine() -> None:
    G = nx.grid_2d_graph(3, 3)
    nx.set_edge_attributes(G, 10.0, "length")
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_roads == 12 and sky.node_ids[0] == (0, 0)
    assert sdaas_fast.io.to_networkx(sky).number_of_edges() == 24


def test_disconnected_graph_warns_and_keeps_working() -> None:
    G = square()
    G.add_node(10, x=12.6, y=55.7)
    G.add_node(11, x=12.6, y=55.701)
    G.add_edge(10, 11)
    G.add_node(12, x=12.7, y=55.7)  # isolated
    with pytest.warns(SkywayWarning, match=r"disconnected: 3 components of sizes 4, 2, 1 nodes"):
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_components == 3
    assert sky.component.tolist() == [0, 0, 0, 0, 1, 1, 2]
    assert sky.summary()["isolated_nodes"] == 1
    sky = sky.paper_wind(seed=3)
    assert len(sdaas_fast.select(sky)) == 10
    big = sky.largest_component()
    assert (big.n_nodes, big.n_roads, big.n_components) == (4, 4, 1)
    assert [x[0] for x in big.dropped["outside_largest_component"]] == [10, 11, 12]
    assert big.wind is not None and len(big.wind) == 8
    np.testing.assert_array_equal(big.wind.speed_mps, sky.wind.speed_mps[:8])  # type: ignore[union-attr]


def test_partial_coordinates_and_projected_graphs() -> None:
    G = square()
    del G.nodes[3]["x"], G.nodes[3]["y"]
    with pytest.raises(ValueError, match=r"1 of 4 nodes have no coordinates .* 3"):
        sdaas_fast.io.from_networkx(G)
    P = square()
    P.graph["crs"] = "EPSG:32633"
    with pytest.raises(ValueError, match="projected"):
        sdaas_fast.io.from_networkx(P)
    Q = square()
    Q.nodes[1]["x"] = 500000.0
    with pytest.raises(ValueError, match="WGS84 degrees"):
        sdaas_fast.io.from_networkx(Q)


def test_not_a_graph() -> None:
    with pytest.raises(TypeError, match="G: expected a networkx graph"):
        sdaas_fast.io.from_networkx({1: [2]})  # type: ignore[arg-type]


def test_charging_station_attributes() -> None:
    G = square()
    G.nodes[1]["pads"] = 3
    G.nodes[1]["charge_power_w"] = 80.0
    G.nodes[2]["charging_pads"] = "2"
    sky = sdaas_fast.io.from_networkx(G)
    assert sky.pads.tolist() == [3, 2, 0, 0]
    assert sky.charge_power_w[0] == 80.0 and np.isnan(sky.charge_power_w[1])
    H = sdaas_fast.io.to_networkx(sky)
    assert H.nodes[1]["pads"] == 3 and H.nodes[1]["charge_power_w"] == 80.0
    assert "charge_power_w" not in H.nodes[2]
    G.nodes[3]["pads"] = 1.5
    with pytest.raises(ValueError, match="pads: node 3 has 1.5 pads"):
        sdaas_fast.io.from_networkx(G)
    G.nodes[3]["pads"] = 1
    G.nodes[3]["charge_power_w"] = -5
    with pytest.raises(ValueError, match="charge_power_w: node 3"):
        sdaas_fast.io.from_networkx(G)


# ----------------------------------------------------------------------------- selection and outputs
def test_select_matches_the_core_and_needs_wind() -> None:
    sky = sdaas_fast.io.from_networkx(square())
    with pytest.raises(ValueError, match="no wind"):
        sdaas_fast.select(sky)
    w = sdaas_fast.paper_wind(sky, seed=7)
    sky = sky.with_wind(w)
    r = sdaas_fast.select(sky, mode="fixed", objective="reserve")
    ref = sdaas_fast.select(sky.length_m, w.speed_mps, w.direction, mode="fixed", objective="reserve")
    np.testing.assert_array_equal(r.selected, ref.selected)
    np.testing.assert_array_equal(r.formation, ref.formation)
    np.testing.assert_allclose(r.energy_j, ref.energy_j)
    with pytest.raises(AttributeError, match=r"result = sdaas_fast.select\(sky"):  # no stored result: the value is returned
        sky.result  # noqa: B018
    with pytest.raises(ValueError, match="wind: has 3 services but the skyway has 8"):
        sky.with_wind(sdaas_fast.paper_wind(3, seed=0))
    with pytest.raises(TypeError, match="wind: expected a ServiceWind"):
        sky.with_wind([1, 2])  # type: ignore[arg-type]


def test_to_networkx_round_trip_with_results() -> None:
    sky = sdaas_fast.io.from_networkx(square()).paper_wind(seed=2)
    res = sdaas_fast.select(sky)
    H = sdaas_fast.io.to_networkx(sky, res)
    assert isinstance(H, nx.DiGraph) and H.number_of_edges() == 8 and H.graph["crs"] == "EPSG:4326"
    d = H.edges[1, 2]
    assert d["length"] == pytest.approx(sky.length_m[0])
    assert d["selected"] == bool(res.selected[0]) and d["formation"] == res.formation_names[0]
    assert d["energy_j"] == pytest.approx(res.energy_j[0]) and d["reason"] == "ok"
    assert d["wind_dir"] in ("front", "right", "left")
    assert H.nodes[1]["x"] == 12.5 and H.nodes[1]["y"] == 55.6
    back = sdaas_fast.io.from_networkx(H)
    assert (back.n_roads, back.n_services) == (4, 8)
    np.testing.assert_allclose(np.sort(back.length_m), np.sort(sky.length_m))


def test_write_csv_parquet_graphml(tmp_path: Path) -> None:
    sky = sdaas_fast.io.from_networkx(square()).paper_wind(seed=2)
    res = sdaas_fast.select(sky)
    p = sdaas_fast.io.write(tmp_path / "s.csv", sky, res)
    rows = list(csv.DictReader(p.open()))
    assert len(rows) == 8 and rows[0]["u"] == "1" and rows[0]["selected"] in ("true", "false")
    assert float(rows[3]["energy_j"]) == pytest.approx(res.energy_j[3])
    gz = sdaas_fast.io.write(tmp_path / "s.csv.gz", sky, res)
    assert len(gzip.open(gz, "rt").read().splitlines()) == 9
    g = sdaas_fast.io.write(tmp_path / "s.graphml", sky, res)
    H = nx.read_graphml(g)
    assert H.number_of_edges() == 8 and H.is_directed()
    assert H.edges["1", "2"]["energy_j"] == pytest.approx(res.energy_j[0])
    assert H.edges["1", "2"]["selected"] is bool(res.selected[0])
    again = sdaas_fast.io.read_graphml(g)
    assert again.node_ids.tolist() == [1, 2, 3, 4] and again.n_services == 8
    pq = pytest.importorskip("pyarrow.parquet")
    t = pq.read_table(sdaas_fast.io.write(tmp_path / "s.parquet", sky, res))
    assert t.num_rows == 8 and t.column("formation").to_pylist() == res.formation_names.tolist()
    with pytest.raises(ValueError, match="unknown format"):
        sdaas_fast.io.write(tmp_path / "s.txt", sky, res)
    with pytest.raises(ValueError, match="format: expected one of"):
        sdaas_fast.io.write(tmp_path / "s.csv", sky, res, format="xlsx")


def test_read_graphml_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        sdaas_fast.io.read_graphml(tmp_path / "missing.graphml")
    bad = tmp_path / "bad.graphml"
    bad.write_text("<graphml><oops")
    with pytest.raises(ValueError, match="cannot be read as GraphML"):
        sdaas_fast.io.read_graphml(bad)


# ----------------------------------------------------------------------------- CSV
def write_csv(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_from_csv_hand_made(tmp_path: Path) -> None:
    nodes = write_csv(tmp_path / "n.csv", "id,lat,lon,pads", ["a,55.60,12.50,2", "b,55.61,12.50,", "c,55.61,12.51,"])
    edges = write_csv(tmp_path / "e.csv", "u,v,length_m,highway", ["a,b,1000,residential", "b,c,,primary", "c,a,1500,"])
    sky = sdaas_fast.io.read_csv(nodes, edges)
    assert sky.node_ids.tolist() == ["a", "b", "c"] and sky.n_services == 6
    assert sky.length_m[2] == pytest.approx(haversine_m(55.61, 12.50, 55.61, 12.51))  # empty = haversine
    assert sky.pads.tolist() == [2, 0, 0]
    assert sky.highway is not None and sky.highway.tolist() == ["residential", "primary", ""]
    # without a nodes file
    sky2 = sdaas_fast.io.read_csv(None, write_csv(tmp_path / "e2.csv", "u,v,length_m", ["1,2,5", "2,3,6"]))
    assert sky2.node_ids.tolist() == [1, 2, 3] and not sky2.has_coordinates


def test_from_csv_errors(tmp_path: Path) -> None:
    nodes = write_csv(tmp_path / "n.csv", "id,lat,lon", ["1,55.60,12.50", "2,55.61,12.50"])
    with pytest.raises(FileNotFoundError, match="no such file"):
        sdaas_fast.io.read_csv(nodes, tmp_path / "missing.csv")
    e = write_csv(tmp_path / "e1.csv", "from_node,v,length_m", ["1,2,5"])
    with pytest.raises(ValueError, match=r"missing column 'u' .*columns are \['from_node', 'v', 'length_m'\]"):
        sdaas_fast.io.read_csv(nodes, e)
    e = write_csv(tmp_path / "e2.csv", "u,v,length_m", ["1,2,5", "2,1,abc"])
    with pytest.raises(ValueError, match=r"column 'length_m', row 2: 'abc' is not a number"):
        sdaas_fast.io.read_csv(nodes, e)
    e = write_csv(tmp_path / "e3.csv", "u,v,length_m", ["1,2,5", "2,7,5", "8,1,3"])
    with pytest.raises(ValueError, match=r"edges u: 1 edges refer to nodes that are not in the node list, e.g. 8 \(edge 2, counted from 0\)"):
        sdaas_fast.io.read_csv(nodes, e)
    e = write_csv(tmp_path / "e4.csv", "u,v,length_m", ["1,2,-5"])
    with pytest.raises(ValueError, match=r"negative or infinite length .*row 1 \(1, 2\) = -5"):
        sdaas_fast.io.read_csv(nodes, e)
    e = write_csv(tmp_path / "e5.csv", "u,v,length_m", [])
    with pytest.raises(ValueError, match="has no rows"):
        sdaas_fast.io.read_csv(nodes, e)
    dup = write_csv(tmp_path / "n2.csv", "id,lat,lon", ["1,55.60,12.50", "1,55.61,12.50"])
    with pytest.raises(ValueError, match="duplicate node id 1"):
        sdaas_fast.io.read_csv(dup, write_csv(tmp_path / "e6.csv", "u,v", ["1,1"]))
    e = write_csv(tmp_path / "e7.csv", "u,v,length_m", ["1,2,5", "1,2"])
    with pytest.raises(ValueError, match="cannot be read as CSV"):
        sdaas_fast.io.read_csv(nodes, e)


def test_from_csv_duplicates_and_self_loops(tmp_path: Path) -> None:
    nodes = write_csv(tmp_path / "n.csv", "id,lat,lon", ["1,55.60,12.50", "2,55.61,12.50", "3,55.61,12.51"])
    e = write_csv(tmp_path / "e.csv", "u,v,length_m", ["1,2,5", "2,2,1", "2,1,4", "2,3,9", "3,2,9"])
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        sky = sdaas_fast.io.read_csv(nodes, e)
    msgs = [str(w.message) for w in rec if issubclass(w.category, SkywayWarning)]
    assert any("dropped 1 self-loops" in m for m in msgs)
    assert any("merged 2 duplicate edges" in m for m in msgs)
    assert sky.n_roads == 2 and sky.length_m.tolist() == [4.0, 4.0, 9.0, 9.0]
    assert sky.dropped["self_loops"] == [(2, 2, 1.0)]
    assert sorted(sky.dropped["duplicate_edges"]) == [(1, 2, 5.0), (3, 2, 9.0)]


# ----------------------------------------------------------------------------- real networks
@pytest.mark.parametrize("stem,nodes,roads", [("copenhagen_drive_2732", 2732, 3744), ("copenhagen_drive", 4679, 6274)])
def test_copenhagen_csv(stem: str, nodes: int, roads: int, tmp_path: Path) -> None:
    n, e = shared_pair(stem)
    sky = sdaas_fast.io.read_csv(n, e)
    assert (sky.n_nodes, sky.n_roads, sky.n_services, sky.n_components) == (nodes, roads, 2 * roads, 1)
    assert sky.dropped == {}
    # lengths are the file's; headings are bearings in [0, 360)
    first = gzip.open(e, "rt").read().splitlines()[1].split(",")
    assert sky.length_m[0] == float(first[2]) and sky.node_ids[sky.u[0]] == int(first[0])
    assert np.all((sky.heading_deg >= 0) & (sky.heading_deg < 360))
    rev = np.mod(sky.heading_deg[1::2] - sky.heading_deg[0::2], 360.0)
    assert np.all(np.abs(rev - 180.0) < 0.5)  # short segments: the way back is the opposite bearing
    # haversine between the endpoints never exceeds the length along the way (rounding slack)
    straight = haversine_m(sky.lat[sky.u], sky.lon[sky.u], sky.lat[sky.v], sky.lon[sky.v])
    assert np.all(straight <= sky.length_m + 0.006)  # the file rounds lengths to 1 cm
    sky = sky.paper_wind(seed=0)
    res = sdaas_fast.select(sky)
    assert len(res) == 2 * roads
    G = sdaas_fast.io.to_networkx(sky, res)
    assert G.number_of_nodes() == nodes and G.number_of_edges() == 2 * roads
    out = sdaas_fast.io.write(tmp_path / "s.graphml", sky, res)
    back = sdaas_fast.io.read_graphml(out)
    assert (back.n_nodes, back.n_roads) == (nodes, roads)


def test_porto_csv_loads_fast_and_round_trips(tmp_path: Path) -> None:
    n, e = shared_pair("porto_drive")
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SkywayWarning)  # Porto has one zero-length segment
        sky = sdaas_fast.io.read_csv(n, e)
    elapsed = time.perf_counter() - t
    assert (sky.n_nodes, sky.n_roads, sky.n_services) == (62_764, 82_377, 164_754)
    assert elapsed < 3.0, f"from_csv took {elapsed:.2f} s"
    assert sky.n_components == 1 and sky.zero_length_roads.size == 1
    sky = sky.field_wind(speed_mps=9.0, from_bearing_deg=250.0, seed=1)
    res = sdaas_fast.select(sky, mode="fixed")
    assert len(res) == 164_754 and res.fixed_formation_name is not None
    G = sdaas_fast.io.to_networkx(sky, res)
    assert G.number_of_edges() == 164_754
    out = sdaas_fast.io.write(tmp_path / "porto.csv", sky, res)
    with out.open() as f:
        assert sum(1 for _ in f) == 164_755
    pq = pytest.importorskip("pyarrow.parquet")
    assert pq.read_metadata(sdaas_fast.io.write(tmp_path / "porto.parquet", sky, res)).num_rows == 164_754


def osmnx_graph() -> nx.MultiDiGraph:
    ox = pytest.importorskip("osmnx")
    if not OSM.is_file():
        pytest.fail(f"{OSM}: the test OSM extract is missing from the repository")
    try:
        return ox.graph_from_xml(OSM)
    except ValueError as err:
        # osmnx >= 2 refuses ways whose nodes were clipped off the extract; drop those references
        if "missing nodes" not in str(err):
            raise
    import tempfile

    root = ET.fromstring(bz2.decompress(OSM.read_bytes()))
    ids = {nd.get("id") for nd in root.iter("node")}
    for way in root.iter("way"):
        for nd in list(way.findall("nd")):
            if nd.get("ref") not in ids:
                way.remove(nd)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "west_oakland.osm"
        ET.ElementTree(root).write(p, encoding="utf-8", xml_declaration=True)
        return ox.graph_from_xml(p)


def test_osmnx_west_oakland(tmp_path: Path) -> None:
    G = osmnx_graph()
    loops = sum(1 for u, v in G.edges() if u == v)
    pairs = {frozenset((u, v)) for u, v in G.edges() if u != v}
    parallel = G.number_of_edges() - loops - len({(u, v) for u, v in G.edges() if u != v})
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        sky = sdaas_fast.io.from_networkx(G)
    assert sky.n_nodes == G.number_of_nodes()
    assert sky.n_roads == len(pairs) and sky.n_services == 2 * len(pairs)
    assert len(sky.dropped.get("self_loops", [])) == loops
    assert len(sky.dropped.get("duplicate_edges", [])) == parallel
    msgs = " ".join(str(w.message) for w in rec)
    if loops:
        assert f"dropped {loops} self-loops" in msgs
    # each service keeps its own direction's osmnx length (the shortest parallel)
    for k in range(0, sky.n_services, 97):
        u, v = sky.node_ids[sky.u[k]], sky.node_ids[sky.v[k]]
        if G.has_edge(u, v):
            assert sky.length_m[k] == pytest.approx(min(d["length"] for d in G[u][v].values()))
    sky = sky.field_wind(speed_mps=7.0, from_bearing_deg=290.0, seed=4)
    res = sdaas_fast.select(sky)
    assert len(res) == sky.n_services
    H = sdaas_fast.io.to_networkx(sky, res)
    assert H.number_of_edges() == sky.n_services
    out = sdaas_fast.io.write(tmp_path / "wo.graphml", sky, res)
    back = sdaas_fast.io.read_graphml(out)
    assert (back.n_nodes, back.n_roads) == (sky.n_nodes, sky.n_roads)
    ox = pytest.importorskip("osmnx")
    ox.save_graphml(G, tmp_path / "osmnx.graphml")  # osmnx's own GraphML: attributes as text
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SkywayWarning)
        from_file = sdaas_fast.io.read_graphml(tmp_path / "osmnx.graphml")
    assert (from_file.n_nodes, from_file.n_roads) == (sky.n_nodes, sky.n_roads)
    np.testing.assert_allclose(np.sort(from_file.length_m), np.sort(sky.length_m))
