"""`sdaas reproduce --quick` writes the same CSVs as version 0.1.0 did, apart from the timing
columns: the 0.2.0 restructuring (issue 9) changed the shape of the package, not its results.

The reference folder `tests/data/reproduce_quick_0.1.0` was written by 0.1.0 (commit e8a0a3c) with
`sdaas reproduce --out DIR --quick --no-progress` and no Porto network; the comparison is
`scripts/compare_reproduce.py`, which also compares two full runs.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")

ROOT = Path(__file__).resolve().parents[1]
BEFORE = ROOT / "tests" / "data" / "reproduce_quick_0.1.0"


def _compare_module() -> Any:
    spec = importlib.util.spec_from_file_location("compare_reproduce", ROOT / "scripts" / "compare_reproduce.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_comparison_can_fail(tmp_path: Path) -> None:
    compare = _compare_module().compare
    assert compare(BEFORE, BEFORE) == []
    changed = tmp_path / "changed"
    shutil.copytree(BEFORE, changed)
    text = (changed / "energy_by_wind.csv").read_text().splitlines()
    cells = text[1].split(",")
    cells[-1] = cells[-1] + "1"
    text[1] = ",".join(cells)
    (changed / "energy_by_wind.csv").write_text("\n".join(text) + "\n")
    problems = compare(BEFORE, changed)
    assert len(problems) == 1 and problems[0].startswith("energy_by_wind.csv row 1: mean_total_energy_J")
    # a timing column may differ
    rows = (BEFORE / "scaling.csv").read_text().splitlines()
    header = rows[0].split(",")
    k = header.index("seconds")
    cells = rows[1].split(",")
    cells[k] = "123.0"
    (changed / "energy_by_wind.csv").write_text((BEFORE / "energy_by_wind.csv").read_text())
    (changed / "scaling.csv").write_text("\n".join([rows[0], ",".join(cells), *rows[2:]]) + "\n")
    assert compare(BEFORE, changed) == []


def test_reproduce_quick_gives_the_0_1_0_results(tmp_path: Path) -> None:
    out = tmp_path / "out"
    env = {k: v for k, v in os.environ.items() if k != "SDAAS_NETWORKS"}
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "reproduce", "--out", str(out), "--quick",
                        "--no-progress", "--porto", "none"], capture_output=True, text=True, timeout=900, env=env)
    assert p.returncode == 0, p.stderr
    problems = _compare_module().compare(BEFORE, out)
    assert problems == [], "\n".join(problems)
