"""The scenario grid of :func:`sdaas_fast.sweep`: its axes, their forms, the cartesian product,
and the check of every scenario before any work starts.

Axes (each a list; the grid is their cartesian product, in this order, the last varying fastest):

* ``wind``: wind specs, each a mapping with a ``kind``:

  - ``{"kind": "paper"}``: the paper's synthesis (:func:`sdaas_fast.wind.paper_wind`), with
    optional ``weights`` (7, Beaufort 0-6) and ``direction_weights`` (3, front/right/left);
  - ``{"kind": "field", "speed_mps": 8, "from_bearing_deg": 270}``: a smooth prevailing wind
    (:func:`sdaas_fast.wind.field_wind`), with optional ``speed_variation``,
    ``direction_variation_deg``, ``length_scale_m``, ``n_modes``;
  - ``{"kind": "calm"}``: no wind;
  - ``{"kind": "skyway"}``: the wind the skyway carries (measured wind, say).

  The strings ``"paper"``, ``"calm"`` and ``"skyway"`` stand for ``{"kind": ...}``.
* ``seeds``: integers >= 0, the seed of the wind synthesis (unused by calm and skyway wind).
* ``swarms``: :class:`~sdaas_fast.Swarm` values or mappings of its arguments (``payload_kg``,
  ``battery_level``, ``reserve``, ...), each with an optional ``name`` (default ``swarm0``,
  ``swarm1``, ...); ``None`` is the paper's swarm.
* ``modes``: ``"adaptive"`` / ``"fixed"``; ``objectives``: ``"energy"`` / ``"reserve"``;
  ``wind_scalings``: ``"paper"`` / ``"quadratic"``.

A routing sweep adds a request set, the same for every scenario: ``requests`` (an integer N for
N seeded random (source, target) pairs of distinct nodes, drawn with ``requests_seed``; or a list
of node-id pairs), ``stations`` (None: the skyway's own, or, when it has none, the seeded default
``Stations.random(sky)``; a :class:`~sdaas_fast.routing.Stations`; or a mapping of
``Stations.random`` arguments ``share``, ``pads``, ``charge_power_w``, ``seed``), and the route
``objective``/``method``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._input import check_choice
from ..energy.formation import FormationTable
from ..energy.model import MODES, OBJECTIVES, EnergyModel
from ..energy.swarm import Swarm
from ..errors import InputError
from ..routing.defaults import DEFAULT_MAX_LABELS, METHODS, ROUTE_OBJECTIVES
from ..routing.stations import Stations
from ..skyway import Skyway
from ..wind.scaling import SCALINGS
from ..wind.service import ServiceWind
from ..wind.synth import WindField, field_wind, paper_wind

__all__ = ["WIND_KINDS", "Grid", "Scenario", "build_grid", "make_wind", "random_requests"]

WIND_KINDS: dict[str, tuple[str, ...]] = {
    "paper": ("weights", "direction_weights"),
    "field": ("speed_mps", "from_bearing_deg", "speed_variation", "direction_variation_deg", "length_scale_m",
              "n_modes"),
    "calm": (),
    "skyway": (),
}
"""Wind kinds of a sweep and the parameters each takes."""

_FIELD_REQUIRED = ("speed_mps", "from_bearing_deg")


@dataclass(frozen=True)
class Scenario:
    """One point of the grid: its position ``index`` and its parameters."""

    index: int
    wind: Mapping[str, Any]
    seed: int
    swarm: Swarm
    swarm_label: str
    mode: str
    objective: str
    wind_scaling: str

    def describe(self) -> str:
        w = dict(self.wind)
        return (f"wind={w}, seed={self.seed}, swarm={self.swarm_label!r}, mode={self.mode!r}, "
                f"objective={self.objective!r}, wind_scaling={self.wind_scaling!r}")

    def params(self) -> dict[str, Any]:
        """The scenario's parameters as plain columns (lists joined by commas)."""
        out: dict[str, Any] = {"scenario": self.index, "wind_kind": self.wind["kind"]}
        for k, v in self.wind.items():
            if k != "kind":
                out[f"wind_{k}"] = ",".join(f"{x:g}" for x in v) if isinstance(v, (list, tuple)) else v
        sw = self.swarm
        out.update(seed=self.seed, swarm=self.swarm_label, swarm_n_drones=sw.n_drones, swarm_speed_mps=sw.speed_mps,
                   swarm_payload_kg=float(np.mean(sw.payload_kg)),
                   swarm_battery_level_min=float(np.min(sw.battery_level)),
                   swarm_reserve_max=float(np.max(sw.reserve)), mode=self.mode, objective=self.objective,
                   wind_scaling=self.wind_scaling)
        return out


@dataclass(frozen=True, eq=False)
class Grid:
    """A checked grid: the skyway (calm; each scenario brings its wind), the formation table, the
    scenarios, and the routing part (``src``/``tgt`` node indices, or None)."""

    skyway: Skyway
    table: FormationTable
    scenarios: tuple[Scenario, ...]
    src: np.ndarray | None = None
    tgt: np.ndarray | None = None
    stations: Stations | None = None
    route_objective: str = "time"
    route_method: str = "exact"
    max_labels: int = DEFAULT_MAX_LABELS
    own_wind: ServiceWind | None = field(default=None, repr=False)

    @property
    def routing(self) -> bool:
        return self.src is not None

    def context(self) -> Grid:
        """The grid without its scenarios: what every worker needs once."""
        return Grid(self.skyway, self.table, (), self.src, self.tgt, self.stations, self.route_objective,
                    self.route_method, self.max_labels, self.own_wind)


def _wind_spec(spec: Any) -> dict[str, Any]:
    if isinstance(spec, str):
        spec = {"kind": spec}
    if not isinstance(spec, Mapping):
        raise InputError(f"expected a wind spec such as {{'kind': 'paper'}}, got {spec!r}", arg="wind")
    kind = spec.get("kind")
    if kind not in WIND_KINDS:
        raise InputError(f"wind kind: expected one of {tuple(WIND_KINDS)}, got {kind!r}", arg="wind")
    extra = sorted(set(spec) - {"kind", *WIND_KINDS[kind]})
    if extra:
        raise InputError(f"wind {kind!r}: unknown parameter(s) {extra}; it takes {list(WIND_KINDS[kind])}", arg="wind")
    if kind == "field":
        missing = [k for k in _FIELD_REQUIRED if k not in spec]
        if missing:
            raise InputError(f"wind 'field': needs {missing}", arg="wind")
    out = {"kind": kind}
    for k in WIND_KINDS[kind]:
        if k in spec:
            v = spec[k]
            out[k] = tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v
    return out


def make_wind(skyway: Skyway, spec: Mapping[str, Any], seed: int, own: ServiceWind | None = None) -> ServiceWind | None:
    """The wind of a scenario on the skyway (None: calm)."""
    kind = spec["kind"]
    params = {k: v for k, v in spec.items() if k != "kind"}
    if kind == "paper":
        return paper_wind(skyway, seed=seed, **params)
    if kind == "field":
        return field_wind(skyway, seed=seed, **params)
    if kind == "skyway":
        return own
    return None


def _check_wind(skyway: Skyway, spec: Mapping[str, Any], seed: int, own: ServiceWind | None) -> None:
    kind = spec["kind"]
    params = {k: v for k, v in spec.items() if k != "kind"}
    if kind == "paper":
        paper_wind(0, seed=seed, **params)  # checks the seed and weights without drawing
    elif kind == "field":
        WindField(seed=seed, **params)
        if not skyway.has_coordinates:
            raise InputError("wind 'field': needs node coordinates; this skyway has none", arg="wind")
    elif kind == "skyway" and own is None:
        raise InputError("wind 'skyway': this skyway carries no wind", arg="wind")


def _swarm(spec: Any, k: int) -> tuple[Swarm, str]:
    if spec is None:
        return Swarm(), f"swarm{k}"
    if isinstance(spec, Swarm):
        return spec, f"swarm{k}"
    if not isinstance(spec, Mapping):
        raise InputError(f"expected a Swarm or a mapping of its arguments, got {type(spec).__name__}", arg="swarms")
    kw = dict(spec)
    name = kw.pop("name", f"swarm{k}")
    try:
        return Swarm(**kw), str(name)
    except TypeError as e:
        raise InputError(f"swarm {name!r}: {e}", arg="swarms") from None


def _seed(s: Any) -> int:
    if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
        raise InputError(f"seed: expected an integer >= 0, got {s!r}", arg="seeds")
    return int(s)


def _axis(name: str, values: Any) -> list[Any]:
    if isinstance(values, (str, Mapping, Swarm)) or values is None:
        values = [values]
    if not isinstance(values, Iterable):
        raise InputError(f"{name}: expected a list, got {values!r}", arg=name)
    out = list(values)
    if not out:
        raise InputError(f"{name}: the grid needs at least one value", arg=name)
    return out


def random_requests(n_nodes: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` seeded random (source, target) node-index pairs with source != target."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"requests: expected an integer >= 1 or a list of pairs, got {n!r}", arg="requests")
    if n_nodes < 2:
        raise InputError("requests: random requests need a skyway of at least 2 nodes", arg="requests")
    rng = np.random.default_rng(_seed(seed))
    src = rng.integers(0, n_nodes, int(n))
    tgt = rng.integers(0, n_nodes - 1, int(n))
    tgt = tgt + (tgt >= src)
    return src.astype(np.int64), tgt.astype(np.int64)


def _requests(sky: Skyway, requests: Any, seed: int) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(requests, (int, np.integer)) and not isinstance(requests, bool):
        return random_requests(sky.n_nodes, int(requests), seed)
    pairs = list(requests)
    if not pairs:
        raise InputError("requests: no requests", arg="requests")
    src = np.empty(len(pairs), dtype=np.int64)
    tgt = np.empty(len(pairs), dtype=np.int64)
    for k, p in enumerate(pairs):
        if not (isinstance(p, (tuple, list, np.ndarray)) and len(p) == 2):
            raise InputError(f"requests[{k}]: expected a (source, target) pair of node ids, got {p!r}", arg="requests",
                             index=k)
        try:
            src[k], tgt[k] = sky.node_index(p[0]), sky.node_index(p[1])
        except KeyError as e:
            raise InputError(f"requests[{k}]: {e.args[0]}", arg="requests", index=k) from None
    return src, tgt


def _stations(sky: Skyway, stations: Any) -> Stations:
    if stations is None:
        own = Stations.from_skyway(sky)
        return own if own.n_stations else Stations.random(sky)
    if isinstance(stations, Stations):
        if len(stations) != sky.n_nodes:
            raise InputError(f"stations: has {len(stations)} nodes but the skyway has {sky.n_nodes}", arg="stations")
        return stations
    if isinstance(stations, Mapping):
        extra = sorted(set(stations) - {"share", "pads", "charge_power_w", "seed"})
        if extra:
            raise InputError(f"stations: unknown key(s) {extra}; expected share, pads, charge_power_w, seed",
                             arg="stations")
        return Stations.random(sky, **dict(stations))
    raise TypeError(f"stations: expected None, a Stations or a mapping of Stations.random arguments, "
                    f"got {type(stations).__name__}")


def build_grid(skyway: Skyway, *, seeds: Sequence[int] = (0,), swarms: Sequence[Any] = (None,),
               modes: Sequence[str] = ("adaptive",), objectives: Sequence[str] = ("energy",),
               wind: Sequence[Any] = ({"kind": "paper"},), wind_scalings: Sequence[str] = ("paper",),
               table: FormationTable | None = None, requests: Any = None, requests_seed: int = 0,
               stations: Any = None, route_objective: str = "time", route_method: str = "exact",
               max_labels: int = DEFAULT_MAX_LABELS) -> Grid:
    """The checked grid. Every scenario is checked before any work: a bad one is an
    :class:`~sdaas_fast.InputError` naming the first scenario that has it (index and
    parameters), with ``.index`` the scenario index and ``.arg`` the axis."""
    if not isinstance(skyway, Skyway):
        raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
    table = FormationTable.paper() if table is None else table
    if not isinstance(table, FormationTable):
        raise TypeError(f"table: expected a FormationTable, got {type(table).__name__}")
    axes = {name: _axis(name, v) for name, v in (("wind", wind), ("seeds", seeds), ("swarms", swarms),
                                                 ("modes", modes), ("objectives", objectives),
                                                 ("wind_scalings", wind_scalings))}
    own = skyway.wind
    # each axis value is checked once; the error names the first scenario that has the bad value
    checked: dict[tuple[str, int], Any] = {}

    def value(axis: str, k: int, make: Any) -> Any:
        key = (axis, k)
        if key not in checked:
            try:
                checked[key] = ("ok", make(axes[axis][k]))
            except (InputError, TypeError) as e:
                checked[key] = ("error", e)
        return checked[key]

    scenarios: list[Scenario] = []
    models: set[tuple[int, int]] = set()
    winds: set[tuple[int, int]] = set()
    dims = [range(len(axes[a])) for a in axes]
    for index, (w, s, sw, m, o, sc) in enumerate(itertools.product(*dims)):
        parts = {
            "wind": value("wind", w, _wind_spec),
            "seeds": value("seeds", s, _seed),
            "swarms": value("swarms", sw, lambda x, k=sw: _swarm(x, k)),
            "modes": value("modes", m, lambda x: (check_choice("mode", x, MODES), x)[1]),
            "objectives": value("objectives", o, lambda x: (check_choice("objective", x, OBJECTIVES), x)[1]),
            "wind_scalings": value("wind_scalings", sc, lambda x: (check_choice("wind_scaling", x, SCALINGS), x)[1]),
        }

        def fail(axis: str, e: BaseException, raw: dict[str, Any]) -> InputError:
            shown = ", ".join(f"{k}={v!r}" for k, v in raw.items())
            return InputError(f"scenario {index} ({shown}): {e}", arg=axis, index=index)

        raw = {a: axes[a][i] for a, i in zip(axes, (w, s, sw, m, o, sc), strict=True)}
        for axis, (state, v) in parts.items():
            if state == "error":
                raise fail(axis, v, raw) from None
        spec, seed = parts["wind"][1], parts["seeds"][1]
        swarm, label = parts["swarms"][1]
        try:
            if (w, s) not in winds:
                _check_wind(skyway, spec, seed, own)
                winds.add((w, s))
            if (sw, sc) not in models:
                EnergyModel(table, swarm, parts["wind_scalings"][1])  # the swarm's size against the table
                models.add((sw, sc))
        except (InputError, TypeError) as e:
            axis = "swarms" if isinstance(e, InputError) and e.arg in ("swarm", "table") else "wind"
            raise fail(axis, e, raw) from None
        scenarios.append(Scenario(index, spec, seed, swarm, label, parts["modes"][1], parts["objectives"][1],
                                  parts["wind_scalings"][1]))
    src = tgt = st = None
    if requests is not None:
        check_choice("route_objective", route_objective, ROUTE_OBJECTIVES)
        check_choice("route_method", route_method, METHODS)
        if isinstance(max_labels, bool) or not isinstance(max_labels, (int, np.integer)) or max_labels < 1:
            raise InputError(f"max_labels: expected an integer >= 1, got {max_labels!r}", arg="max_labels")
        src, tgt = _requests(skyway, requests, requests_seed)
        st = _stations(skyway, stations)
    elif stations is not None:
        raise InputError("stations: only for a routing sweep (give requests=)", arg="stations")
    calm = skyway.with_wind(None)
    return Grid(calm, table, tuple(scenarios), src, tgt, st, route_objective, route_method, int(max_labels), own)


def n_scenarios(**axes: Any) -> int:
    """How many scenarios the axes give (their sizes multiplied)."""
    return math.prod(len(_axis(k, v)) for k, v in axes.items())
