"""One ``aggregate`` over the 100 Porto wind scenarios of ``test_memspeed_bench.py``, median of 9,
for an A/B of two builds on one machine: run it under each build's venv, interleaved
(``for i in 1 2 3; do old/bin/python benches/ab_aggregate.py old; new/bin/python
benches/ab_aggregate.py new; done``). The inputs are cached in ``$TMPDIR/sdaas_porto_100.npz``
(needs ``SDAAS_NETWORKS`` the first time)."""

from __future__ import annotations

import os
import sys
import tempfile
import time
from typing import Callable

import numpy as np

import sdaas_fast as sf
from sdaas_fast.selection import aggregate


def inputs() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    path = os.path.join(tempfile.gettempdir(), "sdaas_porto_100.npz")
    if not os.path.exists(path):
        sky = sf.datasets.resolve("porto")
        ws = [sky.paper_wind(seed=k).wind for k in range(100)]
        model = sf.EnergyModel()
        W = np.stack([w.select_speed_mps for w in ws if w is not None])
        D = np.stack([w.codes_for(model.table) for w in ws if w is not None])
        np.savez(path, L=np.ascontiguousarray(sky.length_m, dtype=np.float64), W=W, D=D)
    z = np.load(path)
    return z["L"], z["W"], z["D"]


def median_ms(f: Callable[[], object], rounds: int = 9) -> float:
    f()
    ts = []
    for _ in range(rounds):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return 1e3 * float(np.median(ts))


if __name__ == "__main__":
    L, W, D = inputs()
    label = sys.argv[1] if len(sys.argv) > 1 else sf.__version__
    print(label, " ".join(f"{m} {median_ms(lambda: aggregate(L, (W, D), mode=m)):.1f}"
                          for m in ("adaptive", "fixed")))
