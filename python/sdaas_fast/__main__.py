"""``python -m sdaas_fast``: a short demo of the core.

Prints the paper's Table 4 computed from Table 3 and the upwash terms, beside the printed values;
the best formation per wind direction under both objectives; then runs Fixed and Adaptive
selection on random services under random wind and prints what they kept.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Literal

import numpy as np

from ._version import __version__
from .energy.formation import FormationTable
from .selection import select


def _table4(table: FormationTable) -> str:
    computed = table.power_table()
    lines = ["Table 4: average per-drone power from drag and upwash/downwash at 9.35 m/s (W)",
             f"  {'formation':<10}" + "".join(f"{d:>28}" for d in table.directions),
             f"  {'':<10}" + "".join(f"{'model / printed / diff':>28}" for _ in table.directions)]
    for i, f in enumerate(table.formations):
        cells = []
        for j in range(len(table.directions)):
            p = table.printed_power_w
            printed = f"{p[i, j]:.2f}" if p is not None else "-"
            diff = f"{computed[i, j] - p[i, j]:+.2f}" if p is not None else ""
            cells.append(f"{computed[i, j]:.2f} / {printed} / {diff}")
        lines.append(f"  {f:<10}" + "".join(f"{c:>28}" for c in cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sdaas_fast",
        description="Demo of sdaas_fast: the paper's tables, the best formations, and a random selection run.",
    )
    parser.add_argument("--services", type=int, default=1_000_000, help="number of random services (default 1,000,000)")
    parser.add_argument("--seed", type=int, default=2020, help="random seed (default 2020)")
    args = parser.parse_args(argv)
    if args.services < 0:
        parser.error("--services must be >= 0")

    table = FormationTable.paper()
    print(f"sdaas_fast {__version__}: formation-based selection of drone swarm services\n")
    print(_table4(table))
    print("\nBest formation per relative wind direction (paper's DJI Phantom 3 swarm of 5):")
    objectives: tuple[tuple[Literal["energy", "reserve"], str], ...] = (
        ("energy", "least swarm energy"), ("reserve", "largest worst-drone reserve"))
    for objective, what in objectives:
        best = ", ".join(f"{d} -> {table.best_formation(d, objective=objective)}" for d in table.directions)
        print(f"  {objective:<8} ({what}): {best}")

    rng = np.random.default_rng(args.seed)
    n = args.services
    length = rng.lognormal(np.log(65.0), 0.8, n)  # m, like city road segments
    wind = rng.uniform(0.0, 14.5, n)  # m/s, some above the 13.8 m/s safety limit
    dirs = rng.integers(0, len(table.directions), n)
    print(f"\nSelection of {n:,} random services (lengths lognormal, median 65 m; wind uniform 0-14.5 m/s):")
    for mode in ("fixed", "adaptive"):
        t0 = time.perf_counter()
        r = select(length, wind, dirs, mode=mode)
        dt = time.perf_counter() - t0
        c = r.counts()
        extra = f", formation {r.fixed_formation_name} from mean wind {r.fixed_wind_speed:.2f} m/s" if mode == "fixed" and n else ""
        print(f"  {mode:<8}: {c['selected']:,} selected, {c['battery']:,} battery, {c['unsafe wind']:,} unsafe wind; "
              f"{r.total_energy_j() / 1e6:,.1f} MJ on selected; {dt * 1e3:.1f} ms{extra}")
        if mode == "adaptive" and n:
            names, counts = np.unique(r.formation_names[r.formation >= 0], return_counts=True)
            print("            formations used: " + ", ".join(f"{a} {b:,}" for a, b in zip(names, counts)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
