"""Issue 11, the smaller items: per-drone lists give the swarm size, a shortened formation row
is blamed on itself, a length column in another unit gets a clear message, the Fixed wind
direction has a name form, and the docs cite files the repository has."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import sdaas_fast as sf
from sdaas_fast import InputError

ROOT = Path(__file__).resolve().parents[1]


def test_swarm_infers_its_size_from_per_drone_lists() -> None:
    assert sf.Swarm(payload_kg=[0.2, 0.5, 0.0]).n_drones == 3
    assert sf.Swarm(battery_level=[1.0, 0.8], reserve=[0.1, 0.1]).n_drones == 2
    assert sf.Swarm().n_drones == 5 and sf.Swarm(payload_kg=0.3).n_drones == 5
    assert sf.Swarm(n_drones=4, payload_kg=0.1).n_drones == 4
    with pytest.raises(InputError, match=r"per-drone lists have different lengths \{'payload_kg': 3, 'reserve': 2\}") as e:
        sf.Swarm(payload_kg=[0.2, 0.5, 0.0], reserve=[0.0, 0.0])
    assert e.value.arg == "n_drones"
    with pytest.raises(InputError, match="payload_kg"):
        sf.Swarm(n_drones=5, payload_kg=[0.2, 0.5, 0.0])


@pytest.mark.parametrize("formation,direction", [("column", "front"), ("vee", "front"), ("diamond", "left")])
def test_a_shortened_row_is_blamed_on_itself(formation: str, direction: str) -> None:
    d = sf.FormationTable.paper().to_dict()
    d["drag_newton"][formation][direction] = d["drag_newton"][formation][direction][:4]
    with pytest.raises(InputError, match=rf"drag_newton\.{formation}\.{direction}: expected 5 values"):
        sf.FormationTable.from_dict(d)


def test_length_in_another_unit_gets_a_clear_message(tmp_path: Path) -> None:
    nodes, edges = tmp_path / "k_nodes.csv", tmp_path / "k_edges.csv"
    nodes.write_text("id,lat,lon\n0,55.0,12.0\n1,55.001,12.0\n")
    edges.write_text("u,v,length_km\n0,1,0.11\n")
    with pytest.raises(InputError, match="column 'length_km' is not read: .* in metres from a 'length_m'") as e:
        sf.io.read_csv(nodes, edges)
    assert e.value.arg == "edges"
    p = subprocess.run([sys.executable, "-m", "sdaas_fast.cli", "info", str(edges)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "column 'length_km' is not read" in p.stderr and len(p.stderr.splitlines()) == 1
    edges.write_text("u,v,length_m,length_km\n0,1,110,0.11\n")  # with metres too: the metres are read
    assert sf.io.read_csv(nodes, edges).length_m[0] == 110.0


def test_fixed_wind_dir_has_a_name_form() -> None:
    sky = sf.datasets.copenhagen().paper_wind(seed=0)
    f = sf.select(sky, mode="fixed")
    assert f.fixed_wind_dir is not None and f.fixed_wind_dir_name == f.directions[f.fixed_wind_dir]
    assert f.fixed_wind_dir_name in ("front", "right", "left")
    assert sf.select(sky).fixed_wind_dir_name is None


def test_docs_cite_files_that_exist() -> None:
    files = [*ROOT.glob("docs/*.md"), ROOT / "README.md", *ROOT.glob("python/sdaas_fast/**/*.py"), *ROOT.glob("tests/*.py")]
    bad = [f"{p.relative_to(ROOT)}:{n}" for p in files for n, line in enumerate(p.read_text().splitlines(), 1)
           if "MODEL.md" in line and p.name != "test_small_items.py"]
    assert bad == [], "MODEL.md does not exist (docs/model.md does): " + ", ".join(bad)
    cited = {m for p in files for m in re.findall(r"docs/[a-z_]+\.md", p.read_text())}
    missing = sorted(c for c in cited if not (ROOT / c).is_file())
    assert missing == [], missing


def test_plot_selection_and_routes(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    sky = sf.datasets.copenhagen().paper_wind(seed=0)
    res = sf.select(sky, swarm=sf.Swarm(payload_kg=2.0, battery_level=0.4))
    fig, ax = sf.plot.selection(sky, res, path=tmp_path / "sel.png", dpi=60)
    assert (tmp_path / "sel.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "not selected" in [t.get_text() for t in ax.get_legend().get_texts()]
    st = sf.Stations.random(sky, seed=0)
    batch = sf.compose_many(sky, [(0, 1500), ((55.68, 12.57), 2311)], stations=st, progress=False)
    assert batch[1].source_snap_m is not None and batch[1].source == sky.nearest_node(55.68, 12.57)[0]
    fig, ax = sf.plot.routes(sky, batch, stations=st, path=tmp_path / "r.svg")
    assert (tmp_path / "r.svg").read_text().lstrip().startswith("<?xml")
    bare = sf.Skyway.from_arrays([0, 1], [1, 2], [10.0, 20.0])
    with pytest.raises(InputError, match="a map needs node coordinates"):
        sf.plot.routes(bare, sf.compose(bare, 0, 2))
    with pytest.raises(TypeError, match="result: expected a SelectionResult"):
        sf.plot.selection(sky, batch)  # type: ignore[arg-type]
