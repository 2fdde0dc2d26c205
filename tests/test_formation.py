"""The paper is the first oracle: Tables 3 and 4, the derived upwash terms, and the best
formation per wind direction (docs/model.md, "Formation table")."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import FormationTable

# Table 4 of the paper, as printed (W), rows column/front/echelon/vee/diamond, cols front/right/left.
TABLE4 = np.array([
    [1858.78, 3235.33, 3237.27],
    [2869.90, 1498.56, 1500.64],
    [1576.44, 1579.35, 1578.85],
    [1337.69, 3121.24, 3131.37],
    [1367.50, 1365.35, 1354.63],
])
# Table 3's printed "Avg Drag" rows (N).
AVG_DRAG = np.array([
    [95.87, 184.11, 184.24],
    [183.97, 96.06, 96.19],
    [169.21, 169.40, 169.37],
    [153.91, 268.24, 268.89],
    [144.18, 144.04, 143.36],
])


def test_paper_table_shape_and_names() -> None:
    t = FormationTable.paper()
    assert t.formations == ("column", "front", "echelon", "vee", "diamond")
    assert t.directions == ("front", "right", "left")
    assert t.n_drones == 5
    assert t.drag_n.shape == (5, 3, 5)
    assert t.reference_wind_speed_mps == 9.35 and t.drone_speed_mps == 15.6


def test_packaged_table_equals_shared_transcription(shared: Path) -> None:
    """The shipped data is the project's checked transcription of Table 3, value for value."""
    data = json.loads((shared / "data/formations/alkouz2020.json").read_text())
    t = FormationTable.paper()
    for i, f in enumerate(t.formations):
        for j, d in enumerate(t.directions):
            assert t.drag_n[i, j].tolist() == data["drag_newton"]["values"][f][d]


def test_table3_average_rows() -> None:
    t = FormationTable.paper()
    np.testing.assert_allclose(t.drag_n.mean(axis=2), AVG_DRAG, atol=0.005)


def test_table4_from_table3_plus_upwash() -> None:
    """All 15 values of Table 4 within 0.05 W, from Table 3 x 15.6 m/s + U_f, through the public API."""
    t = FormationTable.paper()
    got = np.array([[t.swarm_power(f, d, 9.35) for d in t.directions] for f in t.formations])
    assert np.max(np.abs(got - TABLE4)) < 0.05
    np.testing.assert_allclose(t.power_table(), got)
    # the default wind speed is the table's reference speed
    assert t.swarm_power("vee", "front") == pytest.approx(got[3, 0])


def test_upwash_terms_are_derived_from_the_tables() -> None:
    """U_f = Table 4 - avg drag x v is one constant per formation, the same for all three
    directions (to the tables' rounding), and the shipped values are those constants."""
    t = FormationTable.paper()
    derived = TABLE4 - t.drag_n.mean(axis=2) * 15.6  # (5, 3)
    assert np.all(np.ptp(derived, axis=1) < 0.05)  # one constant per formation
    np.testing.assert_allclose(t.upwash_w[:, 0], derived.mean(axis=1), atol=0.005)
    assert np.all(t.upwash_w == t.upwash_w[:, :1])  # shared by all drones
    # docs/model.md's values, to 0.1 W
    np.testing.assert_array_equal(np.round(t.upwash_w[:, 0], 1), [363.2, 0.0, -1063.3, -1063.3, -881.7])


def test_every_drone_power_positive() -> None:
    assert np.all(FormationTable.paper().aero_power_w > 0)


@pytest.mark.parametrize(
    "objective, expected",
    [
        ("energy", {"front": "vee", "right": "diamond", "left": "diamond"}),
        ("reserve", {"front": "vee", "right": "echelon", "left": "echelon"}),
    ],
)
def test_best_formation_per_direction(objective: str, expected: dict[str, str]) -> None:
    t = FormationTable.paper()
    assert {d: t.best_formation(d, objective=objective) for d in t.directions} == expected
    # the same through the Rust selection kernel (Adaptive), one service per direction
    r = sf.select([100.0, 100.0, 100.0], [9.35] * 3, [0, 1, 2], objective=objective)
    assert dict(zip(t.directions, r.formation_names)) == expected


def test_worst_drone_powers_quoted_in_model_md() -> None:
    p = FormationTable.paper().aero_power_w.max(axis=2)  # (formation, direction)
    # vee 1813.5 W front, echelon 1860.0 W right, 1860.9 W left (docs/model.md, "Formation table")
    assert p[3, 0] == pytest.approx(1813.5, abs=0.1)
    assert p[2, 0] == pytest.approx(1860.0, abs=0.1)
    assert p[2, 1] == pytest.approx(1860.0, abs=0.1)
    assert p[1, 1] == pytest.approx(2087.0, abs=0.1)
    assert p[4, 1] == pytest.approx(2165.0, abs=0.1)
    assert p[2, 2] == pytest.approx(1860.9, abs=0.1)
    assert p[1, 2] == pytest.approx(2093.8, abs=0.1)
    assert p[4, 2] == pytest.approx(2129.1, abs=0.1)


def test_paper_statement_drag_only_best_is_column_and_front() -> None:
    """"the best formation that reduces the drag forces when the wind comes from the front is the
    Column formation ... the Front formation performed best when the wind is coming from the right
    or left" (drag only, before upwash)."""
    t = FormationTable.paper()
    avg = t.drag_n.mean(axis=2)
    assert [t.formations[i] for i in avg.argmin(axis=0)] == ["column", "front", "front"]


def test_drone_power_scales_with_wind() -> None:
    t = FormationTable.paper()
    ref = t.drone_power("vee", "front")
    np.testing.assert_allclose(t.drone_power("vee", "front", 12.0), 2 * ref)  # Beaufort 6
    np.testing.assert_allclose(t.drone_power("vee", "front", 6.0), 0.5 * ref)  # Beaufort 4
    np.testing.assert_allclose(t.drone_power("vee", "front", 4.675, scaling="quadratic"), 0.25 * ref)
    with pytest.raises(ValueError, match="wind_speed_mps"):
        t.drone_power("vee", "front", -1.0)
    with pytest.raises(ValueError, match="formation: unknown name 'goose'"):
        t.swarm_power("goose", "front")
    with pytest.raises(ValueError, match="direction"):
        t.swarm_power("vee", "behind")


def _user_table() -> dict:
    return {
        "formations": ["line", "wedge"],
        "directions": ["front", "side"],
        "reference_wind_speed_mps": 8.0,
        "drone_speed_mps": 10.0,
        "drag_newton": {
            "line": {"front": [5.0, 4.0, 4.0], "side": [12.0, 12.0, 12.0]},
            "wedge": {"front": [9.0, 6.0, 6.0], "side": [8.0, 7.0, 9.0]},
        },
        "upwash_watt": {"line": 0.0, "wedge": [-10.0, -20.0, -20.0]},
    }


def test_user_table_json_and_toml_round_trip(tmp_path: Path) -> None:
    data = _user_table()
    p = tmp_path / "t.json"
    p.write_text(json.dumps(data))
    t = FormationTable.load(p)
    assert t.n_drones == 3 and t.formations == ("line", "wedge")
    np.testing.assert_array_equal(t.upwash_w, [[0, 0, 0], [-10, -20, -20]])
    toml = tmp_path / "t.toml"
    toml.write_text(
        'formations = ["line", "wedge"]\ndirections = ["front", "side"]\n'
        "reference_wind_speed_mps = 8.0\ndrone_speed_mps = 10.0\n"
        "[drag_newton.line]\nfront = [5.0, 4.0, 4.0]\nside = [12.0, 12.0, 12.0]\n"
        "[drag_newton.wedge]\nfront = [9.0, 6.0, 6.0]\nside = [8.0, 7.0, 9.0]\n"
        "[upwash_watt]\nline = 0.0\nwedge = [-10.0, -20.0, -20.0]\n"
    )
    t2 = FormationTable.load(toml)
    np.testing.assert_array_equal(t.drag_n, t2.drag_n)
    np.testing.assert_array_equal(t.upwash_w, t2.upwash_w)
    t3 = FormationTable.from_dict(t.to_dict())
    np.testing.assert_array_equal(t3.drag_n, t.drag_n)
    # and it selects, with a 3-drone swarm
    r = sf.select([50.0, 50.0], [8.0, 8.0], ["front", "side"], table=t, swarm=sf.Swarm(n_drones=3))
    assert r.formation_names.tolist() == ["line", "wedge"]


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.update(formations=["line", "line"]), "formations: duplicate name 'line'"),
        (lambda d: d.update(directions=[]), "directions: expected a non-empty list"),
        (lambda d: d["drag_newton"]["wedge"].update(side=[1.0, 2.0]), r"drag_newton.wedge.side: expected 3 values \(one per drone, as drag_newton.line.front\)"),
        (lambda d: d.update(swarm_size=4), r"drag_newton.line.front: expected 4 values \(one per drone, as swarm_size\)"),
        (lambda d: d["drag_newton"]["line"].update(front=[1.0, -2.0, 1.0]), r"drag_newton.line.front\[1\]: drag must be >= 0"),
        (lambda d: d["drag_newton"]["line"].update(front=[1.0, float("nan"), 1.0]), r"drag_newton.line.front\[1\]: expected a finite"),
        (lambda d: d["drag_newton"]["line"].update(front=[1.0, "x", 1.0]), r"drag_newton.line.front\[1\]"),
        (lambda d: d["drag_newton"].pop("wedge"), "drag_newton: missing formation 'wedge'"),
        (lambda d: d["drag_newton"]["wedge"].pop("side"), "drag_newton.wedge: missing direction 'side'"),
        (lambda d: d["drag_newton"].update(kite={}), "drag_newton: unknown formation 'kite'"),
        (lambda d: d["upwash_watt"].update(wedge=[1.0]), r"upwash_watt.wedge: expected 3 values"),
        (lambda d: d["upwash_watt"].update(line=float("inf")), r"upwash_watt.line: expected a finite"),
        (lambda d: d["upwash_watt"].update(line=-1000.0), r"upwash_w\['line'\]: drone 0 .* < 0"),
        (lambda d: d.update(drone_speed_mps=0), "drone_speed_mps: must be finite and > 0"),
        (lambda d: d.update(reference_wind_speed_mps=-3), "reference_wind_speed_mps: must be finite and > 0"),
        (lambda d: d.update(swarm_size=65), "swarm_size: expected an integer 1 to 64"),
        (lambda d: d.pop("drag_newton"), "drag_newton: missing"),
    ],
)
def test_user_table_validation_names_the_field(mutate, message: str) -> None:  # type: ignore[no-untyped-def]
    data = _user_table()
    mutate(data)
    with pytest.raises(ValueError, match=message):
        FormationTable.from_dict(data)


def test_swarm_sizes_1_to_64() -> None:
    for n in (1, 64):
        t = FormationTable(formations=("a",), directions=("front",), drag_n=np.ones((1, 1, n)), upwash_w=np.zeros(1))
        r = sf.select([10.0], [5.0], [0], table=t, swarm=sf.Swarm(n_drones=n), return_drone_energy=True)
        assert r.drone_energy_j is not None and r.drone_energy_j.shape == (1, n)
    with pytest.raises(ValueError, match="1 to 64"):
        FormationTable(formations=("a",), directions=("front",), drag_n=np.ones((1, 1, 65)), upwash_w=np.zeros(1))


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="formation table not found"):
        FormationTable.load(tmp_path / "missing.json")
    p = tmp_path / "t.yaml"
    p.write_text("x")
    with pytest.raises(ValueError, match="expected a .json or .toml file"):
        FormationTable.load(p)


def test_swarm_size_mismatch_is_an_error() -> None:
    with pytest.raises(ValueError, match="swarm: has 3 drones but the formation table describes 5"):
        sf.select([1.0], [1.0], [0], swarm=sf.Swarm(n_drones=3))
