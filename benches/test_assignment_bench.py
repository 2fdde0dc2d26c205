"""Who flies where (issue 14): ``assignment="best"`` beside ``"fixed"`` at 1M services.

Run: ``pytest benches/test_assignment_bench.py --benchmark-only`` (release build for the
published numbers). One group per (mode, objective, swarm), so one run prints ``fixed`` and
``best`` side by side; the target is ``best`` <= 2x ``fixed``. Two swarms: the paper's (alike
drones: the identity is optimal, the kernel's cheap path) and a heterogeneous one (battery levels
0.5-1, mixed payloads: drones move).
"""

from __future__ import annotations

import numpy as np
import pytest

import sdaas_fast as sf
from conftest import services

N = 1_000_000
SWARMS = {
    "paper": sf.Swarm(),
    "hetero": sf.Swarm(battery_level=[0.5, 1.0, 0.8, 0.65, 0.9], payload_kg=[0.0, 0.5, 0.2, 0.0, 0.5]),
}


@pytest.mark.parametrize("swarm", list(SWARMS))
@pytest.mark.parametrize("objective", ["energy", "reserve"])
@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize("assignment", ["fixed", "best"])
def test_assignment_1m(benchmark, assignment: str, mode: str, objective: str, swarm: str) -> None:  # type: ignore[no-untyped-def]
    L, W, D = services(N)
    model = sf.EnergyModel(swarm=SWARMS[swarm])
    benchmark.group = f"assignment {mode} {objective} {swarm} n={N:,}"
    benchmark.extra_info["services"] = N
    r = benchmark.pedantic(lambda: sf.select(L, W, D, mode=mode, objective=objective, model=model,
                                             assignment=assignment),  # type: ignore[arg-type]
                           rounds=10, iterations=1, warmup_rounds=1)
    assert len(r) == N
    if assignment == "best":
        assert r.assignment is not None and r.assignment.shape == (N, 5)
    else:
        assert r.assignment is None
    assert np.isfinite(r.energy_j[r.selected]).all()
