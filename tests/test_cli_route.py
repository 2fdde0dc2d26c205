"""`sdaas route` end to end through the command's entry point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def sdaas(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sdaas_fast.cli", *args], capture_output=True, text=True, timeout=300)


def test_route_prints_a_table_and_writes_geojson(tmp_path: Path) -> None:
    out = tmp_path / "route.geojson"
    p = sdaas("route", "0", "1500", "-o", str(out))
    assert p.returncode == 0, p.stderr
    assert "step" in p.stdout and "formation" in p.stdout and "total:" in p.stdout
    gj = json.loads(out.read_text())
    assert gj["type"] == "FeatureCollection"
    line = next(f for f in gj["features"] if f["geometry"]["type"] == "LineString")
    nodes = line["properties"]["nodes"]
    assert nodes[0] == 0 and nodes[-1] == 1500
    assert len(line["geometry"]["coordinates"]) == len(nodes)
    assert len(line["properties"]["formation"]) == len(nodes) - 1


def test_route_snaps_lat_lon_and_reports_json() -> None:
    p = sdaas("route", "55.67,12.55", "55.68,12.58", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["feasible"] is True and r["total_time_s"] > 0 and r["total_energy_j"] > 0


def test_route_errors_are_one_line() -> None:
    p = sdaas("route", "0", "999999")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip().startswith("sdaas: error: target:") and len(p.stderr.strip().splitlines()) == 1
    p = sdaas("route", "0", "1", "--objective", "fastest")
    assert p.returncode == 2 and "invalid choice" in p.stderr
    p = sdaas("route", "--help")
    assert p.returncode == 0 and "LAT,LON" in p.stdout


def test_route_with_rotation_in_flight() -> None:
    """``--assignment best``: a heterogeneous swarm (the weakest drone first) reassigns positions,
    the JSON lists each hop's assignment, and the route is never slower than ``fixed``."""
    args = ("route", "0", "1500", "--json", "--battery-level", "0.5,0.625,0.75,0.875,1", "--payload", "0.5,0,0.25,0.5,0")
    fixed = json.loads(sdaas(*args).stdout)
    p = sdaas(*args, "--assignment", "best")
    assert p.returncode == 0, p.stderr
    best = json.loads(p.stdout)
    assert fixed["assignment"] is None
    assert len(best["assignment"]) == len(best["nodes"]) - 1
    assert all(sorted(row) == [0, 1, 2, 3, 4] for row in best["assignment"])
    assert best["total_time_s"] <= fixed["total_time_s"] * (1 + 1e-12)
    assert best["lower_bound"] <= best["total_time_s"] * (1 + 1e-12)
    p = sdaas("route", "0", "1", "--assignment", "best", "--rotation-max-labels", "-1")
    assert p.returncode == 2 and "rotation_max_labels" in p.stderr and "Traceback" not in p.stderr
    p = sdaas("route", "--help")
    assert "--assignment" in p.stdout and "rotation in flight" in p.stdout
    assert "--rotation-s" in p.stdout


def test_route_with_a_rotation_cost() -> None:
    """``--rotation-s``: each reassignment in flight costs that long; the JSON reports the time
    spent on them (part of the total), the route is never faster than with free rotation nor
    slower than ``fixed``, and a negative cost is a one-line error naming the option."""
    args = ("route", "0", "50", "--json", "--battery-level", "0.5,0.625,0.75,0.875,1", "--payload", "0.5,0,0.25,0.5,0",
            "--assignment", "best")
    free = json.loads(sdaas(*args).stdout)
    fixed = json.loads(sdaas(*args[:-2]).stdout)
    p = sdaas(*args, "--rotation-s", "1")
    assert p.returncode == 0, p.stderr
    cost = json.loads(p.stdout)
    # free rotation reassigns on most hops; at 1 s each the route keeps to a few (here 1)
    assert free["rotation_time_s"] == 0.0 and cost["rotation_time_s"] >= 1.0 and cost["rotation_time_s"] % 1.0 == 0.0
    assert 0.0 <= cost["gap"] < 0.05
    total = cost["travel_time_s"] + cost["node_time_s"] + cost["rotation_time_s"]
    assert abs(cost["total_time_s"] - total) <= 1e-9 * total
    assert free["total_time_s"] <= cost["total_time_s"] * (1 + 1e-12) <= fixed["total_time_s"] * (1 + 1e-12) ** 2
    p = sdaas("route", "0", "1", "--assignment", "best", "--rotation-s", "-1")
    assert p.returncode == 2 and "rotation_s" in p.stderr and "Traceback" not in p.stderr
