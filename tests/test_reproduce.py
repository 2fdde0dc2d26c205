"""`sdaas reproduce` end to end at a small size (the full run is the main job, not a test)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from sdaas_fast import datasets  # noqa: E402
from sdaas_fast.experiments.reproduce import Settings, connected_subnetwork, reproduce  # noqa: E402

FIGURES = ["beaufort", "energy_by_distance", "energy_by_wind", "scaling", "assignment", "rotation"]
CSVS = ["table3", "table4", "beaufort", "energy_by_distance", "energy_by_wind", "scaling", "fixed_vs_adaptive_sensitivity",
        "assignment", "rotation"]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_reproduce_command_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "reproduce", "--out", str(out), "--quick", "--no-progress"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "report:" in p.stdout
    for name in [*FIGURES, "map"]:
        png = (out / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000, name
    for name in CSVS:
        assert len(_rows(out / f"{name}.csv")) > 0, name
    t4 = _rows(out / "table4.csv")
    assert len(t4) == 15 and max(abs(float(r["diff_W"])) for r in t4) < 0.05
    report = (out / "report.md").read_text()
    for heading in ("## 1. Tables 3 and 4", "## 2. Drag on the Vee", "## 3. Energy", "## 4. Execution time", "## 5. Map",
                    "## 7. Who flies where"):
        assert heading in report
    for name in [*FIGURES, "map"]:
        assert f"({name}.png)" in report
    assert "agrees" in report
    # who flies where: a measured gain on Copenhagen, never a loss
    gains = [float(r["gain_points"]) for r in _rows(out / "assignment.csv")]
    assert len(gains) == 15 and min(gains) >= 0 and max(gains) > 5
    assert "## 7. Who flies where" in report and "largest for" in report
    # rotation in flight: never fewer deliveries without a charge, more on the far ones
    rot = _rows(out / "rotation.csv")
    assert sum(int(r["requests"]) for r in rot) == 60
    assert all(float(r["no_charge_share_best"]) >= float(r["no_charge_share_fixed"]) for r in rot)
    assert sum(float(r["no_charge_share_best"]) - float(r["no_charge_share_fixed"]) for r in rot) > 0.5
    assert "## 8. Rotation in flight" in report and "slower on 0 (" in report
    scaling = _rows(out / "scaling.csv")
    assert {r["implementation"] for r in scaling} >= {"rust", "numpy", "reference", "numpy-copy-inputs"}
    assert {r["network"] for r in scaling} >= {"copenhagen-2732", "copenhagen-full"}
    # issue 11: the paper's own city, in its own folder (the main CSVs stay those of 0.1.0), side by side
    assert "## 6. London and Copenhagen side by side" in report and "(london/map.png)" in report
    assert "| london-2732 | 2,732 | 6,812 |" in report and "| copenhagen-2732 | 2,732 | 7,488 |" in report
    assert "The main figures stay on Copenhagen" in report
    for name in ("energy_by_distance", "energy_by_wind", "map"):
        png = (out / "london" / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000, name
    lon = _rows(out / "london" / "energy_by_distance.csv")
    assert sum(int(r["selected_services"]) for r in lon if r["objective"] == "energy" and r["mode"] == "adaptive") == 6812
    assert "# Sections 3 and 5 on london-2732" in (out / "london" / "report.md").read_text()
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "reproduce", "--out", str(tmp_path / "x"), "--quick",
                        "--city", "paris"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 2 and "--city: 'paris' is not a shipped network" in p.stderr


def test_reproduce_is_deterministic_except_timings(tmp_path: Path) -> None:
    st = Settings.quick(progress=False, synthetic_sizes=(1000,), subnetwork_sizes=(100,), cities=())
    a, b = reproduce(tmp_path / "a", st).parent, reproduce(tmp_path / "b", st).parent
    for name in ("table3", "table4", "beaufort", "energy_by_distance", "energy_by_wind", "fixed_vs_adaptive_sensitivity"):
        assert (a / f"{name}.csv").read_text() == (b / f"{name}.csv").read_text(), name


def test_energy_csv_matches_a_direct_selection(tmp_path: Path) -> None:
    """The figure data is the core's output, binned: recompute one bin by hand."""
    out = reproduce(tmp_path, Settings.quick(progress=False, synthetic_sizes=(1000,), subnetwork_sizes=(100,),
                                             cities=())).parent
    import sdaas_fast as sf

    sky = datasets.copenhagen("2732").paper_wind(seed=2020)
    r = sf.select(sky, mode="adaptive")
    sel = r.selected & (sky.length_m >= 100) & (sky.length_m < 200)
    row = next(x for x in _rows(out / "energy_by_distance.csv")
               if x["objective"] == "energy" and x["mode"] == "adaptive" and x["bin"] == "100-200")
    assert int(row["selected_services"]) == int(sel.sum())
    assert float(row["mean_total_energy_J"]) == pytest.approx(float(r.energy_j[sel].mean()), rel=1e-5)


def test_connected_subnetwork_is_connected_and_sized() -> None:
    full = datasets.copenhagen("full")
    for k in (1, 50, 700):
        sub = connected_subnetwork(full, k)
        assert sub.n_nodes == k and sub.n_components == 1
        assert set(np.asarray(sub.node_ids).tolist()) <= set(np.asarray(full.node_ids).tolist())
    with pytest.raises(ValueError, match="n_nodes"):
        connected_subnetwork(full, full.n_nodes + 1)


def test_reproduce_errors_are_one_line(tmp_path: Path) -> None:
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "reproduce", "--out", str(tmp_path), "--porto", str(tmp_path / "x.csv")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stderr.startswith("sdaas: error: --porto:") and "Traceback" not in p.stderr
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "reproduce", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "--out" in p.stdout and "--quick" in p.stdout
