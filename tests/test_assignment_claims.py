"""The numbers docs/model.md states for the selection's ``assignment="best"`` beside ``"fixed"``
(issue 14, "Speed") are the recorded benchmark runs' (docs/rotation/*.json), recomputed from the
raw data: the paired ratios (median and quartiles of the per-round ratios), and the issue's
target (at most 2x) as those runs recorded it. No timing is taken here."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "model.md").read_text()
RUNS = [ROOT / "docs" / "rotation" / f"assignment_bench_select_blocked_2026-12-14_run{r}.json" for r in (1, 2)]


def paired(path: Path) -> dict[str, dict[str, float]]:
    data = json.loads(path.read_text())
    return {b["name"]: b["extra_info"] for b in data["benchmarks"] if b["name"].startswith("test_assignment_paired_1m")}


@pytest.mark.parametrize("path", RUNS, ids=lambda p: p.stem)
def test_paired_ratios_are_the_recorded_runs(path: Path) -> None:
    runs = paired(path)
    assert len(runs) == 8  # 2 modes x 2 objectives x 2 swarms
    for name, e in runs.items():
        cell = f"{e['ratio_median']:.2f} ({e['ratio_p25']:.2f}-{e['ratio_p75']:.2f})"
        assert cell in DOC, (name, cell)
        # the target, as recorded: best at most 2x fixed (median of the paired rounds)
        assert e["ratio_median"] <= 2.0, name
        assert e["ratio_p25"] <= e["ratio_median"] <= e["ratio_p75"]


def test_worst_paired_median_is_the_stated_one() -> None:
    worst = max(e["ratio_median"] for p in RUNS for e in paired(p).values())
    assert f"at most {worst:.2f}x `fixed`" in DOC, worst
