"""The selection algorithms against hand computations and the paper's statements."""

from __future__ import annotations

import numpy as np
import pytest

import sdaas_fast as sf
from sdaas_fast import FormationTable, Reason, Swarm, reference

TABLE4_VEE_FRONT = 1337.69  # W, printed
P0 = 245_145.6 / 1380  # W, base flight power of an unloaded Phantom 3 (23 min on 245,145.6 J)


def test_energy_by_hand() -> None:
    """156 m at 15.6 m/s is 10 s; Vee in a 9.35 m/s front wind: 5 drones x (P0 + Table 4) x 10 s."""
    r = sf.select([156.0], [9.35], ["front"], return_drone_energy=True)
    assert r.formation_names.tolist() == ["vee"]
    assert r.energy_j[0] == pytest.approx(5 * 10 * (P0 + TABLE4_VEE_FRONT), abs=5 * 10 * 0.05)
    t = FormationTable.paper()
    expected = 10 * (P0 + t.drag_n[3, 0] * 15.6 + t.upwash_w[3])
    np.testing.assert_allclose(r.drone_energy_j[0], expected, rtol=1e-12)  # type: ignore[index]
    assert r.drone_energy_j.sum() == pytest.approx(r.energy_j[0], rel=1e-12)  # type: ignore[union-attr]
    capacity = 4480 * 3.6 * 15.2
    assert r.worst_fraction[0] == pytest.approx(expected.max() / capacity, rel=1e-12)
    assert r.min_reserve_j[0] == pytest.approx(capacity - expected.max(), rel=1e-12)


def test_payload_costs_energy_by_momentum_theory() -> None:
    s = Swarm(payload_kg=[0.0, 0.32, 0.0, 0.0, 0.0])
    assert s.base_flight_power_w[1] == pytest.approx(P0 * ((1.28 + 0.32) / 1.28) ** 1.5)
    r0 = sf.select([156.0], [0.0], [0], return_drone_energy=True)
    r1 = sf.select([156.0], [0.0], [0], swarm=s, return_drone_energy=True)
    diff = r1.drone_energy_j - r0.drone_energy_j  # type: ignore[operator]
    assert diff[0, 1] == pytest.approx(10 * P0 * (1.25**1.5 - 1))
    assert np.all(diff[0, [0, 2, 3, 4]] == 0)


def test_battery_limit_and_reserve() -> None:
    """A drone may spend (level - reserve) x capacity; the longest feasible service shrinks with it."""
    capacity = 4480 * 3.6 * 15.2
    worst_power = (FormationTable.paper().aero_power_w[3, 0] + P0).max()  # vee, front, 9.35 m/s
    limit_m = capacity / worst_power * 15.6
    r = sf.select([limit_m * 0.999, limit_m * 1.001], [9.35, 9.35], [0, 0])
    assert r.selected.tolist() == [True, False]
    assert r.reason.tolist() == [Reason.OK, Reason.BATTERY]
    r = sf.select([limit_m * 0.5 * 0.999, limit_m * 0.5 * 1.001], [9.35, 9.35], [0, 0], swarm=Swarm(battery_level=0.7, reserve=0.2))
    assert r.selected.tolist() == [True, False]


def test_fixed_uses_average_speed_and_modal_direction() -> None:
    length = [100.0] * 5
    wind = [2.0, 4.0, 6.0, 8.0, 13.9]  # the last is unsafe: not part of the average
    dirs = ["right", "right", "front", "left", "front"]
    r = sf.select(length, wind, dirs, mode="fixed")
    assert r.fixed_wind_speed == pytest.approx(5.0)
    assert r.fixed_wind_dir == 1  # right: two of the four safe services
    assert r.fixed_formation_name == "diamond"  # least energy in a right wind
    assert r.formation.tolist() == [4, 4, 4, 4, -1]
    assert r.fixed_length_m == pytest.approx(100.0)
    # every service evaluated at its own wind in that formation
    t = FormationTable.paper()
    for k in range(4):
        d = t.direction_index(dirs[k])
        s = sf.wind_factor(wind[k])
        assert r.energy_j[k] == pytest.approx(100 / 15.6 * (5 * P0 + s * t.aero_power_w[4, d].sum()), rel=1e-12)


def test_fixed_direction_tie_goes_to_first_direction() -> None:
    r = sf.select([10.0, 10.0], [9.35, 9.35], ["left", "front"], mode="fixed")
    assert r.fixed_wind_dir == 0 and r.fixed_formation_name == "vee"
    assert reference.select([10.0, 10.0], [9.35, 9.35], ["left", "front"], mode="fixed").fixed_formation_name == "vee"


def test_fixed_with_only_unsafe_wind_selects_nothing() -> None:
    r = sf.select([10.0, 10.0], [14.0, 20.0], [0, 1], mode="fixed")
    assert r.fixed_formation == -1 and r.n_selected == 0 and np.isnan(r.fixed_wind_speed)  # type: ignore[arg-type]


def test_best_formation_does_not_guarantee_feasibility() -> None:
    """Paper: "selecting the optimal formation does not guarantee a successful flight ... the
    energy consumption is affected by other factors like the flight range and payload"."""
    r = sf.select([1500.0, 1500.0], [9.35, 9.35], [0, 0], swarm=None)
    heavy = sf.select([1500.0], [9.35], [0], swarm=Swarm(payload_kg=2.5))
    assert r.formation_names.tolist() == ["vee", "vee"] and r.selected.all()
    assert heavy.formation_names.tolist() == ["vee"] and not heavy.selected[0]
    assert heavy.reason[0] == Reason.BATTERY


@pytest.mark.parametrize("p_front, min_saving, max_saving", [(0.4, 0.30, 0.60), (0.2, 0.0, 0.03)])
def test_adaptive_vs_fixed_on_random_wind(p_front: float, min_saving: float, max_saving: float) -> None:
    """Paper: "the adaptive algorithm outperforms the fixed algorithm significantly". With the
    paper's tables that holds when the modal wind is a front wind (Fixed flies Vee, which is very
    bad in side winds); when side winds are modal Fixed flies Diamond, which is within 2.3 % of the
    best formation in every direction, and Adaptive saves little."""
    rng = np.random.default_rng(2020)
    n = 3744 * 2
    length = rng.lognormal(np.log(65), 0.8, n)
    wind = rng.uniform(0, 13.8, n)
    p_side = (1 - p_front) / 2
    dirs = rng.choice(3, n, p=[p_front, p_side, p_side])
    a = sf.select(length, wind, dirs, mode="adaptive")
    f = sf.select(length, wind, dirs, mode="fixed")
    assert f.fixed_formation_name == ("vee" if p_front > p_side else "diamond")
    both = a.selected & f.selected
    saving = 1 - a.energy_j[both].sum() / f.energy_j[both].sum()
    assert min_saving <= saving <= max_saving
    assert a.n_selected >= f.n_selected


def test_wind_scaling_quadratic_vs_paper() -> None:
    """Within ~15 % over B3-B6 at the class mid-speeds (docs/model.md, "Wind speed")."""
    for w in (4.45, 6.7, 9.35, 12.3):
        paper = sf.wind_factor(w, scaling="paper")
        quad = sf.wind_factor(w, scaling="quadratic")
        assert abs(quad / paper - 1) < 0.16
    m = sf.energy_model(wind_scaling="quadratic")
    assert m.wind_factor(9.35) == 1.0


def test_beaufort_classes_match_the_core() -> None:
    for w in np.linspace(0, 14, 281):
        assert sf.beaufort(float(w)) == sf._core.beaufort(float(w))
    assert [sf.beaufort(w) for w in (0.49, 0.5, 1.59, 1.6, 3.39, 3.4, 5.49, 5.5, 7.99, 8.0, 10.79, 10.8)] == [
        0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6]


def test_result_helpers() -> None:
    r = sf.select([10.0, 1e6, 10.0], [5.0, 5.0, 20.0], [0, 1, 2])
    assert r.counts() == {"selected": 1, "battery": 1, "unsafe wind": 1, "total": 3}
    assert r.total_energy_j() == pytest.approx(r.energy_j[0])
    assert "adaptive" in repr(r)
    assert r.formation_names.tolist() == ["vee", "diamond", ""]


def test_gil_is_released_during_selection() -> None:
    """Two threads selecting at once finish with the same results as one after the other."""
    import threading

    rng = np.random.default_rng(1)
    n = 400_000
    args = (rng.uniform(0, 500, n), rng.uniform(0, 13, n), rng.integers(0, 3, n))
    solo = sf.select(*args)
    out: list[sf.SelectionResult] = []
    ts = [threading.Thread(target=lambda: out.append(sf.select(*args, threads=1))) for _ in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for r in out:
        np.testing.assert_array_equal(r.energy_j, solo.energy_j)


def test_select_accepts_a_skyway() -> None:
    sky = sf.datasets.copenhagen("2732").paper_wind(seed=3)
    r = sf.select(sky, mode="fixed")
    assert len(r) == sky.n_services == 7488
    w = sky.wind
    assert w is not None
    direct = sf.select(sky.length_m, w.select_speed_mps, w.codes_for(FormationTable.paper()), mode="fixed")
    np.testing.assert_array_equal(r.energy_j, direct.energy_j)
    with pytest.raises(TypeError, match="the wind comes from skyway.wind"):
        sf.select(sky, [1.0], [0])
    with pytest.raises(TypeError, match="wind_speed and wind_dir are required"):
        sf.select([1.0])
