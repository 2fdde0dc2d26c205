"""The numbers docs/performance_memory.md and the README state for selection at memory speed are
the recorded benchmark run's (docs/memspeed/*.json): each ratio recomputed from the raw medians."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "performance_memory.md").read_text()
README = (ROOT / "README.md").read_text()


def medians(name: str) -> dict[str, float]:
    data = json.loads((ROOT / "docs" / "memspeed" / name).read_text())
    return {b["name"]: b["stats"]["median"] for b in data["benchmarks"]}


def test_memory_speed_ratios_are_the_recorded_run() -> None:
    m = medians("memspeed_bench.json")
    for mode in ("adaptive", "fixed"):
        copy = m[f"test_memspeed_10m[copy_inputs-{mode}]"]
        for impl in ("default", "out", "out_formation_energy", "aggregate"):
            t = m[f"test_memspeed_10m[{impl}-{mode}]"]
            assert f"{t * 1e3:.1f} ms" in DOC, (impl, mode)
            assert f"{t / copy:.2f}" in DOC, (impl, mode)
        sweep = m[f"test_porto_sweep_100[select_x100-{mode}]"] / m[f"test_porto_sweep_100[aggregate_x100-{mode}]"]
        assert f"| {sweep:.1f}x |" in DOC, mode
    # the targets as the docs state them: the 10M ones hold
    assert m["test_memspeed_10m[default-fixed]"] / m["test_memspeed_10m[copy_inputs-fixed]"] <= 2.0
    assert m["test_memspeed_10m[out-fixed]"] / m["test_memspeed_10m[copy_inputs-fixed]"] <= 1.5
    assert m["test_memspeed_10m[out-adaptive]"] / m["test_memspeed_10m[copy_inputs-adaptive]"] <= 1.5


def test_sweep_ratios_are_the_recorded_runs_of_the_second_pass() -> None:
    """The three runs of the aggregate's second pass: every time and ratio in the doc's table,
    the README's ratios, and the doc's verdict (5x in one run of six)."""
    reached = 0
    for run in (1, 2, 3):
        m = medians(f"sweep_bench_2026-12-14_run{run}.json")
        for mode in ("adaptive", "fixed"):
            agg = m[f"test_porto_sweep_100[aggregate_x100-{mode}]"]
            sel = m[f"test_porto_sweep_100[select_x100-{mode}]"]
            out = m[f"test_porto_sweep_100[select_out_x100-{mode}]"]
            row = (f"| {run} | {mode} | {agg * 1e3:.1f} ms | {sel * 1e3:.1f} ms | **{sel / agg:.1f}x** | "
                   f"{out * 1e3:.1f} ms | {out / agg:.1f}x |")
            assert row in DOC, row
            assert f"{sel / agg:.1f}x" in README, (run, mode)
            reached += sel / agg >= 5
    assert reached == 1 and "the\n5x target holds in one run of six" in README


def test_select_speedups_against_0_2_0_are_the_recorded_runs() -> None:
    now, old = medians("select_bench.json"), medians("select_bench_0.2.0.json")
    for mode in ("adaptive", "fixed"):
        for n in ("3744", "1000000", "10000000"):
            k = f"test_select[rust-{mode}-n={n}]"
            assert f"{old[k] / now[k]:.1f}x" in DOC, k
