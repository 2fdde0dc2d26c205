"""Execution time of Fixed and Adaptive against network size (the paper's Fig. "Fixed vs Adaptive
Algorithms Execution Times"), on real networks: connected sub-networks of Copenhagen of growing
size, the shipped 2,732-node piece, the full network, and Porto (62,764 nodes) with two
sub-networks when ../shared has it. Rust beside numpy and the pure-Python reference, grouped per
network so one run prints them side by side.

Run: ``pytest benches --benchmark-only -k network``.
"""

from __future__ import annotations

from functools import cache

import pytest

import sdaas_fast as sf
from conftest import SHARED
from sdaas_fast.experiments.reproduce import connected_subnetwork

PORTO = SHARED / "porto_drive_edges.csv.gz"
NETWORKS = ["copenhagen[250]", "copenhagen[1000]", "copenhagen-2732", "copenhagen-full", "porto[10000]", "porto[30000]", "porto"]


@cache
def network(name: str) -> tuple[sf.Skyway, tuple]:
    if name.startswith("porto"):
        if not PORTO.is_file():
            pytest.skip("Porto is not in ../shared")
        base = sf.io.read_csv(SHARED / "porto_drive_nodes.csv.gz", PORTO, name="porto")
    else:
        base = sf.datasets.copenhagen("2732" if name == "copenhagen-2732" else "full")
    sky = connected_subnetwork(base, int(name.split("[")[1][:-1]), name=name) if "[" in name else base
    w = sf.paper_wind(sky, seed=2020)
    return sky, (sky.length_m, w.select_speed_mps, w.codes_for(sf.FormationTable.paper()))


IMPLS = {"rust": sf.select, "numpy": sf.reference.vectorized.select, "reference": sf.reference.select}


@pytest.mark.parametrize("name", NETWORKS)
@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
@pytest.mark.parametrize("impl", list(IMPLS))
def test_network(benchmark, impl: str, mode: str, name: str) -> None:  # type: ignore[no-untyped-def]
    sky, (L, W, D) = network(name)
    benchmark.group = f"network {name} ({sky.n_nodes:,} nodes, {sky.n_services:,} services)"
    benchmark.extra_info.update(nodes=sky.n_nodes, services=sky.n_services)
    rounds = 3 if impl == "reference" else 50
    r = benchmark.pedantic(IMPLS[impl], args=(L, W, D), kwargs={"mode": mode}, rounds=rounds, iterations=1, warmup_rounds=1)
    assert len(r) == sky.n_services
