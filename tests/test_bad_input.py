"""Bad input: a ValueError or TypeError that names the argument and the first offending index;
never a panic across the FFI, never a crash, never a silent drop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sdaas_fast as sf
from sdaas_fast import InputError, reference
from sdaas_fast.reference import vectorized

IMPLS = [sf.select, reference.select, vectorized.select]
L = np.array([100.0, 200.0, 300.0])
W = np.array([5.0, 9.35, 12.0])
D = np.array([0, 1, 2])


@pytest.mark.parametrize("impl", IMPLS)
def test_mismatched_lengths(impl) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="wind_speed has length 2 but length_m has length 3"):
        impl(L, W[:2], D)
    with pytest.raises(ValueError, match="wind_dir has length 4 but length_m has length 3"):
        impl(L, W, [0, 0, 0, 0])


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("arg", ["length_m", "wind_speed"])
@pytest.mark.parametrize("bad, shown", [(math.nan, "NaN"), (math.inf, "inf"), (-math.inf, "-inf"), (-1.5, "-1.5")])
def test_nan_inf_negative(impl, arg: str, bad: float, shown: str) -> None:  # type: ignore[no-untyped-def]
    arrays = {"length_m": L.copy(), "wind_speed": W.copy()}
    arrays[arg][1] = bad
    with pytest.raises(InputError, match=rf"^{arg}\[1\] = {shown}: "):
        impl(arrays["length_m"], arrays["wind_speed"], D)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("code", [3, -1, 2**40])
def test_unknown_direction_code(impl, code: int) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match=rf"^wind_dir\[2\] = {code}: direction codes must be in 0..3"):
        impl(L, W, [0, 1, code])


def test_first_offending_index_is_reported() -> None:
    length = np.full(200_000, 10.0)
    length[[150_001, 170_000, 199_999]] = -1.0
    for threshold in (0, 10**9):  # parallel and sequential scans agree
        with pytest.raises(InputError, match=r"length_m\[150001\]"):
            sf.select(length, np.zeros_like(length), np.zeros(len(length), int), parallel_threshold=threshold)


@pytest.mark.parametrize("impl", IMPLS)
def test_lossless_dtype_conversion(impl) -> None:  # type: ignore[no-untyped-def]
    base = impl(L, W, D)
    for length, wind, dirs in [
        (L.astype(np.float32), W.astype(np.float32), D.astype(np.int8)),
        (L.astype(np.int32), W, D.astype(np.uint16)),
        (L.tolist(), W.tolist(), D.tolist()),
        (L, W, D.astype(np.float64)),  # integral floats are exact codes
        (L, W, ["front", "right", "left"]),  # direction names
        (L.astype(">f8"), W.astype(">f4"), D.astype(">i8")),  # non-native byte order
    ]:
        r = impl(length, wind, dirs)
        np.testing.assert_array_equal(r.formation, base.formation)
        np.testing.assert_allclose(r.energy_j, impl(np.asarray(length, float), np.asarray(wind, float), D).energy_j)


@pytest.mark.parametrize("impl", IMPLS)
def test_lossy_or_wrong_dtypes_are_rejected(impl) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(TypeError, match=r"length_m\[1\]: integer 9007199254740993 cannot be converted to float64"):
        impl(np.array([1, 2**53 + 1, 3], dtype=np.int64), W, D)
    with pytest.raises(TypeError, match="length_m: expected real numbers .* got dtype bool"):
        impl(np.array([True, False, True]), W, D)
    with pytest.raises(TypeError, match="wind_speed: expected real numbers .* got dtype complex128"):
        impl(L, W.astype(complex), D)
    with pytest.raises(TypeError, match="length_m: expected real numbers"):
        impl(["a", "b", "c"], W, D)
    with pytest.raises(TypeError, match=r"wind_dir\[1\]: 0.5 is not an integer direction code"):
        impl(L, W, [0.0, 0.5, 1.0])
    with pytest.raises(TypeError, match=r"wind_dir\[0\]: nan is not an integer"):
        impl(L, W, [math.nan, 0.0, 1.0])
    with pytest.raises(InputError, match=r"wind_dir\[2\] = 'behind': not a direction name"):
        impl(L, W, ["front", "left", "behind"])
    with pytest.raises(TypeError, match="wind_dir: expected integer direction codes or names, got dtype bool"):
        impl(L, W, [True, False, True])


@pytest.mark.parametrize("impl", IMPLS)
def test_non_contiguous_arrays_are_copied(impl) -> None:  # type: ignore[no-untyped-def]
    big_l = np.repeat(L, 2)
    big_w = np.repeat(W, 2)
    big_d = np.repeat(D, 2)
    assert not big_l[::2].flags.c_contiguous
    r = impl(big_l[::2], big_w[::2], big_d[::2])
    base = impl(L, W, D)
    np.testing.assert_array_equal(r.energy_j, base.energy_j)
    fortran = np.asfortranarray(np.stack([L, W]))  # a column of a 2-D Fortran array
    r2 = impl(fortran[0], fortran[1], D)
    np.testing.assert_array_equal(r2.energy_j, base.energy_j)


@pytest.mark.parametrize("impl", IMPLS)
def test_wrong_dimensions(impl) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="length_m: expected a 1-D array, got 0-D"):
        impl(5.0, W, D)
    with pytest.raises(InputError, match=r"wind_speed: expected a 1-D array, got 2-D with shape \(3, 1\)"):
        impl(L, W[:, None], D)
    with pytest.raises(InputError, match="wind_dir: expected a 1-D array, got 2-D"):
        impl(L, W, np.zeros((3, 3), int))
    with pytest.raises(TypeError, match="length_m: cannot be read as an array"):
        impl([[1.0], [1.0, 2.0]], W, D)


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
def test_empty_input_gives_empty_result(impl, mode: str) -> None:  # type: ignore[no-untyped-def]
    r = impl([], [], [], mode=mode, return_drone_energy=True)
    assert len(r) == 0 and r.n_selected == 0
    for a in (r.selected, r.formation, r.energy_j, r.reason, r.worst_fraction, r.min_reserve_j):
        assert a.shape == (0,)
    assert r.drone_energy_j is not None and r.drone_energy_j.shape == (0, 5)
    if mode == "fixed":
        assert r.fixed_formation == -1 and r.fixed_formation_name is None


@pytest.mark.parametrize("impl", IMPLS)
def test_unsafe_wind_boundary(impl) -> None:  # type: ignore[no-untyped-def]
    r = impl([10.0] * 4, [13.79, 13.8, 13.81, 40.0], [0, 0, 0, 0], return_drone_energy=True)
    assert r.selected.tolist() == [True, False, False, False]
    assert r.reason.tolist() == [sf.Reason.OK, sf.Reason.UNSAFE_WIND, sf.Reason.UNSAFE_WIND, sf.Reason.UNSAFE_WIND]
    assert r.reason_labels.tolist() == ["ok", "unsafe wind", "unsafe wind", "unsafe wind"]
    assert r.formation.tolist()[1:] == [-1, -1, -1]
    assert np.isnan(r.energy_j[1:]).all() and np.isnan(r.drone_energy_j[1:]).all()  # type: ignore[index]
    assert r.counts() == {"selected": 1, "battery": 0, "unsafe wind": 3, "total": 4}


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"mode": "greedy"}, r"mode: expected one of \('adaptive', 'fixed'\), got 'greedy'"),
        ({"objective": "time"}, "objective: expected one of"),
        ({"wind_scaling": "cubic"}, "wind_scaling: expected one of"),
        ({"parallel_threshold": -1}, "parallel_threshold: expected an integer >= 0"),
        ({"threads": 0}, "threads: expected an integer >= 1"),
    ],
)
def test_bad_options(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        sf.select(L, W, D, **kwargs)


def test_bad_swarm_parameters_name_the_field() -> None:
    with pytest.raises(ValueError, match="speed_mps: must be a finite number > 0"):
        sf.Swarm(speed_mps=0)
    with pytest.raises(ValueError, match=r"battery_level\[2\]: must be in \(0.0, 1.0\]"):
        sf.Swarm(battery_level=[1, 1, 1.2, 1, 1])
    with pytest.raises(ValueError, match=r"reserve\[0\]: must be below battery_level\[0\]"):
        sf.Swarm(battery_level=0.5, reserve=0.5)
    with pytest.raises(ValueError, match=r"payload_kg: expected a number or 5 values"):
        sf.Swarm(n_drones=5, payload_kg=[1.0, 2.0])
    assert sf.Swarm(payload_kg=[1.0, 2.0]).n_drones == 2  # issue 11: the list gives the swarm size
    with pytest.raises(ValueError, match=r"payload_kg\[1\]: must be in \[0.0, inf\]"):
        sf.Swarm(payload_kg=[0, -1, 0, 0, 0])
    with pytest.raises(ValueError, match="n_drones: expected an integer 1 to 64"):
        sf.Swarm(n_drones=0)
    with pytest.raises(TypeError, match="swarm: expected a Swarm"):
        sf.select(L, W, D, swarm="phantom")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="table: expected a FormationTable"):
        sf.select(L, W, D, table={})  # type: ignore[arg-type]


def test_core_rejects_bad_calls_without_panicking() -> None:
    """The compiled module checks what the Python layer would, and raises Python errors."""
    m = sf.energy_model()
    ok = dict(mode="adaptive", objective="energy")
    with pytest.raises(InputError, match="length_m: array must be C-contiguous"):
        m.select(np.repeat(L, 2)[::2], W, D, **ok)
    with pytest.raises(TypeError):
        m.select(L.astype(np.float32), W, D, **ok)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="mode: expected 'fixed' or 'adaptive'"):
        m.select(L, W, D, mode="x", objective="energy")
    with pytest.raises(InputError, match="threads: must be >= 1"):
        m.select(L, W, D, **ok, threads=0)
    # 0.1 raised a bare OverflowError here; issue 10 asks for an InputError naming the argument
    with pytest.raises(InputError, match="parallel_threshold: must be >= 0") as e:
        m.select(L, W, D, **ok, parallel_threshold=-1)
    assert e.value.arg == "parallel_threshold"
    # The compiled core takes a table, a swarm and a scaling (one model handle); each is checked
    # where it is built, and the model checks that they fit together.
    args = [np.ones(75), np.zeros(25), 5, 3, 5, 9.35, 15.6, 15.6, 4480.0, 15.2, 1.28, 177.0, np.zeros(5), np.ones(5), np.zeros(5), "paper"]

    def build(a: list[object]) -> object:
        table = sf._core.FormationTable(*a[:7])  # type: ignore[arg-type]
        swarm = sf._core.Swarm(*a[7:15])  # type: ignore[arg-type]
        return sf._core.EnergyModel(table, swarm, a[15])  # type: ignore[arg-type]

    build(args)
    for i, value, message in [
        (0, np.ones(74), "table.drag: expected 75 values"),
        (0, -np.ones(75), "table.drag: value -1 at flat index 0"),
        (2, 0, "table.formations: needs 1 to 127"),
        (4, 65, "table.swarm_size: needs 1 to 64"),
        (5, math.nan, "table.reference_wind_speed_mps"),
        (7, -1.0, "swarm.speed_mps: must be finite and > 0"),
        (11, math.inf, "swarm.base_power_w"),
        ((12, 13, 14), (np.zeros(4), np.ones(4), np.zeros(4)), "swarm.payload_kg: has 4 values but the table has 5 drones"),
        (12, np.zeros(4), "battery_level has length 5 but swarm.payload_kg has length 4"),
        (13, np.full(5, 2.0), r"swarm.battery_level\[0\]: must be in \(0, 1\]"),
        (15, "cubic", "wind_scaling: expected 'paper' or 'quadratic'"),
    ]:
        bad = list(args)
        for k, v in zip(*((i, value) if isinstance(i, tuple) else ((i,), (value,)))):
            bad[k] = v
        with pytest.raises(InputError, match=message):
            build(bad)


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)


@given(
    st.lists(finite_or_not, max_size=30),
    st.lists(finite_or_not, max_size=30),
    st.lists(st.integers(-3, 5), max_size=30),
    st.sampled_from(["fixed", "adaptive"]),
    st.sampled_from([0, 10**9]),
)
def test_garbage_in_clear_error_out(length: list, wind: list, dirs: list, mode: str, threshold: int) -> None:
    """Random arrays, valid or not: either a result, or an InputError that names the first bad
    entry; the same outcome from the Rust core and from the reference."""
    def outcome(impl):  # type: ignore[no-untyped-def]
        try:
            return impl(length, wind, dirs, mode=mode, **({"parallel_threshold": threshold} if impl is sf.select else {}))
        except InputError as e:
            return str(e)

    got, want = outcome(sf.select), outcome(reference.select)
    if isinstance(want, str):
        assert got == want
    else:
        assert not isinstance(got, str)
        np.testing.assert_array_equal(got.formation, want.formation)
        np.testing.assert_allclose(got.energy_j, want.energy_j, rtol=1e-9)


def test_node_ids_of_more_than_one_dimension_are_an_input_error() -> None:
    """Found by tests/test_fuzz.py::test_fuzz_from_arrays: a 2-D int64 ``node_ids`` reached numpy's
    searchsorted ("object too deep for desired array")."""
    for shape in [(0, 0), (1, 1), (2, 1)]:
        with pytest.raises(sf.InputError, match="node_ids: expected a 1-D array") as e:
            sf.Skyway.from_arrays([0], [0], None, pads=np.zeros(1), node_ids=np.zeros(shape, dtype=np.int64))
        assert e.value.arg == "node_ids"
