"""Composition: the best delivery route of a swarm through directed skyway services, with
charging stations of limited pads (MODEL.md section 8; the model is in ``docs/compose.md``).

The Rust core (``rust/src/compose/``) runs an exact multi-criteria label-setting search over
(node, per-drone battery vector) states, in A* order with admissible bounds that count the stops
(a station graph of lower-bound legs, ``rust/src/compose/bounds.rs``);
:mod:`sdaas_fast.compose_reference` is the slow literal brute force it is tested against. Quick
start::

    import sdaas_fast as sf
    from sdaas_fast.compose import Stations
    sky = sf.datasets.copenhagen()
    sky.paper_wind(seed=0)
    st = Stations.random(sky, share=0.1, pads=2, seed=0)
    r = sf.compose(sky, sky.node_ids[0], sky.node_ids[100], stations=st)
    r.feasible, r.total_time_s, r.total_energy_j
    print(r.table())
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from . import _core
from .formation import FormationTable
from .select import MODES, OBJECTIVES, _check_choice, resolve
from .swarm import Swarm
from .wind import SCALINGS
from .wind_synth import ServiceWind

if TYPE_CHECKING:  # pragma: no cover
    from .skyway import Skyway

__all__ = [
    "DEFAULT_CHARGE_POWER_W",
    "DEFAULT_MAX_LABELS",
    "DEFAULT_PADS",
    "DEFAULT_STATION_SHARE",
    "METHODS",
    "Planner",
    "Route",
    "RouteBatch",
    "Stations",
    "Stop",
    "charge_schedule",
    "compose",
    "compose_many",
]

DEFAULT_CHARGE_POWER_W = 100.0
"""Charge power per pad (W) where a station's power is unknown: the DJI Phantom 3 charger is
rated 100 W (a full 245 kJ battery then takes 2,451 s, about 41 min)."""
DEFAULT_PADS = 2
"""Pads per station in :meth:`Stations.random` (the follow-up papers' setting)."""
DEFAULT_STATION_SHARE = 0.1
"""Share of nodes that are stations in :meth:`Stations.random`."""
DEFAULT_MAX_LABELS = 4_000_000
"""Cap on the labels one query may create; beyond it the query stops with status 'label limit'."""
DEFAULT_STATION_GRAPH_MAX_ENTRIES = 100_000_000
"""Memory budget of the station graph behind the exact search's stop-aware bounds, in (station,
node in reach) entries of about 20 bytes (so about 2 GB); Porto needs far less. Over it the
graph is not kept and the search runs with its other bounds (still exact, slower)."""

ROUTE_OBJECTIVES = ("time", "energy")
METHODS = ("exact", "dijkstra_check", "dijkstra_node_time")
STATUS = ("ok", "unreachable", "battery", "label limit")
_REASONS = (
    "",
    "unreachable: no path from source to target over services with safe wind (< 13.8 m/s)",
    "battery: paths exist, but on none of them can every drone stay above its reserve, "
    "even charging at the stations",
    "label limit: the search created more than max_labels labels and stopped; raise max_labels",
)

RouteObjective = Literal["time", "energy"]
Method = Literal["exact", "dijkstra_check", "dijkstra_node_time"]


def charge_schedule(jobs: Sequence[float] | np.ndarray, pads: int) -> tuple[float, np.ndarray, np.ndarray, bool]:
    """Node time (s) of charge jobs (s, one per drone; 0 = already full) on ``pads`` identical
    pads: (makespan, pad per drone or -1, charge start per drone (s) or NaN, exact). The makespan
    is optimal for up to 8 non-empty jobs (branch and bound), LPT beyond (``exact`` False).

    >>> charge_schedule([3600, 3000, 2400, 1800, 1200], 3)[0]   # 60,50,40,30,20 min on 3 pads
    4200.0
    """
    if isinstance(pads, bool) or not isinstance(pads, (int, np.integer)) or pads < 1:
        raise ValueError(f"pads: expected an integer >= 1, got {pads!r}")
    return _core.charge_schedule(np.ascontiguousarray(jobs, dtype=np.float64), int(pads))


# ----------------------------------------------------------------------------- stations
@dataclass(frozen=True, eq=False)
class Stations:
    """Charging stations per node: ``pads`` (int64, 0 = no station) and ``charge_power_w``
    (W per pad; ignored where pads is 0)."""

    pads: np.ndarray
    charge_power_w: np.ndarray

    def __post_init__(self) -> None:
        pads = np.asarray(self.pads)
        if pads.ndim != 1:
            raise ValueError(f"stations.pads: expected a 1-D array, got shape {pads.shape}")
        if pads.dtype.kind not in "iub":
            raise TypeError(f"stations.pads: expected integers, got {pads.dtype}")
        pads = pads.astype(np.int64)
        power = np.asarray(self.charge_power_w, dtype=np.float64)
        if power.shape != pads.shape:
            raise ValueError(f"stations.charge_power_w: has shape {power.shape} but pads has {pads.shape}")
        bad = np.flatnonzero(pads < 0)
        if bad.size:
            raise ValueError(f"stations.pads[{bad[0]}] = {pads[bad[0]]}: pads must be >= 0")
        bad = np.flatnonzero((pads > 0) & ~(np.isfinite(power) & (power > 0)))
        if bad.size:
            raise ValueError(f"stations.charge_power_w[{bad[0]}] = {power[bad[0]]}: a station needs a finite power > 0 (W)")
        pads.setflags(write=False)
        power.setflags(write=False)
        object.__setattr__(self, "pads", pads)
        object.__setattr__(self, "charge_power_w", power)

    def __len__(self) -> int:
        return int(self.pads.shape[0])

    @property
    def n_stations(self) -> int:
        return int(np.count_nonzero(self.pads > 0))

    @classmethod
    def none(cls, n_nodes: int) -> Stations:
        """No stations at all."""
        return cls(np.zeros(n_nodes, dtype=np.int64), np.full(n_nodes, np.nan))

    @classmethod
    def from_skyway(cls, skyway: Skyway, *, default_power_w: float = DEFAULT_CHARGE_POWER_W) -> Stations:
        """The skyway's own ``pads`` and ``charge_power_w``; unknown power (NaN) at a station is
        ``default_power_w``."""
        pads = np.asarray(skyway.pads, dtype=np.int64)
        power = np.asarray(skyway.charge_power_w, dtype=np.float64)
        power = np.where((pads > 0) & np.isnan(power), float(default_power_w), power)
        return cls(pads, power)

    @classmethod
    def random(cls, skyway: Skyway | int, *, share: float = DEFAULT_STATION_SHARE, pads: int = DEFAULT_PADS,
               charge_power_w: float = DEFAULT_CHARGE_POWER_W, seed: int = 0) -> Stations:
        """A seeded random share of the nodes as stations, each with ``pads`` pads of
        ``charge_power_w`` W: exactly ``round(share * n_nodes)`` nodes, drawn without replacement
        by ``numpy.random.default_rng(seed)``."""
        n = skyway if isinstance(skyway, (int, np.integer)) else skyway.n_nodes
        if not (isinstance(share, (int, float)) and 0.0 <= share <= 1.0):
            raise ValueError(f"share: expected a number in [0, 1], got {share!r}")
        if isinstance(pads, bool) or not isinstance(pads, (int, np.integer)) or pads < 1:
            raise ValueError(f"pads: expected an integer >= 1, got {pads!r}")
        if not (math.isfinite(charge_power_w) and charge_power_w > 0):
            raise ValueError(f"charge_power_w: expected a finite power > 0 (W), got {charge_power_w!r}")
        rng = np.random.default_rng(seed)
        k = int(round(share * n))
        chosen = rng.choice(n, size=k, replace=False) if k else np.zeros(0, dtype=np.int64)
        p = np.zeros(n, dtype=np.int64)
        p[chosen] = int(pads)
        return cls(p, np.where(p > 0, float(charge_power_w), np.nan))

    @classmethod
    def from_mapping(cls, skyway: Skyway, mapping: Mapping[Any, Any], *,
                     default_power_w: float = DEFAULT_CHARGE_POWER_W) -> Stations:
        """``{node_id: pads}`` or ``{node_id: (pads, charge_power_w)}``; other nodes have none."""
        n = skyway.n_nodes
        p = np.zeros(n, dtype=np.int64)
        w = np.full(n, np.nan)
        for node, val in mapping.items():
            try:
                i = skyway.node_index(node)
            except KeyError:
                raise KeyError(f"stations: node {node!r} is not in this skyway") from None
            if isinstance(val, tuple):
                k, power = val
            else:
                k, power = val, default_power_w
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
                raise TypeError(f"stations[{node!r}]: pads must be an integer, got {k!r}")
            p[i] = int(k)
            w[i] = float(power)
        return cls(p, w)


def _stations(skyway: Skyway, stations: Any) -> Stations:
    if stations is None:
        return Stations.from_skyway(skyway)
    if isinstance(stations, Stations):
        if len(stations) != skyway.n_nodes:
            raise ValueError(f"stations: has {len(stations)} nodes but the skyway has {skyway.n_nodes}")
        return stations
    if isinstance(stations, Mapping):
        return Stations.from_mapping(skyway, stations)
    raise TypeError(f"stations: expected None, a Stations or a {{node_id: pads}} mapping, got {type(stations).__name__}")


def _wind(skyway: Skyway, wind: ServiceWind | None, table: FormationTable) -> tuple[np.ndarray, np.ndarray]:
    w = wind if wind is not None else skyway.wind
    if w is None:  # calm: no wind at all, direction code 0
        return np.zeros(skyway.n_services), np.zeros(skyway.n_services, dtype=np.int64)
    if not isinstance(w, ServiceWind):
        raise TypeError(f"wind: expected a ServiceWind, got {type(w).__name__}")
    if len(w) != skyway.n_services:
        raise ValueError(f"wind: has {len(w)} services but the skyway has {skyway.n_services}")
    return np.ascontiguousarray(w.select_speed_mps, dtype=np.float64), np.ascontiguousarray(w.codes_for(table), dtype=np.int64)


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Stop:
    """A charging stop: the swarm arrives at ``node`` (position ``position`` in the route's nodes)
    and every drone charges to full. ``node_time_s = charge_s + wait_s`` is the makespan of the
    drones' charge jobs ``job_s`` on the station's pads: ``charge_s`` is the longest single
    charge, ``wait_s`` the extra time spent waiting for a free pad. ``pad`` and ``start_s`` give
    the schedule (pad index and start time from arrival; -1 / NaN for a drone that was full)."""

    node: Any
    position: int
    charge_s: float
    wait_s: float
    pads: int
    charge_power_w: float
    job_s: np.ndarray
    pad: np.ndarray
    start_s: np.ndarray
    exact: bool

    @property
    def node_time_s(self) -> float:
        return self.charge_s + self.wait_s


@dataclass(frozen=True, eq=False)
class Route:
    """A composed delivery route (or why there is none).

    Attributes:
        feasible: a route exists; otherwise ``status`` ('unreachable', 'battery' or 'label limit')
            and ``reason`` say why, and the arrays are empty.
        nodes: node ids, source first, target last; ``node_index`` the same as indices.
        services: service index of each hop; ``formation`` its formation name.
        energy_j, travel_s: swarm energy (J) and travel time (s) of each hop.
        battery_j: (hops, drones) each drone's battery (J) on arrival after each hop, before any
            charge there; ``battery_level`` the same as fractions of capacity.
        start_battery_j: each drone's battery at the source (J).
        charge_s, wait_s: per node position, charge and wait time (s) of a stop there (0 if none).
        stops: the :class:`Stop` objects.
        total_time_s: delivery time = travel + charging + waiting (s).
        total_energy_j: flight energy of the whole swarm (J).
        labels: labels the search created (its work).
        optimal: the exact search proved the route optimal. False for the baselines, and for
            the exact search when it reached ``max_labels`` and returned the best route it knew
            (the better baseline's); ``status`` is then 'ok'.
    """

    feasible: bool
    status: str
    reason: str
    source: Any
    target: Any
    objective: str
    mode: str
    method: str
    nodes: list[Any]
    node_index: np.ndarray
    services: np.ndarray
    formation: tuple[str, ...]
    energy_j: np.ndarray
    travel_s: np.ndarray
    battery_j: np.ndarray
    start_battery_j: np.ndarray
    capacity_j: float
    stops: tuple[Stop, ...]
    total_time_s: float
    total_energy_j: float
    travel_time_s: float
    node_time_s: float
    labels: int
    optimal: bool
    length_m: np.ndarray = field(repr=False)
    lat: np.ndarray = field(repr=False)
    lon: np.ndarray = field(repr=False)

    @property
    def battery_level(self) -> np.ndarray:
        """Battery per drone after each hop, as a fraction of capacity."""
        return np.asarray(self.battery_j / self.capacity_j)

    @property
    def charge_s(self) -> np.ndarray:
        out = np.zeros(len(self.nodes))
        for s in self.stops:
            out[s.position] += s.charge_s
        return out

    @property
    def wait_s(self) -> np.ndarray:
        out = np.zeros(len(self.nodes))
        for s in self.stops:
            out[s.position] += s.wait_s
        return out

    @property
    def distance_m(self) -> float:
        return float(self.length_m.sum())

    def __bool__(self) -> bool:
        return self.feasible

    def __repr__(self) -> str:
        if not self.feasible:
            return f"Route({self.source!r} -> {self.target!r}: infeasible, {self.reason})"
        return (f"Route({self.source!r} -> {self.target!r}: {len(self.nodes) - 1} hops, {len(self.stops)} stops, "
                f"time {self.total_time_s:.1f} s, energy {self.total_energy_j:.1f} J, objective={self.objective!r}, "
                f"mode={self.mode!r})")

    def rows(self) -> list[dict[str, Any]]:
        """One row per node of the route: arrival time, hop in (formation, length, energy),
        charge/wait there, and the lowest drone battery on arrival."""
        out: list[dict[str, Any]] = []
        t = 0.0
        cs, ws = self.charge_s, self.wait_s
        for k, node in enumerate(self.nodes):
            row: dict[str, Any] = {"step": k, "node": node}
            if k == 0:
                row.update(formation="", length_m=0.0, travel_s=0.0, energy_j=0.0,
                           min_battery=float(self.start_battery_j.min() / self.capacity_j))
            else:
                t += float(self.travel_s[k - 1])
                row.update(formation=self.formation[k - 1], length_m=float(self.length_m[k - 1]),
                           travel_s=float(self.travel_s[k - 1]), energy_j=float(self.energy_j[k - 1]),
                           min_battery=float(self.battery_level[k - 1].min()))
            row["arrive_s"] = t
            row["charge_s"] = float(cs[k])
            row["wait_s"] = float(ws[k])
            t += float(cs[k] + ws[k])
            row["depart_s"] = t
            out.append(row)
        return out

    def table(self) -> str:
        """The route as a text table."""
        if not self.feasible:
            return f"no route from {self.source!r} to {self.target!r}: {self.reason}"
        head = ["step", "node", "formation", "length_m", "energy_j", "arrive_s", "charge_s", "wait_s", "depart_s", "min_battery"]
        lines = []
        for r in self.rows():
            lines.append([str(r["step"]), str(r["node"]), r["formation"], f"{r['length_m']:.1f}", f"{r['energy_j']:.0f}",
                          f"{r['arrive_s']:.1f}", f"{r['charge_s']:.1f}", f"{r['wait_s']:.1f}", f"{r['depart_s']:.1f}",
                          f"{100 * r['min_battery']:.1f}%"])
        widths = [max(len(h), *(len(x[j]) for x in lines)) for j, h in enumerate(head)]
        fmt = "  ".join("{:>" + str(w) + "}" for w in widths)
        body = [fmt.format(*head)] + [fmt.format(*x) for x in lines]
        body.append(f"total: {self.total_time_s:.1f} s ({self.travel_time_s:.1f} s travel + {self.node_time_s:.1f} s at "
                    f"{len(self.stops)} stops), {self.total_energy_j:.0f} J, {self.distance_m:.0f} m")
        return "\n".join(body)

    def geojson(self) -> dict[str, Any]:
        """A GeoJSON FeatureCollection: the path as a LineString (lon, lat) and a Point per stop
        (empty when infeasible or without coordinates)."""
        feats: list[dict[str, Any]] = []
        ok = self.feasible and bool(np.all(np.isfinite(self.lat)) and np.all(np.isfinite(self.lon)))
        if ok:
            feats.append({
                "type": "Feature",
                "geometry": {"type": "LineString",
                             "coordinates": [[float(x), float(y)] for x, y in zip(self.lon.tolist(), self.lat.tolist(), strict=True)]},
                "properties": {"source": _jsonable(self.source), "target": _jsonable(self.target),
                               "nodes": [_jsonable(n) for n in self.nodes], "formation": list(self.formation),
                               "total_time_s": self.total_time_s, "total_energy_j": self.total_energy_j,
                               "travel_time_s": self.travel_time_s, "node_time_s": self.node_time_s,
                               "distance_m": self.distance_m, "objective": self.objective, "mode": self.mode},
            })
            for s in self.stops:
                feats.append({
                    "type": "Feature",
                    "geometry": {"type": "Point", "coordinates": [float(self.lon[s.position]), float(self.lat[s.position])]},
                    "properties": {"node": _jsonable(s.node), "charge_s": s.charge_s, "wait_s": s.wait_s,
                                   "node_time_s": s.node_time_s, "pads": s.pads, "charge_power_w": s.charge_power_w},
                })
        return {"type": "FeatureCollection", "features": feats,
                "properties": {"feasible": self.feasible, "status": self.status, "reason": self.reason}}


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    return x if isinstance(x, (int, float, str)) else str(x)


@dataclass(frozen=True, eq=False)
class RouteBatch:
    """Per-request summary arrays of :meth:`Planner.route_many` (one entry per request).

    ``status`` codes index :data:`STATUS` ('ok', 'unreachable', 'battery', 'label limit');
    times (s) and energies (J) are NaN where infeasible."""

    source: np.ndarray
    target: np.ndarray
    status: np.ndarray
    total_time_s: np.ndarray
    total_energy_j: np.ndarray
    travel_time_s: np.ndarray
    node_time_s: np.ndarray
    n_stops: np.ndarray
    n_hops: np.ndarray
    labels: np.ndarray
    optimal: np.ndarray
    routes: list[Route] | None = None

    @property
    def feasible(self) -> np.ndarray:
        return np.asarray(self.status == 0)

    def counts(self) -> dict[str, int]:
        c = np.bincount(self.status.astype(np.int64), minlength=len(STATUS))
        return {name: int(c[k]) for k, name in enumerate(STATUS)}


# ----------------------------------------------------------------------------- planner
class Planner:
    """A skyway, its wind, stations, a swarm and a formation rule, prepared once (in Rust) for
    many route queries. :func:`compose` and :func:`compose_many` build one per call.

    Args: see :func:`compose`. ``formation`` (Fixed only) names the formation for the whole trip
    instead of the core's Fixed choice from the averaged wind of all the skyway's services.
    ``station_graph_max_entries`` is the memory budget of the station graph
    (:data:`DEFAULT_STATION_GRAPH_MAX_ENTRIES`; see :meth:`prepare`).
    """

    def __init__(self, skyway: Skyway, *, swarm: Swarm | None = None, table: FormationTable | None = None,
                 mode: str = "adaptive", stations: Stations | Mapping[Any, Any] | None = None,
                 wind: ServiceWind | None = None, formation_objective: str = "energy",
                 wind_scaling: str = "paper", formation: str | None = None,
                 max_labels: int = DEFAULT_MAX_LABELS,
                 station_graph_max_entries: int = DEFAULT_STATION_GRAPH_MAX_ENTRIES) -> None:
        from .skyway import Skyway

        if not isinstance(skyway, Skyway):
            raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
        _check_choice("mode", mode, MODES)
        _check_choice("formation_objective", formation_objective, OBJECTIVES)
        _check_choice("wind_scaling", wind_scaling, SCALINGS)
        if isinstance(max_labels, bool) or not isinstance(max_labels, (int, np.integer)) or max_labels < 1:
            raise ValueError(f"max_labels: expected an integer >= 1, got {max_labels!r}")
        if (isinstance(station_graph_max_entries, bool) or not isinstance(station_graph_max_entries, (int, np.integer))
                or station_graph_max_entries < 0):
            raise ValueError(f"station_graph_max_entries: expected an integer >= 0, got {station_graph_max_entries!r}")
        swarm, table = resolve(swarm, table)
        fixed: int | None = None
        if formation is not None:
            if mode != "fixed":
                raise ValueError("formation: only with mode='fixed' (Adaptive chooses per service)")
            if formation not in table.formations:
                raise ValueError(f"formation: expected one of {table.formations}, got {formation!r}")
            fixed = table.formations.index(formation)
        st = _stations(skyway, stations)
        speed, codes = _wind(skyway, wind, table)
        self.skyway = skyway
        self.swarm = swarm
        self.table = table
        self.mode = mode
        self.stations = st
        self.formation_objective = formation_objective
        self.wind_scaling = wind_scaling
        self.capacity_j = float(swarm.capacity_j)
        self._core = _core.Composer(
            np.ascontiguousarray(table.drag_n, dtype=np.float64).ravel(),
            np.ascontiguousarray(table.upwash_w, dtype=np.float64).ravel(),
            len(table.formations), len(table.directions), table.n_drones,
            table.reference_wind_speed_mps, table.drone_speed_mps,
            swarm.speed_mps, swarm.battery_mah, swarm.voltage_v, swarm.drone_mass_kg, swarm.base_power_w,
            np.ascontiguousarray(swarm.payload_kg, dtype=np.float64),
            np.ascontiguousarray(swarm.battery_level, dtype=np.float64),
            np.ascontiguousarray(swarm.reserve, dtype=np.float64),
            wind_scaling,
            skyway.n_nodes,
            np.ascontiguousarray(skyway.u, dtype=np.int64), np.ascontiguousarray(skyway.v, dtype=np.int64),
            np.ascontiguousarray(skyway.length_m, dtype=np.float64), speed, codes,
            np.ascontiguousarray(st.pads, dtype=np.int64), np.ascontiguousarray(st.charge_power_w, dtype=np.float64),
            mode, formation_objective, fixed, int(max_labels), int(station_graph_max_entries),
        )

    @property
    def fixed_formation(self) -> str | None:
        """The formation of the whole trip under Fixed (None for Adaptive or no safe service)."""
        f = self._core.fixed_formation
        return None if f < 0 else self.table.formations[f]

    def services(self) -> dict[str, np.ndarray]:
        """Per-service formation code, energy_j, travel_s, safe, flyable, drone_energy_j."""
        return self._core.services()

    def index(self, arg: str, node: Any) -> int:
        try:
            return self.skyway.node_index(node)
        except KeyError:
            raise KeyError(f"{arg}: node {node!r} is not in this skyway") from None

    def _route(self, d: dict[str, Any], source: Any, target: Any, objective: str, method: str) -> Route:
        sky = self.skyway
        status = int(d["status"])
        idx = np.asarray(d["nodes"], dtype=np.int64)
        svc = np.asarray(d["services"], dtype=np.int64)
        names = tuple(self.table.formations[int(f)] for f in np.asarray(d["formation"]).tolist())
        stops = tuple(
            Stop(node=sky._id(sky.node_ids, idx[s["position"]]), position=int(s["position"]), charge_s=float(s["charge_s"]),
                 wait_s=float(s["wait_s"]), pads=int(self.stations.pads[idx[s["position"]]]),
                 charge_power_w=float(self.stations.charge_power_w[idx[s["position"]]]), job_s=s["job_s"], pad=s["pad"],
                 start_s=s["start_s"], exact=bool(s["exact"]))
            for s in d["stops"])
        return Route(
            feasible=status == 0, status=STATUS[status], reason=_REASONS[status], source=source, target=target,
            objective=objective, mode=self.mode, method=method,
            nodes=[sky._id(sky.node_ids, i) for i in idx.tolist()], node_index=idx, services=svc, formation=names,
            energy_j=d["energy_j"], travel_s=d["travel_s"], battery_j=d["battery_j"], start_battery_j=d["start_battery_j"],
            capacity_j=self.capacity_j, stops=stops, total_time_s=float(d["total_time_s"]),
            total_energy_j=float(d["total_energy_j"]), travel_time_s=float(d["travel_time_s"]),
            node_time_s=float(d["node_time_s"]), labels=int(d["labels"]), optimal=bool(d["optimal"]), length_m=np.asarray(sky.length_m)[svc],
            lat=np.asarray(sky.lat)[idx], lon=np.asarray(sky.lon)[idx],
        )

    def prepare(self) -> int:
        """Builds the station graph that the exact search's stop-aware bounds use (otherwise
        built by the first query that needs it; about 13 s on Porto's 6,276 stations with 2
        cores, milliseconds on Copenhagen). Later calls are free. Returns the number of
        station-to-station lower-bound legs: 0 when the graph would exceed
        ``station_graph_max_entries`` (the search then uses its other bounds: still exact, slower
        on trips with several stops)."""
        return int(self._core.station_graph_legs())

    def route(self, source: Any, target: Any, *, objective: str = "time", method: str = "exact") -> Route:
        """One route between two node ids."""
        _check_choice("objective", objective, ROUTE_OBJECTIVES)
        _check_choice("method", method, METHODS)
        s, t = self.index("source", source), self.index("target", target)
        return self._route(self._core.route(s, t, objective, method), source, target, objective, method)

    def route_many(self, pairs: Iterable[tuple[Any, Any]] | np.ndarray, *, objective: str = "time", method: str = "exact",
                   full: bool = True, threads: int | None = None, by_index: bool = False) -> RouteBatch:
        """Many routes in parallel in Rust (rayon, GIL released); results do not depend on
        ``threads``. ``pairs`` are (source, target) node ids, or node indices with ``by_index``.
        With ``full`` the batch also holds every :class:`Route`."""
        _check_choice("objective", objective, ROUTE_OBJECTIVES)
        _check_choice("method", method, METHODS)
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
            raise ValueError(f"threads: expected an integer >= 1 or None, got {threads!r}")
        if by_index:
            arr = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
            bad = np.flatnonzero((arr < 0).any(axis=1) | (arr >= self.skyway.n_nodes).any(axis=1))
            if bad.size:
                raise ValueError(f"pairs[{bad[0]}]: {tuple(arr[bad[0]].tolist())}: node indices must be in 0..{self.skyway.n_nodes}")
            src, tgt = np.ascontiguousarray(arr[:, 0]), np.ascontiguousarray(arr[:, 1])
            ids = None
        else:
            plist = list(pairs)
            ids = plist
            for k, p in enumerate(plist):
                if not (isinstance(p, (tuple, list)) and len(p) == 2):
                    raise TypeError(f"pairs[{k}]: expected a (source, target) pair, got {p!r}")
            src = np.array([self.index(f"pairs[{k}] source", p[0]) for k, p in enumerate(plist)], dtype=np.int64)
            tgt = np.array([self.index(f"pairs[{k}] target", p[1]) for k, p in enumerate(plist)], dtype=np.int64)
        out = self._core.route_many(src, tgt, objective, method, bool(full), threads)
        routes = None
        if full:
            sky = self.skyway
            routes = []
            for k, d in enumerate(out["routes"]):
                a, b = (ids[k][0], ids[k][1]) if ids is not None else (sky._id(sky.node_ids, src[k]), sky._id(sky.node_ids, tgt[k]))
                routes.append(self._route(d, a, b, objective, method))
        return RouteBatch(source=src, target=tgt, status=out["status"], total_time_s=out["total_time_s"],
                          total_energy_j=out["total_energy_j"], travel_time_s=out["travel_time_s"],
                          node_time_s=out["node_time_s"], n_stops=out["n_stops"], n_hops=out["n_hops"],
                          labels=out["labels"], optimal=out["optimal"], routes=routes)


def compose(
    skyway: Skyway,
    source: Any,
    target: Any,
    *,
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    mode: str = "adaptive",
    objective: str = "time",
    stations: Stations | Mapping[Any, Any] | None = None,
    wind: ServiceWind | None = None,
    formation_objective: str = "energy",
    wind_scaling: str = "paper",
    formation: str | None = None,
    method: str = "exact",
    max_labels: int = DEFAULT_MAX_LABELS,
) -> Route:
    """The best delivery route of the swarm from ``source`` to ``target`` (node ids).

    Args:
        skyway: the network (:class:`~sdaas_fast.Skyway`).
        source, target: node ids; an unknown id is a KeyError naming it.
        swarm, table: the swarm (battery levels, reserves, payloads) and formation table
            (defaults: the paper's five DJI Phantom 3 at full battery, Table 3).
        mode: ``"adaptive"``: each service in the formation the selection picks for its own wind;
            ``"fixed"``: one formation for the whole trip, the core's Fixed choice from the
            averaged wind of the skyway's services (or ``formation``).
        objective: ``"time"`` (least delivery time: travel + charging + waiting) or ``"energy"``
            (least total flight energy; ties go to the least time).
        stations: ``None`` (the skyway's ``pads`` / ``charge_power_w``, unknown power =
            :data:`DEFAULT_CHARGE_POWER_W`), a :class:`Stations`, or ``{node_id: pads}`` /
            ``{node_id: (pads, power_w)}``. See :meth:`Stations.random` for the seeded default of
            the experiments.
        wind: per-service wind (default: the skyway's wind; calm when it has none).
        formation_objective: the selection objective that picks formations (``"energy"``, the
            paper's, or ``"reserve"``).
        wind_scaling: ``"paper"`` or ``"quadratic"``.
        formation: Fixed only: the formation name for the whole trip.
        method: ``"exact"`` (default), or a baseline: ``"dijkstra_check"``, ``"dijkstra_node_time"``
            (see :mod:`sdaas_fast.baselines`).
        max_labels: stop the search beyond this many labels (status 'label limit').

    Returns:
        A :class:`Route`; ``route.feasible`` is False with ``route.reason`` when there is none.
    """
    p = Planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                max_labels=max_labels)
    return p.route(source, target, objective=objective, method=method)


def compose_many(
    skyway: Skyway,
    pairs: Iterable[tuple[Any, Any]],
    *,
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    mode: str = "adaptive",
    objective: str = "time",
    stations: Stations | Mapping[Any, Any] | None = None,
    wind: ServiceWind | None = None,
    formation_objective: str = "energy",
    wind_scaling: str = "paper",
    formation: str | None = None,
    method: str = "exact",
    max_labels: int = DEFAULT_MAX_LABELS,
    threads: int | None = None,
) -> list[Route]:
    """:func:`compose` for many (source, target) pairs of node ids, run in parallel in Rust
    (rayon, GIL released). Results do not depend on ``threads``. For summary arrays only (faster
    on large batches) use ``Planner(...).route_many(pairs, full=False)``."""
    p = Planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                max_labels=max_labels)
    batch = p.route_many(pairs, objective=objective, method=method, full=True, threads=threads)
    assert batch.routes is not None
    return batch.routes
