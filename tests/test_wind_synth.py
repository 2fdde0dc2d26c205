"""Wind synthesis: the paper's per-service wind, the smooth field, measured arrays, geometry."""

from __future__ import annotations

import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import sdaas_fast
from sdaas_fast import FormationTable, Skyway, WindField, field_wind, measured_wind, paper_wind
from sdaas_fast.skyway import haversine_m
from sdaas_fast.wind import BEAUFORT_UPPER_MPS, UNSAFE_WIND_MPS, beaufort
from sdaas_fast.wind import DIRECTIONS, relative_wind

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def star() -> Skyway:
    """A centre node with four roads to the north, east, south and west (about 1 km each)."""
    G = nx.Graph()
    G.add_node(0, y=55.0, x=12.0)
    G.add_node(1, y=55.009, x=12.0)
    G.add_node(2, y=55.0, x=12.0157)
    G.add_node(3, y=54.991, x=12.0)
    G.add_node(4, y=55.0, x=11.9843)
    G.add_edges_from([(0, 1), (0, 2), (0, 3), (0, 4)])
    return sdaas_fast.io.from_networkx(G)


def copenhagen() -> Skyway:
    return sdaas_fast.datasets.copenhagen("2732")


# ----------------------------------------------------------------------------- paper mode
def test_paper_wind_is_reproducible_and_seed_dependent() -> None:
    a = paper_wind(5000, seed=42)
    b = paper_wind(5000, seed=42)
    c = paper_wind(5000, seed=43)
    np.testing.assert_array_equal(a.speed_mps, b.speed_mps)
    np.testing.assert_array_equal(a.direction, b.direction)
    assert not np.array_equal(a.speed_mps, c.speed_mps)
    assert a.model == "paper" and a.params["seed"] == 42
    assert not a.speed_mps.flags.writeable


def test_paper_wind_classes_uniform_and_speeds_inside_the_class() -> None:
    n = 70_000
    w = paper_wind(n, seed=0)
    assert np.all(w.speed_mps >= 0) and np.all(w.speed_mps < UNSAFE_WIND_MPS)
    classes = np.array([beaufort(x) for x in w.speed_mps[:5000]])
    assert set(classes.tolist()) == set(range(7))
    counts = np.bincount(np.searchsorted(np.array(BEAUFORT_UPPER_MPS), w.speed_mps, side="right"), minlength=7)
    assert counts.sum() == n
    # each class ~ n/7 = 10,000; 5 sigma is about 460
    assert np.all(np.abs(counts - n / 7) < 500), counts
    dirs = np.bincount(w.direction, minlength=3)
    assert np.all(np.abs(dirs - n / 3) < 600), dirs
    assert w.n_unsafe == 0


def test_paper_wind_weights() -> None:
    w = paper_wind(2000, seed=1, weights=[0, 0, 0, 0, 0, 1, 0], direction_weights=[0, 1, 0])
    assert {beaufort(x) for x in w.speed_mps} == {5}
    assert np.all((w.speed_mps >= 8.0) & (w.speed_mps < 10.8))
    assert np.all(w.direction == 1) and w.direction_names[0] == "right"
    # head/cross of a relative direction: front (w, 0), right (0, w), left (0, -w)
    np.testing.assert_array_equal(w.cross_mps, w.speed_mps)
    np.testing.assert_array_equal(w.head_mps, 0.0)
    np.testing.assert_array_equal(w.drag_speed_mps, w.speed_mps)
    m = paper_wind(3000, seed=2, weights=[1, 2, 0, 0, 0, 0, 3])
    cls = np.array([beaufort(x) for x in m.speed_mps])
    assert set(cls.tolist()) == {0, 1, 6}
    assert 0.4 < np.mean(cls == 6) < 0.6


@pytest.mark.parametrize("weights,match", [
    ([1, 2, 3], "expected 7 weights"),
    ([1, 1, 1, 1, 1, 1, -1], ">= 0"),
    ([0] * 7, "not all 0"),
    ([1, 1, 1, 1, 1, 1, float("nan")], "finite"),
])
def test_paper_wind_bad_weights(weights: list[float], match: str) -> None:
    with pytest.raises(ValueError, match=f"weights: .*{match}"):
        paper_wind(10, seed=0, weights=weights)


def test_paper_wind_bad_seed_and_count() -> None:
    with pytest.raises(TypeError, match="seed"):
        paper_wind(10, seed="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="seed: must be >= 0"):
        paper_wind(10, seed=-1)
    with pytest.raises(TypeError, match="n_or_skyway"):
        paper_wind(-3, seed=0)


def test_paper_wind_on_a_skyway_selects_like_the_core() -> None:
    sky = copenhagen()
    w = paper_wind(sky, seed=5)
    assert len(w) == sky.n_services == 7488
    sky = sky.with_wind(w)
    r = sdaas_fast.select(sky)
    ref = sdaas_fast.select(sky.length_m, w.speed_mps, w.direction)
    np.testing.assert_array_equal(r.formation, ref.formation)
    np.testing.assert_array_equal(r.energy_j, ref.energy_j)


# ----------------------------------------------------------------------------- geometry
@pytest.mark.parametrize("from_deg,code,head,cross", [
    (0.0, 0, 10.0, 0.0),      # from straight ahead: head wind
    (45.0, 0, 7.0711, 7.0711),  # the front/right boundary belongs to front
    (60.0, 1, 5.0, 8.6603),   # from the right
    (90.0, 1, 0.0, 10.0),
    (270.0, 2, 0.0, -10.0),   # from the left
    (300.0, 2, 5.0, -8.6603),
    (135.0, 1, -7.0711, 7.0711),  # from behind-right: tail component
    (180.0, 1, -10.0, 0.0),   # straight from behind
    (225.0, 2, -7.0711, -7.0711),
])
def test_relative_wind_for_a_northbound_service(from_deg: float, code: int, head: float, cross: float) -> None:
    d, h, c = relative_wind(np.array([10.0]), np.array([from_deg]), np.array([0.0]))
    assert int(d[0]) == code
    assert h[0] == pytest.approx(head, abs=1e-4) and c[0] == pytest.approx(cross, abs=1e-4)


def test_relative_wind_is_rotation_invariant_and_handles_unknown_heading() -> None:
    rng = np.random.default_rng(0)
    fb, hd = rng.uniform(0, 360, 1000), rng.uniform(0, 360, 1000)
    a = relative_wind(np.full(1000, 7.0), fb, hd)
    b = relative_wind(np.full(1000, 7.0), np.mod(fb + 123.0, 360), np.mod(hd + 123.0, 360))
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-9)
    np.testing.assert_allclose(np.hypot(a[1], a[2]), 7.0)
    d, h, c = relative_wind(np.array([5.0]), np.array([90.0]), np.array([np.nan]))
    assert (int(d[0]), h[0], c[0]) == (0, 0.0, 0.0)


def test_tail_wind_rule_and_unsafe_ambient_wind() -> None:
    sky = star()  # services: 0->1 north, 1->0 south, 0->2 east, 2->0 west, ...
    north = int(np.flatnonzero((sky.u == 0) & (sky.v == 0 + 1))[0])
    south = north + 1
    # a northerly (from 0 deg) is a head wind going north and a pure tail wind going south
    w = measured_wind(sky, np.full(sky.n_roads, 9.0), from_bearing_deg=np.zeros(sky.n_roads))
    assert w.head_mps[north] == pytest.approx(9.0) and w.direction[north] == 0
    assert w.head_mps[south] == pytest.approx(-9.0) and w.drag_speed_mps[south] == pytest.approx(0.0, abs=1e-9)
    # tail wind from behind-right at 135 deg relative: only the cross part drags
    w2 = measured_wind(sky, np.full(sky.n_services, 10.0), from_bearing_deg=sky.heading_deg + 135.0)
    np.testing.assert_allclose(w2.drag_speed_mps, 10.0 * math.sin(math.radians(135.0)))
    assert np.all(w2.direction == 1)
    # an unsafe ambient wind stays unsafe even from behind
    w3 = measured_wind(sky, np.full(sky.n_roads, 15.0), from_bearing_deg=np.zeros(sky.n_roads))
    assert w3.drag_speed_mps[south] == pytest.approx(0.0, abs=1e-9)
    assert w3.select_speed_mps[south] == 15.0
    r = sdaas_fast.select(sky.with_wind(w3))
    assert np.all(r.reason == 2) and r.n_selected == 0


# ----------------------------------------------------------------------------- field mode
def test_field_wind_without_variation_is_the_prevailing_wind() -> None:
    sky = star()
    w = field_wind(sky, speed_mps=8.0, from_bearing_deg=270.0, seed=0, speed_variation=0.0,
                   direction_variation_deg=0.0)
    np.testing.assert_allclose(w.speed_mps, 8.0)
    np.testing.assert_allclose(w.from_bearing_deg, 270.0)  # type: ignore[arg-type]
    east = int(np.flatnonzero((sky.u == 0) & (sky.v == 2))[0])
    west = int(np.flatnonzero((sky.u == 2) & (sky.v == 0))[0])
    north = int(np.flatnonzero((sky.u == 0) & (sky.v == 1))[0])
    # a westerly: tail wind going east, head wind going west, from the left going north
    assert w.head_mps[east] == pytest.approx(-8.0, abs=1e-3) and w.head_mps[west] == pytest.approx(8.0, abs=1e-3)
    assert w.direction[west] == 0 and w.direction[north] == 2
    assert w.cross_mps[north] == pytest.approx(-8.0, abs=1e-6)


def test_field_wind_reverse_services_see_the_opposite_components() -> None:
    sky = copenhagen()
    w = field_wind(sky, speed_mps=9.0, from_bearing_deg=250.0, seed=3)
    np.testing.assert_array_equal(w.speed_mps[0::2], w.speed_mps[1::2])  # one vector per road
    np.testing.assert_allclose(w.head_mps[0::2], -w.head_mps[1::2], atol=0.2)
    np.testing.assert_allclose(w.cross_mps[0::2], -w.cross_mps[1::2], atol=0.2)
    np.testing.assert_allclose(np.hypot(w.head_mps, w.cross_mps), w.speed_mps)


def test_field_wind_is_bounded_smooth_and_seeded() -> None:
    sky = copenhagen()
    a = field_wind(sky, speed_mps=10.0, from_bearing_deg=200.0, seed=11, speed_variation=0.3,
                   direction_variation_deg=40.0, length_scale_m=1500.0)
    b = field_wind(sky, speed_mps=10.0, from_bearing_deg=200.0, seed=11, speed_variation=0.3,
                   direction_variation_deg=40.0, length_scale_m=1500.0)
    c = field_wind(sky, speed_mps=10.0, from_bearing_deg=200.0, seed=12, speed_variation=0.3,
                   direction_variation_deg=40.0, length_scale_m=1500.0)
    np.testing.assert_array_equal(a.speed_mps, b.speed_mps)
    assert not np.array_equal(a.speed_mps, c.speed_mps)
    assert np.all(a.speed_mps >= 7.0 - 1e-9) and np.all(a.speed_mps <= 13.0 + 1e-9)
    assert a.speed_mps.std() > 0.1  # it does vary over a 3 km network
    # smooth: the speed changes by at most |grad| * distance, |grad| <= S a 2 pi / L_min
    grad = 10.0 * 0.3 * 2 * math.pi / 1500.0
    lat, lon = sky.service_midpoints()
    i, j = np.arange(0, sky.n_services - 2, 2), np.arange(2, sky.n_services, 2)
    dist = haversine_m(lat[i], lon[i], lat[j], lon[j])
    assert np.all(np.abs(a.speed_mps[i] - a.speed_mps[j]) <= grad * dist + 1e-6)
    assert a.summary()["tail"] > 0 and a.n_unsafe == 0


def test_wind_field_at_points_and_validation() -> None:
    f = WindField(speed_mps=5.0, from_bearing_deg=-30.0, seed=1)
    s, b = f.at([55.0, 55.001], [12.0, 12.0])
    assert s.shape == (2,) and np.all((b >= 0) & (b < 360))
    assert abs(s[0] - s[1]) < 0.05  # 111 m apart, 2 km wavelengths
    for kwargs, match in [({"speed_variation": 1.0}, "speed_variation"), ({"length_scale_m": 0.0}, "length_scale_m"),
                          ({"n_modes": 0}, "n_modes"), ({"speed_mps": -1.0}, "speed_mps"),
                          ({"seed": -2}, "seed"), ({"speed_mps": float("nan")}, "speed_mps")]:
        args = {"speed_mps": 5.0, "from_bearing_deg": 0.0, **kwargs}
        with pytest.raises(ValueError, match=match):
            WindField(**args)  # type: ignore[arg-type]


def test_field_wind_unsafe_speeds_are_not_clamped() -> None:
    sky = copenhagen()
    w = field_wind(sky, speed_mps=13.5, from_bearing_deg=90.0, seed=0, speed_variation=0.2)
    assert w.speed_mps.max() > UNSAFE_WIND_MPS and w.n_unsafe > 0
    r = sdaas_fast.select(sky.with_wind(w))
    np.testing.assert_array_equal(r.reason == 2, w.speed_mps >= UNSAFE_WIND_MPS)


# ----------------------------------------------------------------------------- measured
def test_measured_wind_codes_names_and_per_road_arrays() -> None:
    sky = star()
    n = sky.n_services
    w = measured_wind(sky, np.arange(n, dtype=float), direction=["front", "right", "left", 0, 1, 2, "left", "front"])
    assert w.direction.tolist() == [0, 1, 2, 0, 1, 2, 2, 0]
    assert w.cross_mps[2] == -2.0 and w.head_mps[0] == 0.0 and w.head_mps[7] == 7.0
    w2 = measured_wind(n, [3.0] * n, direction=np.array([1] * n))
    assert w2.model == "measured" and np.all(w2.cross_mps == 3.0)
    per_road = measured_wind(sky, [1.0, 2.0, 3.0, 4.0], from_bearing_deg=[0.0, 90.0, 180.0, 270.0])
    np.testing.assert_array_equal(per_road.speed_mps, [1, 1, 2, 2, 3, 3, 4, 4])


@pytest.mark.parametrize("kwargs,exc,match", [
    ({"speed_mps": [1.0] * 8, "direction": [0] * 8, "from_bearing_deg": [0.0] * 8}, ValueError, "exactly one"),
    ({"speed_mps": [1.0] * 8}, ValueError, "exactly one"),
    ({"speed_mps": [1.0] * 7, "direction": [0] * 7}, ValueError, "speed_mps: expected 8 values"),
    ({"speed_mps": [-1.0] + [1.0] * 7, "direction": [0] * 8}, ValueError, r"speed_mps\[0\] = -1.0"),
    ({"speed_mps": [float("nan")] * 8, "direction": [0] * 8}, ValueError, "finite"),
    ({"speed_mps": [1.0] * 8, "direction": [0] * 7 + [3]}, ValueError, r"direction\[7\] = 3"),
    ({"speed_mps": [1.0] * 8, "direction": ["front"] * 7 + ["back"]}, ValueError, r"direction\[7\] = 'back'"),
    ({"speed_mps": [1.0] * 8, "direction": [0.5] * 8}, TypeError, "direction"),
])
def test_measured_wind_errors(kwargs: dict[str, object], exc: type[Exception], match: str) -> None:
    with pytest.raises(exc, match=match):
        measured_wind(star(), **kwargs)  # type: ignore[arg-type]


def test_codes_follow_the_table_direction_order() -> None:
    d = FormationTable.paper().to_dict()
    d["directions"] = ["left", "front", "right"]
    table = FormationTable.from_dict(d)
    sky = star()
    w = measured_wind(sky, [9.0] * 8, direction=["front", "right", "left", "front", "right", "left", "front", "left"])
    codes = w.codes_for(table)
    assert [table.directions[c] for c in codes] == [DIRECTIONS[c] for c in w.direction]
    r_reordered = sdaas_fast.select(sky.with_wind(w), table=table)
    r_paper = sdaas_fast.select(sky.with_wind(w))
    np.testing.assert_allclose(r_reordered.energy_j, r_paper.energy_j)
