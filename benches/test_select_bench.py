"""Selection throughput: the Rust core beside the numpy-vectorized version and the pure-Python
reference, and beside a plain numpy copy of the same input arrays (the memory-bandwidth floor).

Run: ``pytest benches --benchmark-only`` (release build). One group per (mode, size), so one run
prints the implementations side by side; compare ratios within a run, not across machines.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import sdaas_fast as sf
from conftest import services

SIZES = [3_744, 1_000_000, 10_000_000]
# the reference takes ~5 us per service: 10M services is about a minute, so one round there
MAX_REFERENCE = int(os.environ.get("SDAAS_BENCH_MAX_REFERENCE", 10_000_000))


def _rounds(n: int, slow: bool) -> dict:
    if slow:
        return {"rounds": 1 if n >= 1_000_000 else 5, "iterations": 1, "warmup_rounds": 0}
    return {"rounds": 3 if n >= 10_000_000 else (10 if n >= 1_000_000 else 200), "iterations": 1, "warmup_rounds": 1}


IMPLS = {
    "rust": lambda L, W, D, mode: sf.select(L, W, D, mode=mode),
    "rust-1thread": lambda L, W, D, mode: sf.select(L, W, D, mode=mode, threads=1),
    "numpy": lambda L, W, D, mode: sf.reference.vectorized.select(L, W, D, mode=mode),
    "reference": lambda L, W, D, mode: sf.reference.select(L, W, D, mode=mode),
}


@pytest.mark.parametrize("n", SIZES, ids=lambda n: f"n={n}")
@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
@pytest.mark.parametrize("impl", list(IMPLS))
def test_select(benchmark, impl: str, mode: str, n: int) -> None:  # type: ignore[no-untyped-def]
    if impl == "reference" and n > MAX_REFERENCE:
        pytest.skip(f"reference limited to {MAX_REFERENCE} services (SDAAS_BENCH_MAX_REFERENCE)")
    L, W, D = services(n)
    benchmark.group = f"select {mode} n={n:,}"
    benchmark.extra_info["services"] = n
    fn = IMPLS[impl]
    result = benchmark.pedantic(fn, args=(L, W, D, mode), **_rounds(n, impl == "reference"))
    assert len(result) == n and result.n_selected > 0.5 * n


@pytest.mark.parametrize("n", SIZES, ids=lambda n: f"n={n}")
@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
def test_copy_inputs(benchmark, mode: str, n: int) -> None:  # type: ignore[no-untyped-def]
    """Floor: numpy copying the three input arrays once (read 24 B + write 24 B per service)."""
    L, W, D = services(n)
    benchmark.group = f"select {mode} n={n:,}"
    benchmark.extra_info["services"] = n
    benchmark.pedantic(lambda: (L.copy(), W.copy(), D.copy()), **_rounds(n, False))


@pytest.mark.parametrize("objective", ["energy", "reserve"])
def test_objectives_1m(benchmark, objective: str) -> None:  # type: ignore[no-untyped-def]
    L, W, D = services(1_000_000)
    benchmark.group = "objective adaptive n=1,000,000"
    r = benchmark.pedantic(lambda: sf.select(L, W, D, objective=objective), rounds=10, iterations=1, warmup_rounds=1)
    assert r.n_selected > 0
