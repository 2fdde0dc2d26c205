#!/usr/bin/env python3
"""Compare two `sdaas reproduce` output folders: every CSV of the first must be in the second (which
may add new ones) and hold the same rows, apart from the
timing columns (`seconds`, `services_per_second`), which differ from run to run.

    python scripts/compare_reproduce.py BEFORE_DIR AFTER_DIR

Exits 0 when they agree and prints what differs otherwise (exit 1). Standard library only, so it
runs against any two versions of the package. Numbers are compared as the text the CSV holds:
the same computation gives the same digits.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

TIMING_COLUMNS = frozenset({"seconds", "services_per_second"})


def _rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames or []), list(reader)


def compare(before: Path, after: Path) -> list[str]:
    """What differs between the CSVs of two reproduce folders (empty when they agree)."""
    problems: list[str] = []
    names_a = sorted(p.name for p in before.glob("*.csv"))
    names_b = sorted(p.name for p in after.glob("*.csv"))
    if not names_a:
        problems.append(f"{before}: no CSV files")
    missing = sorted(set(names_a) - set(names_b))
    if missing:
        # a later version may add CSVs (assignment.csv, issue 14); it may not drop or change one
        problems.append(f"CSV files missing: {missing} (before {names_a}, after {names_b})")
    for name in sorted(set(names_a) & set(names_b)):
        cols_a, rows_a = _rows(before / name)
        cols_b, rows_b = _rows(after / name)
        if cols_a != cols_b:
            problems.append(f"{name}: columns {cols_a} vs {cols_b}")
            continue
        if len(rows_a) != len(rows_b):
            problems.append(f"{name}: {len(rows_a)} rows vs {len(rows_b)}")
            continue
        keep = [c for c in cols_a if c not in TIMING_COLUMNS]
        for k, (ra, rb) in enumerate(zip(rows_a, rows_b)):
            diff = [f"{c}: {ra[c]!r} vs {rb[c]!r}" for c in keep if ra[c] != rb[c]]
            if diff:
                problems.append(f"{name} row {k + 1}: " + "; ".join(diff))
    return problems


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    problems = compare(Path(argv[0]), Path(argv[1]))
    for p in problems:
        print(p)
    if not problems:
        print(f"same CSVs apart from the timing columns ({', '.join(sorted(TIMING_COLUMNS))})")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
