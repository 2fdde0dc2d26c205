"""Shipped datasets: the real Copenhagen networks, their attribution, and the main job on them."""

from __future__ import annotations

import gzip
from pathlib import Path

import pytest

import sdaas_fast
from sdaas_fast import datasets

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
PACKAGE = Path(sdaas_fast.__file__).resolve().parent


def test_available_and_files_inside_the_package() -> None:
    assert datasets.available() == ["copenhagen-2732", "copenhagen-full", "london-2732", "london-full"]
    for name in datasets.available():
        nodes, edges = datasets.files(name)
        assert nodes.is_file() and edges.is_file()
        assert PACKAGE in nodes.resolve().parents
        with gzip.open(nodes, "rt") as f:
            assert f.readline().strip() == "id,lat,lon,osmid"
        with gzip.open(edges, "rt") as f:
            assert f.readline().strip() == "u,v,length_m,highway"
    with pytest.raises(ValueError, match="unknown network 'paris'"):
        datasets.files("paris")


@pytest.mark.parametrize("part,nodes,roads", [("2732", 2732, 3744), ("full", 4679, 6274)])
def test_copenhagen(part: str, nodes: int, roads: int) -> None:
    sky = datasets.copenhagen(part)
    assert (sky.n_nodes, sky.n_roads, sky.n_services, sky.n_components) == (nodes, roads, 2 * roads, 1)
    assert sky.name == f"copenhagen-{part}"
    assert sky.has_coordinates and sky.dropped == {} and sky.zero_length_roads.size == 0
    s = sky.summary()
    assert 60 < s["length_median_m"] < 75  # shared/data/README.md: 65 m and 69 m
    assert 55.6 < s["bbox"][0] < s["bbox"][2] < 55.8 and 12.4 < s["bbox"][1] < s["bbox"][3] < 12.7


def test_the_2732_piece_is_inside_the_full_network() -> None:
    piece, full = datasets.copenhagen("2732"), datasets.copenhagen("full")
    assert set(piece.node_ids.tolist()) <= set(full.node_ids.tolist())


def test_bad_part() -> None:
    with pytest.raises(ValueError, match=r"part: expected one of \('2732', 'full'\), got 'half'"):
        datasets.copenhagen("half")


def test_attribution() -> None:
    assert "© OpenStreetMap contributors" in datasets.ATTRIBUTION and "ODbL 1.0" in datasets.ATTRIBUTION
    note = datasets.attribution()
    assert "© OpenStreetMap contributors, ODbL 1.0" in note and "opendatacommons.org/licenses/odbl" in note


@pytest.mark.parametrize("part,nodes,roads", [("2732", 2732, 3406), ("full", 3888, 4866)])
def test_london(part: str, nodes: int, roads: int) -> None:
    sky = datasets.london(part)
    assert (sky.n_nodes, sky.n_roads, sky.n_services) == (nodes, roads, 2 * roads)
    assert sky.name == f"london-{part}" and sky.has_coordinates
    s = sky.summary()
    assert 51.4 < s["bbox"][0] < s["bbox"][2] < 51.6 and -0.2 < s["bbox"][1] < s["bbox"][3] < 0.0
    assert datasets.resolve("london").name == "london-full" and datasets.resolve("london-2732").n_nodes == 2732
    piece = datasets.london("2732")
    assert set(piece.node_ids.tolist()) <= set(datasets.london("full").node_ids.tolist())
    assert "london_all_2732_nodes.csv.gz" in datasets.attribution()


@pytest.mark.parametrize("stem", ["copenhagen_drive_2732", "copenhagen_drive", "london_all_2732", "london_all"])
def test_shipped_files_are_the_shared_data(stem: str) -> None:
    src = SHARED / "data" / "networks"
    if not src.is_dir():
        pytest.skip("../shared is not beside the checkout")
    for kind in ("nodes", "edges"):
        shipped = PACKAGE / "data" / "networks" / f"{stem}_{kind}.csv.gz"
        assert gzip.decompress(shipped.read_bytes()) == gzip.decompress((src / f"{stem}_{kind}.csv.gz").read_bytes())


def test_main_job_on_the_embedded_default() -> None:
    sky = datasets.copenhagen()
    sky = sky.paper_wind(seed=0)
    for mode in ("adaptive", "fixed"):
        r = sdaas_fast.select(sky, mode=mode)
        c = r.counts()
        assert c["total"] == 7488 and c["selected"] + c["battery"] + c["unsafe wind"] == 7488
        assert c["selected"] > 7000 and r.total_energy_j() > 0
    # Adaptive picks the best formation per service: never more energy than Fixed on a service both keep
    a, f = sdaas_fast.select(sky, mode="adaptive"), sdaas_fast.select(sky, mode="fixed")
    both = a.selected & f.selected
    assert (a.energy_j[both] <= f.energy_j[both] * (1 + 1e-12)).all()
