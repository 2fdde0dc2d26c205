"""The ``sdaas`` command, end to end through its entry point (subprocesses), error paths included."""

from __future__ import annotations

import csv
import gzip
import io
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import sdaas_fast

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
NETWORKS = SHARED / "data" / "networks"


def sdaas(*args: str, cwd: Path | None = None, prelude: str = "") -> subprocess.CompletedProcess[str]:
    """Runs ``python -m sdaas_fast.cli ARGS`` (or, with a prelude, main() after some setup code)."""
    if prelude:
        code = f"{prelude}\nimport sys\nfrom sdaas_fast.cli import main\nsys.exit(main(sys.argv[1:]))"
        cmd = [sys.executable, "-c", code, *args]
    else:
        cmd = [sys.executable, "-m", "sdaas_fast.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=120)


def assert_user_error(p: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("sdaas: error: ")
    for frag in fragments:
        assert frag in lines[0], lines[0]


def shared_edges(stem: str) -> Path:
    from conftest import network_file

    e = network_file(f"{stem}_edges.csv.gz")
    if e is None or network_file(f"{stem}_nodes.csv.gz") != e.with_name(f"{stem}_nodes.csv.gz"):
        pytest.skip(f"{stem}: not in ../shared/data/networks, the package or tests/data/networks")
    return e


# ----------------------------------------------------------------------------- help
@pytest.mark.parametrize("cmd", [[], ["select"], ["formations"], ["info"], ["datasets"]])
def test_help_on_every_command(cmd: list[str]) -> None:
    p = sdaas(*cmd, "--help")
    assert p.returncode == 0 and p.stdout.startswith("usage: sdaas")
    assert p.stderr == ""


def test_select_help_documents_the_options() -> None:
    out = sdaas("select", "--help").stdout
    for opt in ("--wind", "--seed", "--mode", "--objective", "--payload", "--output", "--format", "--wind-file"):
        assert opt in out


# ----------------------------------------------------------------------------- select
def test_select_default_is_the_shipped_copenhagen_with_paper_wind() -> None:
    p = sdaas("select")
    assert p.returncode == 0, p.stderr
    assert "copenhagen-2732: 2,732 nodes, 3,744 roads, 7,488 services" in p.stdout
    assert "paper, seed 0" in p.stdout and "adaptive, objective energy" in p.stdout
    # the same numbers as the API
    sky = sdaas_fast.datasets.copenhagen("2732").paper_wind(seed=0)
    r = sdaas_fast.select(sky)
    assert f"{r.n_selected:,} of 7,488 services" in p.stdout
    assert f"{r.total_energy_j() / 1e6:.3f} MJ" in p.stdout


def test_select_json_fixed_field_wind_and_swarm_options() -> None:
    p = sdaas("select", "--wind", "field", "--wind-speed", "9", "--wind-from", "250", "--seed", "3",
              "--mode", "fixed", "--objective", "reserve", "--payload", "0.5", "--battery-level", "0.9,0.9,0.9,0.9,0.9",
              "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["mode"] == "fixed" and s["objective"] == "reserve" and s["fixed_formation"] in ("vee", "echelon", "diamond", "front", "column")
    assert s["wind"]["model"] == "field" and s["wind"]["from_bearing_deg"] == 250.0
    sky = sdaas_fast.datasets.copenhagen("2732").field_wind(speed_mps=9, from_bearing_deg=250, seed=3)
    r = sdaas_fast.select(sky, mode="fixed", objective="reserve", swarm=sdaas_fast.Swarm(payload_kg=0.5, battery_level=0.9))
    assert s["counts"] == r.counts()
    assert s["total_energy_j"] == pytest.approx(r.total_energy_j())


def test_select_writes_csv_parquet_graphml(tmp_path: Path) -> None:
    for name in ("out.csv", "out.csv.gz", "out.graphml", "out.parquet"):
        p = sdaas("select", "--seed", "1", "-o", name, cwd=tmp_path)
        assert p.returncode == 0, p.stderr
        assert f"output      {name}" in p.stdout
    rows = list(csv.DictReader((tmp_path / "out.csv").open()))
    assert len(rows) == 7488
    assert {"u", "v", "length_m", "heading_deg", "wind_speed_mps", "wind_dir", "selected", "formation", "energy_j",
            "reason"} <= set(rows[0])
    assert len(gzip.open(tmp_path / "out.csv.gz", "rt").read().splitlines()) == 7489
    G = nx.read_graphml(tmp_path / "out.graphml")
    assert G.number_of_nodes() == 2732 and G.number_of_edges() == 7488
    sky = sdaas_fast.datasets.copenhagen("2732").paper_wind(seed=1)
    r = sdaas_fast.select(sky)
    assert G.edges["0", "1"]["formation"] == r.formation_names[0]
    assert [row["formation"] for row in rows] == r.formation_names.tolist()
    pq = pytest.importorskip("pyarrow.parquet")
    t = pq.read_table(tmp_path / "out.parquet")
    assert t.num_rows == 7488
    np.testing.assert_allclose(t.column("energy_j").to_numpy(), r.energy_j)


def test_select_csv_to_stdout() -> None:
    p = sdaas("select", "-o", "-", "--no-progress")
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("service,u,v,road,length_m,heading_deg") and len(lines) == 7489
    assert "selected" in p.stderr  # the summary goes to stderr when the data is on stdout


def test_select_on_csv_files_graphml_and_measured_wind(tmp_path: Path) -> None:
    edges = shared_edges("copenhagen_drive")
    p = sdaas("select", str(edges), "-o", str(tmp_path / "full.csv"))
    assert p.returncode == 0, p.stderr
    assert "4,679 nodes, 6,274 roads, 12,548 services" in p.stdout
    # the nodes file given instead of the edges file works too, and so does a stem
    assert sdaas("info", str(edges.parent / "copenhagen_drive_nodes.csv.gz")).returncode == 0
    stem = sdaas("info", str(edges.parent / "copenhagen_drive"))
    assert stem.returncode == 0 and "4,679" in stem.stdout
    # GraphML written by one run is the network of the next
    sdaas("select", "-o", str(tmp_path / "c.graphml"))
    g = sdaas("select", str(tmp_path / "c.graphml"), "--json")
    assert g.returncode == 0, g.stderr
    assert json.loads(g.stdout)["network"]["services"] == 7488
    # measured wind keyed by u,v (rows shuffled)
    sky = sdaas_fast.datasets.copenhagen("2732").paper_wind(seed=9)
    w = sky.wind
    assert w is not None
    order = np.random.default_rng(0).permutation(sky.n_services)
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["u", "v", "speed_mps", "direction"])
    for i in order.tolist():
        wr.writerow([sky.node_ids[sky.u[i]], sky.node_ids[sky.v[i]], repr(float(w.speed_mps[i])), w.direction_names[i]])
    (tmp_path / "wind.csv").write_text(buf.getvalue())
    m = sdaas("select", "--wind-file", str(tmp_path / "wind.csv"), "--json")
    assert m.returncode == 0, m.stderr
    s = json.loads(m.stdout)
    r = sdaas_fast.select(sky)
    assert s["wind"]["model"] == "measured" and s["counts"] == r.counts()
    assert s["total_energy_j"] == pytest.approx(r.total_energy_j())
    # an incomplete wind file is a user error
    (tmp_path / "short.csv").write_text("\n".join(buf.getvalue().splitlines()[:100]) + "\n")
    assert_user_error(sdaas("select", "--wind-file", str(tmp_path / "short.csv")), "no wind for 7389 of 7488 services")


def test_select_on_porto(tmp_path: Path) -> None:
    edges = shared_edges("porto_drive")
    p = sdaas("select", str(edges), "--wind", "field", "-o", str(tmp_path / "porto.csv"))
    assert p.returncode == 0, p.stderr
    assert "62,764 nodes, 82,377 roads, 164,754 services" in p.stdout
    assert "sdaas: warning: 1 zero-length segments kept" in p.stderr  # told, not hidden
    with (tmp_path / "porto.csv").open() as f:
        assert sum(1 for _ in f) == 164_755


# ----------------------------------------------------------------------------- formations and info
def test_formations() -> None:
    p = sdaas("formations")
    assert p.returncode == 0, p.stderr
    assert "1337.68" in p.stdout  # Vee, front: the paper's Table 4 (1337.69)
    lines = p.stdout.splitlines()
    energy = next(x for x in lines if x.startswith("energy "))
    reserve = next(x for x in lines if x.startswith("reserve "))
    assert energy.split()[1:] == ["vee", "diamond", "diamond"]
    assert reserve.split()[1:] == ["vee", "echelon", "echelon"]
    j = json.loads(sdaas("formations", "--json", "--wind-speed", "12", "--wind-scaling", "quadratic").stdout)
    assert j["best"]["energy"] == {"front": "vee", "right": "diamond", "left": "diamond"}
    assert j["mean_drone_power_w"]["vee"]["front"] == pytest.approx(1337.69 * (12 / 9.35) ** 2, rel=1e-4)


def test_info() -> None:
    p = sdaas("info")
    assert p.returncode == 0, p.stderr
    assert "2,732" in p.stdout and "connected" in p.stdout and "OpenStreetMap" in p.stdout
    j = json.loads(sdaas("info", "copenhagen-full", "--json").stdout)
    assert (j["nodes"], j["roads"], j["services"], j["components"]) == (4679, 6274, 12548, 1)
    assert j["length_max_m"] == pytest.approx(1578, abs=1)


def test_info_on_a_disconnected_network_with_duplicates(tmp_path: Path) -> None:
    (tmp_path / "x_nodes.csv").write_text("id,lat,lon\n1,55.6,12.5\n2,55.61,12.5\n3,55.7,12.6\n4,55.71,12.6\n")
    (tmp_path / "x_edges.csv").write_text("u,v,length_m\n1,2,100\n2,1,90\n3,4,80\n4,4,5\n")
    p = sdaas("info", str(tmp_path / "x_edges.csv"))
    assert p.returncode == 0, p.stderr
    assert re.search(r"connectivity\s+2 components \(largest 2 nodes\)", p.stdout), p.stdout
    assert re.search(r"dropped self loops\s+1\n", p.stdout) and re.search(r"dropped duplicate edges\s+1\n", p.stdout)
    warn = [x for x in p.stderr.splitlines() if x.startswith("sdaas: warning:")]
    assert len(warn) == 3, p.stderr  # self-loop, duplicate, disconnected: each one line
    assert "Traceback" not in p.stderr


def test_datasets_command() -> None:
    p = sdaas("datasets")
    assert p.returncode == 0 and "copenhagen-2732" in p.stdout and "ODbL" in p.stdout


# ----------------------------------------------------------------------------- errors
def test_missing_network_file(tmp_path: Path) -> None:
    assert_user_error(sdaas("select", str(tmp_path / "nope_edges.csv")), "nope_edges.csv: no such file")
    assert_user_error(sdaas("info", "atlantis"), "atlantis: no such file, and not a shipped network")


def test_bad_column_and_bad_values(tmp_path: Path) -> None:
    (tmp_path / "a_edges.csv").write_text("source_node,v,length_m\n1,2,5\n")
    assert_user_error(sdaas("info", str(tmp_path / "a_edges.csv")), "missing column 'u'")
    (tmp_path / "b_edges.csv").write_text("u,v,length_m\n1,2,five\n")
    assert_user_error(sdaas("info", str(tmp_path / "b_edges.csv")), "column 'length_m', row 1: 'five' is not a number")
    (tmp_path / "c_edges.csv").write_text("u,v\n1,2\n")
    assert_user_error(sdaas("info", str(tmp_path / "c_edges.csv")), "neither node coordinates")
    (tmp_path / "d.graphml").write_text("not xml at all")
    assert_user_error(sdaas("info", str(tmp_path / "d.graphml")), "cannot be read as GraphML")
    (tmp_path / "e.txt").write_text("x")
    assert_user_error(sdaas("info", str(tmp_path / "e.txt")), "unknown network format")


@pytest.mark.parametrize("args,fragment", [
    (["select", "--mode", "greedy"], "argument --mode: invalid choice: 'greedy'"),
    (["select", "--objective", "speed"], "argument --objective: invalid choice"),
    (["select", "--wind", "storm"], "argument --wind: invalid choice"),
    (["select", "--seed", "x"], "argument --seed: invalid int value"),
    (["select", "--wind-speed", "fast"], "expected a number, got 'fast'"),
    (["select", "--beaufort-weights", "1,2,3"], "weights: expected 7 weights"),
    (["select", "--payload", "1,2"], "payload_kg: expected a number or 5 values"),
    (["select", "--battery-level", "1.5"], "battery_level[0]: must be in"),
    (["select", "--wind", "field", "--speed-variation", "1.5"], "speed_variation: must be in"),
    (["select", "--wind", "measured"], "--wind measured needs --wind-file"),
    (["select", "-o", "out.xlsx"], "unknown format"),
    (["select", "-o", "-", "--format", "parquet"], "only CSV can be written to standard output"),
    (["select", "-o", "no/such/folder/out.csv"], "output folder does not exist"),
    (["select", "--table", "missing.json"], "missing.json"),
    (["fly"], "argument COMMAND: invalid choice: 'fly'"),
    ([], "the following arguments are required: COMMAND"),
    (["formations", "--wind-speed", "-3"], "--wind-speed: must be a finite number >= 0"),
])
def test_user_errors_are_one_line_and_exit_2(args: list[str], fragment: str, tmp_path: Path) -> None:
    assert_user_error(sdaas(*args, cwd=tmp_path), fragment)


def test_parquet_without_pyarrow(tmp_path: Path) -> None:
    p = sdaas("select", "-o", "out.parquet", cwd=tmp_path, prelude="import sys; sys.modules['pyarrow'] = None")
    assert_user_error(p, "Parquet output needs pyarrow", "pip install 'sdaas-fast[io]'")
    assert not (tmp_path / "out.parquet").exists()


def test_progress_indicator_shows_for_slow_steps(capsys: pytest.CaptureFixture[str]) -> None:
    from sdaas_fast.cli.common import _Stage

    with _Stage("crunching", True, delay=0.05):
        time.sleep(0.6)
    with _Stage("quick", True, delay=5.0):
        pass
    err = capsys.readouterr().err
    assert "crunching" in err and "quick" not in err


def test_installed_entry_point() -> None:
    exe = shutil.which("sdaas")
    if exe is None:
        pytest.skip("the sdaas script is not installed (reinstall the package after adding [project.scripts])")
    p = subprocess.run([exe, "select", "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["counts"]["total"] == 7488
    e = subprocess.run([exe, "select", "--mode", "x"], capture_output=True, text=True, timeout=60)
    assert e.returncode == 2 and e.stderr.startswith("sdaas: error:") and len(e.stderr.splitlines()) == 1


def test_select_on_osm_xml_through_osmnx(tmp_path: Path) -> None:
    pytest.importorskip("osmnx")
    osm = Path(__file__).resolve().parent / "data" / "osm" / "west_oakland.osm.bz2"  # ODbL; tests/data/osm/README.md
    p = sdaas("select", str(osm), "--wind", "field", "--json", "-o", str(tmp_path / "wo.graphml"))
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["network"]["services"] == 2 * s["network"]["roads"] > 0
    assert "self-loops" in p.stderr and "Traceback" not in p.stderr  # osmnx graphs have some: reported
    G = nx.read_graphml(tmp_path / "wo.graphml")
    assert G.number_of_edges() == s["network"]["services"]
