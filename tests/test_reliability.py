"""Issue 10 (reliability), the Python half: one regression test per reported case. Every bad
input is an InputError/TypeError naming the argument (and the row or index); outputs are atomic."""

from __future__ import annotations

import gzip
import json
import os
import resource
import signal
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import InputError
from sdaas_fast.routing import Planner, Stations, charge_schedule


@pytest.fixture(scope="module")
def sky() -> sf.Skyway:
    # a 5-node path with a station in the middle
    return sf.Skyway.from_arrays([0, 1, 2, 3], [1, 2, 3, 4], [500.0, 600.0, 700.0, 800.0], pads=[0, 0, 2, 0, 0],
                                 charge_power_w=[np.nan, np.nan, 200.0, np.nan, np.nan], node_ids=[0, 1, 2, 3, 4])


# ---------------------------------------------------------------- route_many(by_index=True)
def test_route_many_by_index_requires_shape_n_2(sky: sf.Skyway) -> None:
    p = Planner(sky)
    with pytest.raises(InputError, match=r"pairs: expected shape \(n, 2\).*got shape \(2, 3\)") as e:
        p.route_many(np.array([[0, 1, 2], [3, 4, 0]]), by_index=True)
    assert e.value.arg == "pairs"
    with pytest.raises(InputError, match=r"shape \(4,\)"):
        p.route_many(np.array([0, 1, 2, 3]), by_index=True)
    ok = p.route_many(np.array([[0, 4], [4, 0]]), by_index=True, full=False)
    assert ok.status.tolist() == [0, 0]
    assert len(p.route_many(np.zeros((0, 2), dtype=np.int64), by_index=True, full=False).status) == 0


def test_route_many_by_index_refuses_fractions_and_names_nan(sky: sf.Skyway) -> None:
    p = Planner(sky)
    with pytest.raises(InputError, match=r"pairs\[1\] = \(1\.5, 2\.0\): 1\.5 is not a node index") as e:
        p.route_many(np.array([[0.0, 1.0], [1.5, 2.0]]), by_index=True)
    assert (e.value.arg, e.value.index) == ("pairs", 1)
    with pytest.raises(InputError, match=r"pairs\[2\] = \(nan, 1\.0\): NaN is not a node index") as e:
        p.route_many(np.array([[0.0, 1.0], [1.0, 2.0], [np.nan, 1.0]]), by_index=True)
    assert e.value.index == 2
    assert "-9223372036854775808" not in str(e.value)
    with pytest.raises(InputError, match=r"pairs\[0\].*must be in 0\.\.5"):
        p.route_many([[0, 2**70]], by_index=True)
    with pytest.raises(InputError, match="integer node indices"):
        p.route_many(np.array([[True, False]]), by_index=True)
    same = p.route_many(np.array([[0.0, 4.0]]), by_index=True, full=False)  # integral floats are integers
    assert same.status.tolist() == [0]


def test_unhashable_node_ids_name_the_argument(sky: sf.Skyway) -> None:
    with pytest.raises(TypeError, match=r"^source: node \[0\]: a node id is one hashable value"):
        sf.compose(sky, [0], 1)
    with pytest.raises(TypeError, match=r"^pairs\[0\] target"):
        Planner(sky).route_many([(0, {1: 2})])
    with pytest.raises(TypeError, match="bool is not a node id"):
        sky.node_index(True)


# ---------------------------------------------------------------- networkx
def test_networkx_list_attributes_are_refused() -> None:
    G = nx.Graph()
    G.add_edge(1, 2, length=[1, 2])
    G.add_edge(2, 3, length=[3, 4])
    with pytest.raises(InputError, match=r"length: edge \(1, 2\) has a non-numeric value \[1, 2\] \(a list") as e:
        sf.io.from_networkx(G)
    assert e.value.arg == "length"
    H = nx.Graph()
    H.add_node(1, x=[12, 99], y=55.0)
    H.add_node(2, x=12.1, y=55.0)
    H.add_edge(1, 2)
    with pytest.raises(InputError, match=r"x/lon: node 1 has a non-numeric value \[12, 99\] \(a list"):
        sf.io.from_networkx(H)
    K = nx.Graph()
    K.add_edge(1, 2, length=3 + 4j)
    with pytest.raises(InputError, match="non-numeric value"):
        sf.io.from_networkx(K)


def test_integer_casts_never_wrap(tmp_path: Path, sky: sf.Skyway) -> None:
    G = nx.Graph()
    G.add_node(1, pads=2**63)
    G.add_node(2)
    G.add_edge(1, 2, length=10.0)
    with pytest.raises(InputError, match=r"pads: node 1 has 9\.22337e\+18 pads") as e:
        sf.io.from_networkx(G)
    assert e.value.arg == "pads"
    (tmp_path / "n.csv").write_text("id,lat,lon,pads\n1,55,12,0\n2,55.001,12,1e30\n")
    (tmp_path / "e.csv").write_text("u,v\n1,2\n")
    with pytest.raises(InputError, match=r"pads: node 2 has 1e\+30 pads") as e:
        sf.io.read_csv(tmp_path / "n.csv", tmp_path / "e.csv")
    assert e.value.index == 1
    with pytest.raises(InputError, match=r"stations\[2\]: pads must be 0 to") as e:
        Stations.from_mapping(sky, {2: 10**20})
    assert e.value.arg == "stations"
    with pytest.raises(InputError, match=r"pads must be 0 to"):
        Stations(np.array([2**63], dtype=np.uint64), np.array([100.0]))
    with pytest.raises(InputError, match="pads: expected an integer 1 to"):
        Stations.random(sky, pads=10**20)


def test_stations_mapping_values_are_named(sky: sf.Skyway) -> None:
    with pytest.raises(InputError, match=r"stations\[2\]: expected pads or \(pads, charge_power_w\), got \(2, 100, 5\)"):
        Stations.from_mapping(sky, {2: (2, 100, 5)})
    with pytest.raises(TypeError, match=r"stations\[2\]: charge_power_w must be a real number"):
        Stations.from_mapping(sky, {2: (2, "fast")})
    with pytest.raises(TypeError, match=r"stations\[2\]: charge_power_w"):
        sf.compose(sky, 0, 4, stations={2: (2, 1 + 2j)})
    assert Stations.from_mapping(sky, {2: (2, 150.0)}).pads.tolist() == [0, 0, 2, 0, 0]


def test_charge_schedule_jobs_must_be_1d() -> None:
    with pytest.raises(InputError, match=r"^jobs: expected a 1-D array") as e:
        charge_schedule([[1.0, 2.0], [3.0, 4.0]], 2)
    assert e.value.arg == "jobs"
    with pytest.raises(TypeError, match="^jobs: "):
        charge_schedule([1 + 1j], 1)
    assert charge_schedule([3600, 3000, 2400, 1800, 1200], 3)[0] == 4200.0


def test_from_arrays_never_reshapes_node_arrays() -> None:
    with pytest.raises(InputError, match="lat: expected a 1-D array"):
        sf.Skyway.from_arrays([0, 1], [1, 2], node_ids=[0, 1, 2, 3], lat=[[55.0, 55.1], [55.2, 55.3]],
                              lon=[12.0, 12.1, 12.2, 12.3])
    with pytest.raises(TypeError, match="^lon: "):
        sf.Skyway.from_arrays([0, 1], [1, 2], node_ids=[0, 1, 2], lat=[55.0, 55.1, 55.2], lon=[12.0 + 1j, 12.1, 12.2])
    with pytest.raises(InputError, match="length_m: expected a 1-D array"):
        sf.Skyway.from_arrays([0, 1], [1, 2], [[1.0, 2.0]])


# ---------------------------------------------------------------- CSV
def test_csv_rows_with_more_or_fewer_fields_are_named(tmp_path: Path) -> None:
    e = tmp_path / "x_edges.csv"
    e.write_text("u,v,length_m\n1,2,5\n2,3,6,99\n")
    with pytest.raises(InputError, match=r"edges file .*x_edges\.csv: cannot be read as CSV: row 2 has 4 fields but the header has 3 \(more") as err:
        sf.io.read_csv(None, e)
    assert err.value.index == 1
    e.write_text("u,v,length_m\n1,2,5\n2,3\n")
    with pytest.raises(InputError, match=r"row 2 has 2 fields but the header has 3 \(fewer"):
        sf.io.read_csv(None, e)
    e.write_text('u,v,length_m,highway\n1,2,5,"a,b"\n\n2,3,6,c\n')  # quoted commas and blank lines are fine
    assert sf.io.read_csv(None, e).n_roads == 2


def test_binary_non_utf8_and_truncated_gzip_name_the_path(tmp_path: Path) -> None:
    b = tmp_path / "bin_edges.csv"
    b.write_bytes(b"u,v\n\x00\x01\x02\x03,\x00\n")
    with pytest.raises(InputError, match=r"bin_edges\.csv: contains NUL bytes; it looks like a binary file"):
        sf.io.read_csv(None, b)
    b.write_bytes(os.urandom(64) + b"\xff\xfe")
    with pytest.raises(InputError, match=r"bin_edges\.csv: is not UTF-8 text"):
        sf.io.read_csv(None, b)
    latin = tmp_path / "latin_edges.csv"
    latin.write_bytes("u,v,highway\n1,2,caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputError, match=r"latin_edges\.csv: is not UTF-8 text"):
        sf.io.read_csv(None, latin)
    good = gzip.compress(b"u,v,length_m\n" + b"".join(b"%d,%d,5\n" % (i, i + 1) for i in range(2000)))
    t = tmp_path / "t_edges.csv.gz"
    t.write_bytes(good[: len(good) // 2])
    with pytest.raises(InputError, match=r"t_edges\.csv\.gz: is a truncated or corrupt gzip file") as err:
        sf.io.read_csv(None, t)
    assert err.value.arg == "edges"
    g = tmp_path / "t.graphml.gz"
    g.write_bytes(gzip.compress(b"<graphml>" * 1000)[:40])
    with pytest.raises(InputError, match=r"t\.graphml\.gz: is a truncated or corrupt"):
        sf.io.read_graphml(g)


def test_cli_truncated_csv_gz_is_one_line_exit_2(tmp_path: Path) -> None:
    good = gzip.compress(b"u,v,length_m\n" + b"".join(b"%d,%d,5\n" % (i, i + 1) for i in range(2000)))
    t = tmp_path / "t_edges.csv.gz"
    t.write_bytes(good[: len(good) // 2])
    for cmd in (["select", str(t)], ["info", str(t)]):
        p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", *cmd], capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sdaas: error: "), p.stderr
        assert "t_edges.csv.gz" in lines[0] and "truncated" in lines[0]


# ---------------------------------------------------------------- GraphML
def _graphml(body: str) -> str:
    return ('<?xml version="1.0" encoding="utf-8"?><graphml xmlns="http://graphml.graphdrawing.org/xmlns">'
            '<key id="d0" for="edge" attr.name="length" attr.type="double"/>'
            f'<graph edgedefault="undirected">{body}</graph></graphml>')


def test_graphml_undeclared_node_and_duplicate_id_are_errors(tmp_path: Path) -> None:
    p = tmp_path / "a.graphml"
    p.write_text(_graphml('<node id="1"/><node id="2"/><edge source="1" target="2"><data key="d0">64</data></edge>'
                          '<edge source="2" target="9"><data key="d0">5</data></edge>'))
    with pytest.raises(InputError, match=r"edge 1 \('2', '9'\) refers to node '9', which is not declared") as e:
        sf.io.read_graphml(p)
    assert e.value.index == 1
    p.write_text(_graphml('<node id="1"/><node id="2"/><node id="1"/><edge source="1" target="2"><data key="d0">64</data></edge>'))
    with pytest.raises(InputError, match=r"node id '1' is declared twice"):
        sf.io.read_graphml(p)
    p.write_text(_graphml('<node id="1"/><node id="2"/><edge source="1" target="2"><data key="d0">64</data></edge>'))
    assert sf.io.read_graphml(p).length_m.tolist() == [64.0, 64.0]


NASTY_IDS = ['a"b', "c<d&e>f", "x\ny", "t\tz", " sp ", "r\rq", "quote'apos", "ünï©ødé", "&amp;"]


def test_graphml_round_trip_of_ids_and_strings_that_need_escaping(tmp_path: Path) -> None:
    ids = np.array(NASTY_IDS, dtype=object)
    hw = ['p"q<&', "a\nb", "c\r\nd", "\t", "e>", "&lt;", "x", "y"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = sf.Skyway.from_arrays(ids[:-1], ids[1:], np.arange(1.0, 9.0), node_ids=ids, highway=hw, name='n"<&\nm')
    out = tmp_path / "g.graphml"
    sf.io.write(out, s)
    ET.parse(out)  # well-formed
    back = sf.io.read_graphml(out)
    assert back.node_ids.tolist() == NASTY_IDS
    assert back.name == 'n"<&\nm'
    assert np.array_equal(back.length_m, s.length_m)
    G = nx.read_graphml(out)
    assert sorted(d["highway"] for *_, d in G.edges(data=True))[::2] == sorted(hw)


def test_graphml_refuses_control_characters_and_keeps_the_old_file(tmp_path: Path) -> None:
    out = tmp_path / "g.graphml"
    out.write_text("old")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = sf.Skyway.from_arrays(["a\x01", "b"], ["b", "c"], [1.0, 2.0])
    with pytest.raises(InputError, match=r"node id 'a\\x01' contains the control character '\\x01', which XML 1\.0"):
        sf.io.write(out, s)
    assert out.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["g.graphml"]
    sf.io.write(tmp_path / "g.csv", s)  # CSV can hold it
    assert "a\x01" in (tmp_path / "g.csv").read_text()


# ---------------------------------------------------------------- atomic outputs
FAULT = """
import resource, signal, sys, warnings
warnings.simplefilter("ignore")
import sdaas_fast as sf
sky = sf.datasets.copenhagen()
res = sf.select(sky.paper_wind(seed=0))
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
failed = []
for path in sys.argv[1:]:
    try:
        sf.io.write(path, sky.paper_wind(seed=0), res)
    except OSError as e:
        failed.append(e.errno)
print(len(failed), len(sys.argv) - 1)
"""


def _limit_fsize(limit: int) -> Any:
    def pre() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
    return pre


def test_python_writers_leave_the_earlier_file_intact_when_a_write_fails(tmp_path: Path) -> None:
    names = ["out.csv", "out.csv.gz", "out.graphml"]
    try:
        import pyarrow  # noqa: F401
        names.append("out.parquet")
    except ImportError:
        pass
    paths = [tmp_path / n for n in names]
    for p in paths:
        p.write_bytes(b"the earlier good file\n")
    r = subprocess.run([sys.executable, "-c", FAULT, *map(str, paths)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(len(paths)), str(len(paths))]  # every write failed part-way
    for p in paths:
        assert p.read_bytes() == b"the earlier good file\n", p
    assert sorted(os.listdir(tmp_path)) == sorted(names)  # no temporary file left behind


def test_writer_exception_part_way_keeps_the_old_file(tmp_path: Path, sky: sf.Skyway) -> None:
    out = tmp_path / "o.csv"
    out.write_text("old")

    def boom(_: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sf.io.write(out, sky, progress=boom)
    with pytest.raises(KeyboardInterrupt):
        sf.io.write_csv(out, sf.io.result_table(sky, None), progress=boom)
    with pytest.raises(KeyboardInterrupt):
        sf.io.write_graphml(tmp_path / "o.csv", sky, progress=boom)
    assert out.read_text() == "old"
    assert os.listdir(tmp_path) == ["o.csv"]
    sf.io.write(out, sky)
    assert out.read_text().startswith("service,u,v,")
    assert (out.stat().st_mode & 0o777) == (0o666 & ~_umask())


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def test_cli_select_output_is_atomic_under_a_file_size_limit(tmp_path: Path) -> None:
    out = tmp_path / "out.csv"
    cmd = [sys.executable, "-m", "sdaas_fast.cli", "select", "copenhagen", "-o", str(out), "--no-progress"]
    ok = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    good = out.read_bytes()
    assert len(good) > 200_000
    bad = subprocess.run([*cmd, "--seed", "7"], capture_output=True, text=True, timeout=120,
                         preexec_fn=_limit_fsize(100_000))
    assert bad.returncode == 2, bad.stderr
    assert "Traceback" not in bad.stderr and bad.stderr.startswith("sdaas: error: ")
    assert out.read_bytes() == good
    assert os.listdir(tmp_path) == ["out.csv"]


def test_route_geojson_and_figures_are_atomic(tmp_path: Path) -> None:
    from sdaas_fast._atomic import atomic_open, write_text
    from sdaas_fast.experiments.plotting import pyplot, savefig

    t = tmp_path / "a.json"
    write_text(t, "1")
    with pytest.raises(RuntimeError), atomic_open(t) as f:
        f.write("2")
        raise RuntimeError
    assert t.read_text() == "1"
    plt = pyplot()
    fig, _ = plt.subplots()
    png = tmp_path / "f.png"
    savefig(fig, png, dpi=50)
    assert png.read_bytes()[:4] == b"\x89PNG"
    plt.close(fig)
    assert sorted(os.listdir(tmp_path)) == ["a.json", "f.png"]


def test_every_writer_in_the_package_goes_through_the_atomic_helper() -> None:
    """No module writes a file by itself: open(..., 'w'), write_text, savefig(path) only in _atomic."""
    import re

    pkg = Path(sf.__file__).parent
    pat = re.compile(r"""(?<![\w])open\([^)]*["'][wax]b?["']|\.write_text\(|\.write_bytes\(|fig\.savefig\((?!tmp)|pq\.write_table\((?!table, str\(tmp)""")
    offenders = []
    for f in pkg.rglob("*.py"):
        if f.name == "_atomic.py":
            continue
        for i, line in enumerate(f.read_text().splitlines(), 1):
            if pat.search(line) and "``" not in line and "osm" not in f.name:
                offenders.append(f"{f.relative_to(pkg)}:{i}: {line.strip()}")
    assert not offenders, offenders


# ---------------------------------------------------------------- formation tables
def _table_dict() -> dict[str, Any]:
    return sf.FormationTable.paper().to_dict()


def test_formation_table_unknown_key_suggests_the_closest(tmp_path: Path) -> None:
    d = _table_dict()
    d["upwash_wat"] = d.pop("upwash_watt")
    with pytest.raises(InputError, match=r"upwash_wat: unknown key 'upwash_wat' \(did you mean 'upwash_watt'\?\)") as e:
        sf.FormationTable.from_dict(d)
    assert e.value.arg == "upwash_wat"
    p = tmp_path / "t.json"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match=r"t\.json: upwash_wat: unknown key .*did you mean 'upwash_watt'"):
        sf.FormationTable.load(p)
    d = _table_dict()
    d["drag_newton"]["vee"]["rigth"] = d["drag_newton"]["vee"].pop("right")
    with pytest.raises(InputError, match=r"unknown direction 'rigth' \(did you mean 'right'\?\)"):
        sf.FormationTable.from_dict(d)


@pytest.mark.parametrize("suffix, content, fragment", [
    (".json", b"{not json", "is not valid JSON"),
    (".json", b"", "is empty"),
    (".json", b"   \n", "is empty"),
    (".json", b'{"formations": ["caf\xe9"]}', "is not UTF-8 text"),
    (".toml", b"formations = [", "is not valid TOML"),
    (".toml", b"", "is empty"),
    (".toml", b"a = '\xff'", "is not UTF-8 text"),
    (".json", b"[1, 2]", "table: expected a mapping"),
    (".json", b"[" * 100_000, "t"),
])
def test_formation_table_file_errors_name_the_path(tmp_path: Path, suffix: str, content: bytes, fragment: str) -> None:
    p = tmp_path / f"t{suffix}"
    p.write_bytes(content)
    with pytest.raises(InputError, match=rf"formation table {str(p)}: .*") as e:
        sf.FormationTable.load(p)
    assert fragment in str(e.value)


def test_formation_table_short_row_is_blamed_on_itself() -> None:
    for f, d in (("front", "front"), ("column", "front"), ("vee", "left")):
        t = _table_dict()
        del t["swarm_size"]
        t["drag_newton"][f][d] = t["drag_newton"][f][d][:-1]
        with pytest.raises(InputError, match=rf"^drag_newton\.{f}\.{d}: expected 5 values .* got 4"):
            sf.FormationTable.from_dict(t)


def test_formation_table_arrays_refuse_complex() -> None:
    t = sf.FormationTable.paper()
    with pytest.raises(TypeError, match="^drag_n: "):
        sf.FormationTable(t.formations, t.directions, t.drag_n + 0j, t.upwash_w)


# ---------------------------------------------------------------- wind
def test_wind_refuses_complex_nan_and_negative(sky: sf.Skyway) -> None:
    n = sky.n_services
    with pytest.raises(TypeError, match=r"^speed_mps: expected real numbers .*complex"):
        sf.measured_wind(sky, np.full(n, 5.0) + 1j, direction=np.zeros(n, dtype=int))
    with pytest.raises(TypeError, match="^speed_mps: "):
        sf.measured_wind(sky, [5.0 + 0j] * n, direction=[0] * n)
    with pytest.raises(TypeError, match="^direction: "):
        sf.measured_wind(sky, [5.0] * n, direction=np.zeros(n) + 1j)
    with pytest.raises(InputError, match=r"^wind_mps: wind speeds must be finite and >= 0 \(m/s\), got nan") as e:
        sf.beaufort(float("nan"))
    assert e.value.arg == "wind_mps"
    with pytest.raises(InputError, match="^wind_mps: .*got -1"):
        sf.wind_factor(-1)
    with pytest.raises(InputError, match="^wind_mps: "):
        sf.wind_factor(float("inf"), scaling="quadratic")
    with pytest.raises(InputError, match="^reference_wind_speed_mps: "):
        sf.wind_factor(5.0, reference_wind_speed_mps=0.0)
    with pytest.raises(TypeError, match="^wind_mps: "):
        sf.beaufort(3 + 0j)  # type: ignore[arg-type]
    assert sf.beaufort(9.35) == 5 and sf.wind_factor(9.35) == 1.0
    with pytest.raises(TypeError, match="^weights: "):
        sf.paper_wind(sky, seed=0, weights=[1, 1, 1, 1, 1, 1, 1 + 1j])


# ---------------------------------------------------------------- swarm
@pytest.mark.parametrize("field", ["payload_kg", "battery_level", "reserve"])
@pytest.mark.parametrize("value", [{"a": 1}, 0.1 + 0.2j, "0.1", [0.1, {"x": 1}, 0, 0, 0], [0.1 + 0j] * 5, [[0.1, 0.2], [0.1]]])
def test_swarm_per_drone_fields_name_the_field(field: str, value: Any) -> None:
    with pytest.raises(TypeError, match=rf"^{field}: "):
        sf.Swarm(**{field: value})


def test_swarm_derived_values_are_finite() -> None:
    with pytest.raises(InputError, match=r"^battery_mah, voltage_v: the capacity .* is not finite"):
        sf.Swarm(battery_mah=1e308, voltage_v=1e308)
    # each positive, the product underflows to a capacity of 0 J (found by the fuzz test)
    with pytest.raises(InputError, match=r"^battery_mah, voltage_v: the capacity .* = 0.0 J is not finite and > 0"):
        sf.Swarm(battery_mah=5.96e-226, voltage_v=5.96e-226)
    with pytest.raises(InputError, match=r"^payload_kg\[0\]: the base flight power"):
        sf.Swarm(payload_kg=1e308)


# ---------------------------------------------------------------- rel-rust core (pending merge)
needs_rel_rust = pytest.mark.skipif(not hasattr(sf._core, "MAX_THREADS"), reason="needs the rel-rust core")


@needs_rel_rust
def test_threads_beyond_the_cap_are_an_input_error() -> None:
    with pytest.raises(InputError, match="threads"):
        sf.select([1.0], [1.0], [0], threads=10**6)


@needs_rel_rust
def test_huge_pad_count_is_harmless() -> None:
    assert charge_schedule([1.0, 2.0], 10**12)[0] == 2.0


@needs_rel_rust
def test_beaufort_nan_in_the_core() -> None:
    with pytest.raises(InputError):
        sf._core.beaufort(float("nan"))


# ---------------------------------------------------------------- the systematic pass over the other entry points
def test_other_entry_points_name_what_is_wrong(tmp_path: Path, sky: sf.Skyway) -> None:
    with pytest.raises(TypeError, match="^sky: expected a Skyway"):
        sf.io.to_networkx(5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^result: expected a SelectionResult"):
        sf.io.result_table(sky, 5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^wind_speed_mps: expected a real number"):
        sf.FormationTable.paper().drone_power("vee", "front", 5 + 1j)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^speed_mps: "):
        sf.wind.relative_wind(np.array([1 + 1j]), np.array([0.0]), np.array([0.0]))
    with pytest.raises(InputError, match=r"wind_dir\[0\] = 1180591620717411303424: direction codes"):
        sf.select([1.0], [1.0], [2**70])
    with pytest.raises(TypeError, match=r"^u: cannot be read as an array of node ids"):
        sf.Skyway.from_arrays([1, [], 2], [2, 3, 4], [1.0, 1.0, 1.0])
    p = tmp_path / "x.osm.gz"
    p.write_bytes(gzip.compress(b"<osm>" * 100)[:30])
    pytest.importorskip("osmnx")
    with pytest.raises(InputError, match=r"x\.osm\.gz: "):
        sf.io.read_osm(p)


def test_cli_usage_errors_stay_on_one_line() -> None:
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "select", "a\rb\nc"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_quadratic_wind_factor_never_overflows_silently() -> None:
    """Found by the fuzz suite: a huge wind over a small reference speed squared to inf."""
    with pytest.raises(sf.InputError, match="overflows") as e:
        sf.wind_factor(1.34e154, scaling="quadratic", reference_wind_speed_mps=1e-3)
    assert e.value.arg == "wind_mps"
    assert sf.wind_factor(18.7, scaling="quadratic") == pytest.approx(4.0)
