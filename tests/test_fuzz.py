"""Fuzz suite (issue 10): hypothesis over every public entry point. Each call either returns a
valid result or raises :class:`~sdaas_fast.InputError` / ``TypeError`` (``KeyError`` only where
it is the documented answer: an unknown node id). Never another exception, never a crash.

Bounded by the hypothesis profiles of ``tests/conftest.py``: ``default`` (CI) and
``HYPOTHESIS_PROFILE=thorough`` for deep runs::

    python -m pytest -q tests/test_fuzz.py --hypothesis-show-statistics
    HYPOTHESIS_PROFILE=thorough python -m pytest -q tests/test_fuzz.py --hypothesis-show-statistics

Limits of what is fuzzed (the rest is the Rust core's, issue 10's other half): ``threads`` stays
in 1..4 and charge ``pads`` in 1..64 (a million threads, or 10**12 pads, are the core's checks).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import sdaas_fast as sf
from sdaas_fast import InputError, reference
from sdaas_fast.cli import main as cli_main
from sdaas_fast.reference import vectorized
from sdaas_fast.routing import Planner, Stations, charge_schedule

OK = (InputError, TypeError)


@contextlib.contextmanager
def allowed(*extra: type[BaseException]) -> Iterator[None]:
    """The block returns normally or raises InputError/TypeError (or one of ``extra``)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            yield
        except (*OK, *extra):
            pass


# ------------------------------------------------------------------ values
reals = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(0, 1e4),
    st.integers(-(2**70), 2**70),
    st.sampled_from([0.0, -0.0, 1e-320, 1e308, -1.0, 13.8, 9.35]),
)
junk = st.one_of(
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.binary(max_size=5),
    st.none(),
    st.booleans(),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.lists(st.integers(), max_size=3),
    st.just(object()),
)
scalars = st.one_of(reals, reals, junk)


def arrays_of(n: int | None = None) -> st.SearchStrategy[Any]:
    size = st.integers(0, 6) if n is None else st.just(n)
    dtypes = st.sampled_from(["f8", "f4", "i8", "i4", "u8", "u1", "b1", "c16", "U3", "O"])
    return st.one_of(
        size.flatmap(lambda k: st.lists(scalars, min_size=k, max_size=k)),
        size.flatmap(lambda k: st.lists(reals, min_size=k, max_size=k)),
        dtypes.flatmap(lambda dt: hnp.arrays(dt, st.one_of(size, st.tuples(st.integers(0, 3), st.integers(0, 3))))
                       if dt != "O" else st.just(np.array([1, None], dtype=object))),
        scalars,
    )


def _scalar(x: Any) -> bool:
    return not isinstance(x, (list, tuple, dict, np.ndarray))


# ------------------------------------------------------------------ selection
@given(L=arrays_of(), W=arrays_of(), D=arrays_of(),
       mode=st.sampled_from(["adaptive", "fixed", "x", None]), objective=st.sampled_from(["energy", "reserve", 3]),
       scaling=st.sampled_from(["paper", "quadratic", ""]), threads=st.sampled_from([None, 1, 2, 4, 0, -1, 1.5]),
       impl=st.sampled_from([sf.select, reference.select, vectorized.select]))
def test_fuzz_select(L: Any, W: Any, D: Any, mode: Any, objective: Any, scaling: Any, threads: Any,
                     impl: Callable[..., Any]) -> None:
    kw: dict[str, Any] = {"mode": mode, "objective": objective, "wind_scaling": scaling}
    if impl is sf.select:
        kw["threads"] = threads
        kw["return_drone_energy"] = True
    with allowed():
        res = impl(L, W, D, **kw)
        n = len(res.selected)
        assert len(res.formation) == n == np.asarray(L).shape[0]
        assert np.all(np.isfinite(np.asarray(res.energy_j)[res.selected]))


@given(L=st.lists(st.floats(0, 1e5), min_size=1, max_size=20), data=st.data())
def test_fuzz_select_valid_input_agrees_with_reference(L: list[float], data: st.DataObject) -> None:
    n = len(L)
    W = data.draw(st.lists(st.floats(0, 20), min_size=n, max_size=n))
    D = data.draw(st.lists(st.integers(0, 2), min_size=n, max_size=n))
    a = sf.select(L, W, D)
    b = reference.select(L, W, D)
    assert np.array_equal(a.selected, b.selected)
    assert np.allclose(a.energy_j, b.energy_j, equal_nan=True)


# ------------------------------------------------------------------ energy
@given(fields=st.dictionaries(
    st.sampled_from(["n_drones", "speed_mps", "battery_mah", "voltage_v", "drone_mass_kg", "base_power_w",
                     "payload_kg", "battery_level", "reserve"]),
    st.one_of(scalars, arrays_of(), arrays_of(5)), max_size=4))
def test_fuzz_swarm(fields: dict[str, Any]) -> None:
    with allowed():
        s = sf.Swarm(**fields)
        assert math.isfinite(s.capacity_j) and s.capacity_j > 0
        assert np.all(np.isfinite(s.available_j)) and np.all(s.available_j > 0)
        m = sf.EnergyModel(sf.FormationTable.paper(), s) if s.n_drones == 5 else None
        if m is not None:
            sf.select([100.0, 2000.0], [3.0, 12.0], [0, 2], swarm=s)


PAPER = sf.FormationTable.paper().to_dict()


def _mutate(d: Any, path: list[Any], value: Any) -> Any:
    if not path:
        return value
    if isinstance(d, dict) and d:
        k = list(d)[path[0] % len(d)] if not isinstance(path[0], str) else path[0]
        return {**d, k: _mutate(d.get(k), path[1:], value)}
    if isinstance(d, list) and d:
        i = path[0] % len(d) if isinstance(path[0], int) else 0
        return [*d[:i], _mutate(d[i], path[1:], value), *d[i + 1:]]
    return value


@given(path=st.lists(st.one_of(st.integers(0, 10), st.sampled_from(["upwash_wat", "drag_newton", "swarm_size", "x"])),
                     max_size=4),
       value=st.one_of(scalars, arrays_of(), st.just({}), st.just([])), delete=st.booleans())
def test_fuzz_formation_table(path: list[Any], value: Any, delete: bool) -> None:
    d = _mutate(PAPER, path, value)
    if delete and isinstance(d, dict) and path and isinstance(path[0], int):
        d = {k: v for i, (k, v) in enumerate(d.items()) if i != path[0] % len(d)}
    with allowed():
        t = sf.FormationTable.from_dict(d)
        assert np.all(np.isfinite(t.drag_n)) and t.n_drones >= 1
        sf.FormationTable.from_dict(t.to_dict())


@given(content=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode),
                         st.just(json.dumps(PAPER).encode()).flatmap(lambda b: st.integers(0, len(b)).map(lambda k: b[:k]))),
       suffix=st.sampled_from([".json", ".toml", ".txt"]))
def test_fuzz_formation_table_files(content: bytes, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"t{suffix}"
        p.write_bytes(content)
        with allowed():
            sf.FormationTable.load(p)


# ------------------------------------------------------------------ wind
@given(x=scalars, ref=scalars, scaling=st.sampled_from(["paper", "quadratic", "cubic"]))
def test_fuzz_beaufort_and_wind_factor(x: Any, ref: Any, scaling: Any) -> None:
    with allowed():
        b = sf.beaufort(x)
        assert 0 <= b <= 6
    with allowed():
        f = sf.wind_factor(x, scaling=scaling, reference_wind_speed_mps=ref)
        assert math.isfinite(f) and f >= 0


@pytest.fixture(scope="module")
def small() -> sf.Skyway:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sf.Skyway.from_arrays([0, 1, 2, 3, 1], [1, 2, 3, 4, 3], [500.0, 600.0, 700.0, 800.0, 900.0],
                                     node_ids=[0, 1, 2, 3, 4], lat=[55.0, 55.01, 55.02, 55.03, 55.04],
                                     lon=[12.0, 12.01, 12.0, 12.01, 12.0], pads=[0, 0, 2, 0, 0],
                                     charge_power_w=[np.nan, np.nan, 200.0, np.nan, np.nan])


SETTINGS = settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.data_too_large])


@SETTINGS
@given(speed=st.one_of(arrays_of(), arrays_of(10), arrays_of(5)), direction=st.one_of(st.none(), arrays_of(10)),
       bearing=st.one_of(st.none(), arrays_of(10), arrays_of(5)), weights=st.one_of(st.none(), arrays_of(7), arrays_of()),
       seed=st.one_of(st.integers(-2, 2**64), scalars))
def test_fuzz_wind(small: sf.Skyway, speed: Any, direction: Any, bearing: Any, weights: Any, seed: Any) -> None:
    with allowed():
        w = sf.measured_wind(small, speed, direction=direction, from_bearing_deg=bearing)
        assert len(w) == small.n_services and np.all(np.isfinite(w.speed_mps)) and np.all(w.speed_mps >= 0)
        sf.select(small.with_wind(w))
    with allowed():
        sf.paper_wind(small, seed=seed, weights=weights)
    with allowed():
        sf.field_wind(small, speed_mps=speed if _scalar(speed) else 5.0, from_bearing_deg=seed if _scalar(seed) else 0,
                      seed=0)


# ------------------------------------------------------------------ skyway and networkx
@given(m=st.integers(0, 6), data=st.data())
def test_fuzz_from_arrays(m: int, data: st.DataObject) -> None:
    ids = data.draw(st.one_of(st.lists(st.integers(-3, 8), min_size=m, max_size=m),
                              st.lists(st.sampled_from(["a", "b", 'c"', "d\n"]), min_size=m, max_size=m), arrays_of(m)))
    ids2 = data.draw(st.one_of(st.lists(st.integers(-3, 8), min_size=m, max_size=m), arrays_of(m), arrays_of()))
    kw: dict[str, Any] = {}
    for k in ("pads", "charge_power_w", "lat", "lon", "highway"):
        if data.draw(st.booleans()):
            kw[k] = data.draw(arrays_of())
    if kw and data.draw(st.booleans()):
        kw["node_ids"] = data.draw(st.one_of(arrays_of(), st.lists(st.integers(-3, 8), unique=True, max_size=8)))
    with allowed():
        s = sf.Skyway.from_arrays(ids, ids2, data.draw(st.one_of(st.none(), arrays_of(m), arrays_of())),
                                  directed=data.draw(st.booleans()), **kw)
        assert np.all(np.isfinite(s.length_m)) and np.all(s.length_m >= 0)
        assert np.all(s.pads >= 0)


attr_values = st.one_of(scalars, st.lists(reals, max_size=2), st.tuples(reals, reals), st.text(max_size=4))


@given(n=st.integers(1, 5), data=st.data(), kind=st.sampled_from([nx.Graph, nx.DiGraph, nx.MultiGraph]))
def test_fuzz_from_networkx(n: int, data: st.DataObject, kind: Any) -> None:
    G = kind()
    for i in range(n):
        attrs = data.draw(st.dictionaries(st.sampled_from(["x", "y", "lat", "lon", "pads", "charge_power_w"]),
                                          attr_values, max_size=3))
        G.add_node(i, **attrs)
    for _ in range(data.draw(st.integers(0, 6))):
        a, b = data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, n - 1))
        G.add_edge(a, b, **data.draw(st.dictionaries(st.sampled_from(["length", "highway"]), attr_values, max_size=2)))
    if data.draw(st.booleans()):
        G.graph["crs"] = data.draw(st.sampled_from(["EPSG:4326", "EPSG:3857", 5]))
    with allowed():
        s = sf.io.from_networkx(G)
        assert np.all(np.isfinite(s.length_m)) and s.n_nodes == n
        assert np.all((s.pads >= 0) & (s.pads <= 2**53))


# ------------------------------------------------------------------ stations and routing
@SETTINGS
@given(mapping=st.dictionaries(st.one_of(st.integers(-1, 6), st.text(max_size=1)),
                               st.one_of(scalars, st.tuples(scalars, scalars), st.tuples(scalars, scalars, scalars),
                                         st.integers(-2, 2**80)), max_size=3),
       share=scalars, pads=st.one_of(scalars, st.integers(-2, 2**70)), power=scalars, seed=scalars)
def test_fuzz_stations(small: sf.Skyway, mapping: dict[Any, Any], share: Any, pads: Any, power: Any, seed: Any) -> None:
    with allowed(KeyError):
        st_ = Stations.from_mapping(small, mapping)
        assert np.all(st_.pads >= 0)
        sf.compose(small, 0, 4, stations=st_)
    with allowed():
        Stations.random(small, share=share, pads=pads, charge_power_w=power, seed=seed)
    with allowed():
        Stations(np.asarray([pads], dtype=object if not _scalar(pads) else None), np.asarray([power], dtype=object))


@SETTINGS
@given(pairs=st.one_of(arrays_of(), hnp.arrays(st.sampled_from(["f8", "i8", "u8", "i1", "b1"]),
                                               st.tuples(st.integers(0, 4), st.integers(0, 3)))),
       source=st.one_of(st.integers(-1, 6), scalars), target=st.one_of(st.integers(0, 4), scalars),
       objective=st.sampled_from(["time", "energy", "fast"]), threads=st.sampled_from([None, 1, 2, 0, "2"]))
def test_fuzz_routing(small: sf.Skyway, pairs: Any, source: Any, target: Any, objective: Any, threads: Any) -> None:
    p = Planner(small)
    with allowed():
        b = p.route_many(pairs, by_index=True, objective=objective, threads=threads, full=False)
        assert np.all((b.source >= 0) & (b.source < small.n_nodes))
    with allowed(KeyError):
        r = sf.compose(small, source, target, objective=objective)
        assert r.feasible in (True, False)
    with allowed(KeyError):
        p.route_many([(source, target)], threads=threads)


@given(jobs=st.one_of(arrays_of(), st.lists(st.floats(0, 1e4), max_size=10)), pads=st.one_of(st.integers(-1, 64), scalars))
def test_fuzz_charge_schedule(jobs: Any, pads: Any) -> None:
    assume(not (isinstance(pads, int) and not isinstance(pads, bool) and pads > 64))  # huge pads: the core's check
    with allowed():
        span, pad, start, exact = charge_schedule(jobs, pads)
        assert math.isfinite(span) and span >= 0


# ------------------------------------------------------------------ loaders
CSV_ROW = st.lists(st.one_of(st.integers(-2, 9).map(str), st.floats(allow_nan=True).map(repr), st.just(""),
                             st.just('"a,b"'), st.just("1e30"), st.text(alphabet="ab,\"\n\x00é", max_size=3)),
                   min_size=0, max_size=5).map(",".join)


@given(header=st.sampled_from(["u,v", "u,v,length_m", "u,v,length_m,highway", "source,target,length", "x", ""]),
       rows=st.lists(CSV_ROW, max_size=5), nodes=st.one_of(st.none(), st.lists(CSV_ROW, max_size=4)),
       node_header=st.sampled_from(["id,lat,lon", "id,lat,lon,pads", "id,x,y,charge_power_w", "id"]),
       gz=st.sampled_from([None, "gz", "cut"]), raw=st.one_of(st.none(), st.binary(max_size=40)))
def test_fuzz_read_csv(header: str, rows: list[str], nodes: list[str] | None, node_header: str, gz: str | None,
                       raw: bytes | None) -> None:
    import gzip

    with tempfile.TemporaryDirectory() as d:
        e = Path(d) / ("e_edges.csv" + (".gz" if gz else ""))
        data = raw if raw is not None else ("\n".join([header, *rows]) + "\n").encode("utf-8", "surrogatepass")
        if gz:
            data = gzip.compress(data)
            if gz == "cut":
                data = data[: max(1, len(data) // 2)]
        e.write_bytes(data)
        n = None
        if nodes is not None:
            n = Path(d) / "n.csv"
            n.write_text("\n".join([node_header, *nodes]) + "\n", encoding="utf-8", errors="surrogatepass")
        with allowed():
            s = sf.io.read_csv(n, e)
            assert np.all(np.isfinite(s.length_m)) and np.all(s.pads >= 0)


GRAPHML = ('<?xml version="1.0" encoding="utf-8"?><graphml xmlns="http://graphml.graphdrawing.org/xmlns">'
           '<key id="d0" for="edge" attr.name="length" attr.type="double"/>'
           '<key id="d1" for="node" attr.name="pads" attr.type="long"/>'
           '<graph edgedefault="undirected"><node id="1"><data key="d1">2</data></node><node id="2"/><node id="3"/>'
           '<edge source="1" target="2"><data key="d0">64</data></edge><edge source="2" target="3"><data key="d0">5</data>'
           '</edge></graph></graphml>')


@given(cut=st.integers(0, len(GRAPHML)), insert=st.text(max_size=8), at=st.integers(0, len(GRAPHML)),
       gz=st.booleans())
def test_fuzz_read_graphml(cut: int, insert: str, at: int, gz: bool) -> None:
    import gzip

    text = (GRAPHML[:at] + insert + GRAPHML[at:])[: cut + len(insert)] if cut < len(GRAPHML) else GRAPHML[:at] + insert + GRAPHML[at:]
    data = text.encode("utf-8", "surrogatepass")
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / ("g.graphml" + (".gz" if gz else ""))
        p.write_bytes(gzip.compress(data) if gz else data)
        with allowed():
            s = sf.io.read_graphml(p)
            assert np.all(np.isfinite(s.length_m))


@SETTINGS
@given(ids=st.lists(st.text(max_size=4), min_size=2, max_size=5, unique=True), hw=st.text(max_size=6))
def test_fuzz_graphml_write_read_round_trip(small: sf.Skyway, ids: list[str], hw: str) -> None:
    assume(not all(x.strip().lstrip("-").isdigit() for x in ids))  # all-numeric ids read back as ints, by design
    node_ids = np.array(ids, dtype=object)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            s = sf.Skyway.from_arrays(node_ids[:-1], node_ids[1:], np.arange(1.0, len(ids)), node_ids=node_ids,
                                      highway=[hw] * (len(ids) - 1))
        except InputError:  # e.g. "" and "\x00", which numpy's text arrays make equal: a duplicate id
            return
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "g.graphml"
        try:
            sf.io.write(p, s)
        except InputError as e:  # only for characters XML 1.0 cannot hold
            assert "XML 1.0" in str(e)
            assert not p.exists()
            return
        back = sf.io.read_graphml(p, node_type=str)
        assert back.node_ids.tolist() == ids
        assert np.array_equal(back.length_m, s.length_m)


@SETTINGS
@given(rows=st.lists(CSV_ROW, max_size=12), header=st.sampled_from(["speed_mps,direction", "u,v,speed_mps,direction",
                                                                    "speed_mps,from_bearing_deg", "speed_mps"]))
def test_fuzz_read_wind_csv(small: sf.Skyway, rows: list[str], header: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "w.csv"
        p.write_text("\n".join([header, *rows]) + "\n", encoding="utf-8", errors="surrogatepass")
        with allowed():
            w = sf.io.read_wind_csv(small, p)
            assert len(w) == small.n_services


# ------------------------------------------------------------------ CLI
WORDS = ["select", "info", "route", "formations", "datasets", "--json", "--mode", "fixed", "adaptive", "--seed", "-1",
         "0", "7", "nan", "1e400", "--payload", "0.5,x", "0.1,0.2", "--battery-level", "2", "--reserve", "--speed",
         "--battery-mah", "--voltage", "--drone-mass", "--base-power", "--wind", "paper", "field", "measured",
         "--wind-speed", "--wind-from", "--beaufort-weights", "1,1,1,1,1,1,1", "1,2", "--direction-weights", "1,1,1",
         "--table", "nonexistent.json", "--format", "csv", "--objective", "reserve", "energy", "--wind-scaling",
         "quadratic", "copenhagen", "no-such-network", "--no-progress", "--largest-component", "--calm", "--pads",
         "--station-share", "--no-stations", "0", "5", "55.67,12.55", "--method", "exact", "--wind-file", "--nodes"]


@given(argv=st.lists(st.one_of(st.sampled_from(WORDS), st.text(max_size=4)), max_size=6),
       cmd=st.sampled_from(["select", "info", "route", "formations", "datasets", None]))
def test_fuzz_cli_arguments(argv: list[str], cmd: str | None) -> None:
    args = ([cmd] if cmd else []) + argv
    assume("-o" not in args and "--output" not in args and "reproduce" not in args)
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryDirectory() as d, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        cwd = os.getcwd()
        os.chdir(d)
        try:
            rc = cli_main(args)
        except SystemExit as e:  # argparse: --help (0) or a usage error (2)
            rc = e.code if isinstance(e.code, int) else 2
        finally:
            os.chdir(cwd)
    assert rc in (0, 1, 2), (args, rc)
    assert "Traceback" not in err.getvalue()
    if rc == 2:
        lines = err.getvalue().strip().splitlines()
        assert lines and lines[-1].startswith("sdaas") and "error" in lines[-1], err.getvalue()
