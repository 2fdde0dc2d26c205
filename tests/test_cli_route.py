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
