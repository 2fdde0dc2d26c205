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


def test_fixed_two_passes_ab_runs_are_the_recorded_ones() -> None:
    """The A/B table of "Fixed's two passes, cheaper": every cell recomputed from the six raw
    runs, the README's ratios, and the verdicts the doc draws from them."""
    fixed_out, adaptive_sweep, fixed_sweep = [], [], []
    for run in (1, 2, 3):
        for build, label in (("base", "`74de4ac`"), ("new", "this version")):
            m = medians(f"memspeed_ab_2026-12-14_run{run}_{build}.json")
            cells = []
            for mode in ("adaptive", "fixed"):
                copy = m[f"test_memspeed_10m[copy_inputs-{mode}]"]
                cells += [f"{m[f'test_memspeed_10m[{impl}-{mode}]'] / copy:.2f}x" for impl in ("default", "out")]
            for mode in ("adaptive", "fixed"):
                agg = m[f"test_porto_sweep_100[aggregate_x100-{mode}]"]
                sel = m[f"test_porto_sweep_100[select_x100-{mode}]"]
                cells.append(f"{agg * 1e3:.1f} ms ({sel / agg:.1f}x)")
            row = f"| {run} | {label} | " + " | ".join(cells) + " |"
            assert row in DOC, row
            if build == "new":
                fixed_out.append(m["test_memspeed_10m[out-fixed]"] / m["test_memspeed_10m[copy_inputs-fixed]"])
                adaptive_sweep.append(m["test_porto_sweep_100[select_x100-adaptive]"]
                                      / m["test_porto_sweep_100[aggregate_x100-adaptive]"])
                fixed_sweep.append(m["test_porto_sweep_100[select_x100-fixed]"]
                                   / m["test_porto_sweep_100[aggregate_x100-fixed]"])
    assert sum(r <= 1.5 for r in fixed_out) == 2 and 1.5 < fixed_out[2] < 1.505  # "1.504x in run 3"
    assert sum(r >= 5 for r in adaptive_sweep) == 2 and not any(r >= 5 for r in fixed_sweep)
    readme = " ".join(README.split()).replace(" and ", ", ")
    assert f"{fixed_out[0]:.2f}x, {fixed_out[1]:.2f}x, {fixed_out[2]:.3f}x" in readme
    assert ", ".join(f"{r:.2f}x" for r in adaptive_sweep) in readme
    assert ", ".join(f"{r:.1f}x" for r in fixed_sweep) in readme


def test_avx512_runs_are_the_recorded_ones() -> None:
    """The table of "AVX-512 builds, and the counts per formation slot": every cell recomputed
    from the eight raw runs, the README's sweep ratios, and the verdicts the doc draws."""
    runs = [(r, b, f"memspeed_ab_avx512_run{r}_{b}.json") for r in (1, 2, 3) for b in ("base", "new")]
    runs += [(r, "new", f"memspeed_avx512_run{r}_new.json") for r in (4, 5)]
    sweeps: dict[str, list[float]] = {"adaptive": [], "fixed": []}
    all_hold = []
    for run, build, name in runs:
        m = medians(name)
        cells, ratios = [], {}
        for mode in ("adaptive", "fixed"):
            copy = m[f"test_memspeed_10m[copy_inputs-{mode}]"]
            for impl in ("default", "out"):
                ratios[impl, mode] = m[f"test_memspeed_10m[{impl}-{mode}]"] / copy
                cells.append(f"{ratios[impl, mode]:.2f}x")
        for mode in ("adaptive", "fixed"):
            agg = m[f"test_porto_sweep_100[aggregate_x100-{mode}]"]
            sel = m[f"test_porto_sweep_100[select_x100-{mode}]"]
            ratios["sweep", mode] = sel / agg
            cells.append(f"{agg * 1e3:.1f} ms ({sel / agg:.2f}x)")
        label = "`b0ae2f8`" if build == "base" else "this version"
        row = f"| {run} | {label} | " + " | ".join(cells) + " |"
        assert row in DOC, row
        if build == "new":
            for mode in ("adaptive", "fixed"):
                sweeps[mode].append(ratios["sweep", mode])
            all_hold.append(all(ratios["default", md] <= 2.0 and ratios["out", md] <= 1.5
                                and ratios["sweep", md] >= 5 for md in ("adaptive", "fixed")))
    readme = " ".join(README.split())
    for mode in ("adaptive", "fixed"):
        listed = ", ".join(f"{r:.2f}x" for r in sweeps[mode][:-1]) + f" and {sweeps[mode][-1]:.2f}x"
        assert listed in readme, (mode, listed)
    assert sum(r >= 5 for r in sweeps["adaptive"]) == 5 and sum(r >= 5 for r in sweeps["fixed"]) == 4
    assert "target in five and four runs of five" in readme
    assert all_hold == [False, False, False, False, True] and "in run 5 every memory-speed target held" in readme


def test_avx512_probe_table_is_the_recorded_output() -> None:
    """The one-thread probe table of the AVX-512 section: each build's times as the raw output
    has them, in order."""
    raw = (ROOT / "docs" / "memspeed" / "time_aggregate_ab_avx512.txt").read_text()
    blocks = raw.split("== ")[1:]
    for build, label in (("base", "`b0ae2f8`"), ("new", "this version")):
        mine = [b for b in blocks if b.startswith(build)]
        assert len(mine) == 3
        ad = [b.split("Adaptive: best ")[1].split(" ms")[0] for b in mine]
        fx = [b.split("Fixed: best ")[1].split(" ms")[0] for b in mine]
        assert f"| {label} | {', '.join(ad)} ms | {', '.join(fx)} ms |" in DOC, build


def test_paired_rounds_are_the_recorded_runs() -> None:
    """The table of "Paired rounds": every cell recomputed from the eight raw runs (each ratio
    the median of the per-round ratios the bench stored), the verdicts the bench stored, and the
    doc's claim that every target holds in every run, paired, but not unpaired."""
    files = [f"memspeed_paired_only_2026-12-15_run{i}.json" for i in range(1, 6)]
    files += [f"memspeed_paired_2026-12-15_run{i}.json" for i in range(1, 4)]
    held, unpaired_sweeps = 0, []
    for run, name in enumerate(files, start=1):
        data = json.loads((ROOT / "docs" / "memspeed" / name).read_text())
        m = {b["name"]: b for b in data["benchmarks"]}
        cells, ok = [], []
        for mode in ("adaptive", "fixed"):
            info = m[f"test_memspeed_10m_paired[{mode}]"]["extra_info"]
            for impl, limit in (("default", 2.0), ("out", 1.5)):
                t = info["targets"][impl]
                assert t["ratio"] == info["paired_ratio"][impl]
                cells.append(f"{t['ratio']:.2f}x")
                ok.append(t["holds"] == (t["ratio"] <= limit) and t["holds"])
        for mode in ("adaptive", "fixed"):
            info = m[f"test_porto_sweep_100_paired[{mode}]"]["extra_info"]
            cells.append(f"{info['paired_speedup']:.2f}x")
            ok.append(info["paired_speedup"] >= 5.0)
        row = f"| {run} | " + " | ".join(cells) + " |"
        assert row in DOC, row
        held += all(ok)
        if "test_porto_sweep_100[select_x100-fixed]" in m:
            med = {k: v["stats"]["median"] for k, v in m.items()}
            sweep = med["test_porto_sweep_100[select_x100-fixed]"] / med["test_porto_sweep_100[aggregate_x100-fixed]"]
            unpaired_sweeps.append(sweep)
            assert f"{sweep:.2f}x" in DOC
    assert held == 8 and "every target holds in all eight runs" in DOC
    assert min(unpaired_sweeps) < 5.0 and "Fixed sweep fell under 5x once" in DOC
