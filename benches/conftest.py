"""Benchmark inputs: real segment lengths (Copenhagen and Porto OpenStreetMap networks from
../shared when present, else a lognormal with the same median), seeded wind."""

from __future__ import annotations

import csv
import gzip
import os
from functools import cache
from pathlib import Path

import numpy as np

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "networks"

if "SDAAS_NETWORKS" not in os.environ and SHARED.is_dir():  # Porto for datasets.resolve("porto")
    os.environ["SDAAS_NETWORKS"] = str(SHARED)


@cache
def real_lengths() -> tuple[np.ndarray, str]:
    files = [SHARED / "copenhagen_drive_edges.csv.gz", SHARED / "porto_drive_edges.csv.gz"]
    if all(f.is_file() for f in files):
        out = []
        for f in files:
            with gzip.open(f, "rt", newline="") as fh:
                out.extend(float(row["length_m"]) for row in csv.DictReader(fh))
        return np.array(out), "Copenhagen + Porto OSM segment lengths"
    rng = np.random.default_rng(0)
    return rng.lognormal(np.log(69.0), 0.8, 100_000), "lognormal, median 69 m (shared data not found)"


@cache
def services(n: int, seed: int = 2020) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n directed services: lengths drawn from real segments; Beaufort class uniform 0-6, speed
    uniform inside it; direction uniform over front/right/left (the paper's synthesis)."""
    rng = np.random.default_rng(seed)
    pool, _ = real_lengths()
    length = rng.choice(pool, n)
    lo = np.array([0.0, 0.5, 1.6, 3.4, 5.5, 8.0, 10.8])
    hi = np.array([0.5, 1.6, 3.4, 5.5, 8.0, 10.8, 13.8])
    b = rng.integers(0, 7, n)
    wind = rng.uniform(lo[b], hi[b])
    dirs = rng.integers(0, 3, n)
    return length, wind, dirs
