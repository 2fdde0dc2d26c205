"""Composed routes: :class:`Stop` (a charging stop), :class:`Route` (one route, or why there is
none) and :class:`RouteBatch` (summary arrays of many)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar, overload

import numpy as np

from .defaults import STATUS

__all__ = ["Route", "RouteBatch", "Stop"]

_T = TypeVar("_T")


def _restore(cls: type[_T], values: dict[str, Any]) -> _T:
    """Unpickles a :class:`Route` or :class:`RouteBatch` from its fields."""
    return cls(**values)


def _fields(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in fields(obj)}


def _gap(value: float, bound: float) -> float:
    if value != value or bound != bound:
        return float("nan")
    if value > 0:
        return max(0.0, (value - bound) / value)
    return 0.0 if value == bound else float("nan")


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
            the exact search when it reached ``max_labels`` or ``time_limit_s`` and returned the
            best route it knew (the better baseline's; ``status`` is then 'ok'), or ran with
            ``epsilon > 0``.
        lower_bound: a proven lower bound of the optimum in the route's objective (s for
            ``time``, J for ``energy``): the route's own value when it is proven optimal; NaN for
            the baselines and without a route. ``gap`` is ``(value - lower_bound) / value``, 0
            when optimal; ``lower_bound_s`` the bound of a ``time`` route (NaN otherwise).
        elapsed_s: the query's wall-clock time in the core (s).
        assignment: with ``assignment="best"`` (rotation in flight), (hops, drones) int8: the
            position each drone flew on each hop (``assignment[k, i]``; positions index the
            formation table's drones, Table 3's "Drone 1".."Drone 5"); None with ``"fixed"``
            (drone ``i`` flies position ``i`` throughout).
        rotation_time_s: time spent reassigning positions in flight (s): the planner's
            ``rotation_s`` times the hops flown with another assignment than the hop before
            without a stop between (:attr:`rotated`); included in ``total_time_s``; 0 without a
            rotation cost.
        source_snap_m, target_snap_m: when the source (target) was given as a place
            ``(lat, lon)``, the distance (m) from it to the node it was snapped to; None for a
            node id.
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
    source_snap_m: float | None = None
    target_snap_m: float | None = None
    lower_bound: float = float("nan")
    elapsed_s: float = float("nan")
    assignment: np.ndarray | None = None
    rotation_time_s: float = 0.0

    @property
    def rotated(self) -> np.ndarray:
        """Per hop (bool): the swarm reassigned positions just before it, in flight (another
        assignment than the hop before, with no stop between). All False with ``"fixed"``."""
        n_hops = max(len(self.nodes) - 1, 0)
        out = np.zeros(n_hops, dtype=bool)
        if self.assignment is None or n_hops == 0:
            return out
        a = np.asarray(self.assignment)
        stopped = {s.position for s in self.stops}
        for k in range(1, n_hops):
            out[k] = k not in stopped and not np.array_equal(a[k], a[k - 1])
        return out

    @property
    def value(self) -> float:
        """The route's value in its objective: ``total_time_s`` (time) or ``total_energy_j``."""
        return self.total_time_s if self.objective == "time" else self.total_energy_j

    @property
    def gap(self) -> float:
        """Proven relative gap ``(value - lower_bound) / value`` (0: proven optimal; NaN without
        a bound)."""
        return _gap(self.value, self.lower_bound)

    @property
    def lower_bound_s(self) -> float:
        """The proven lower bound of the optimal delivery time (s) of a ``time`` route (NaN for
        an ``energy`` route, whose bound is ``lower_bound`` in J)."""
        return self.lower_bound if self.objective == "time" else float("nan")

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

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its fields (arrays, stops and numbers)."""
        return (_restore, (Route, _fields(self)))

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
        turned = self.rotated
        # the time of one reassignment (s), spent at the node before the hop
        each = self.rotation_time_s / int(turned.sum()) if turned.any() else 0.0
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
            row["rotate_s"] = each if k < len(turned) and turned[k] else 0.0
            t += float(cs[k] + ws[k]) + row["rotate_s"]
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
        turns = (f" + {self.rotation_time_s:.1f} s for {int(self.rotated.sum())} reassignments"
                 if self.rotation_time_s > 0 else "")
        body.append(f"total: {self.total_time_s:.1f} s ({self.travel_time_s:.1f} s travel + {self.node_time_s:.1f} s at "
                    f"{len(self.stops)} stops{turns}), {self.total_energy_j:.0f} J, {self.distance_m:.0f} m")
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
                               "rotation_time_s": self.rotation_time_s, "distance_m": self.distance_m, "objective": self.objective, "mode": self.mode},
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


@dataclass(frozen=True, eq=False, repr=False)
class RouteBatch:
    """Many routes: what :meth:`Planner.route_many` and :func:`compose_many` return. Per-request
    summary arrays (one entry per request), and with ``full`` every :class:`Route`: the batch is
    a sequence of them (``len(batch)``, ``batch[k]``, ``batch[a:b]`` (a list), ``for r in batch``).

    ``status`` codes index :data:`STATUS` ('ok', 'unreachable', 'battery', 'label limit');
    times (s) and energies (J) are NaN where infeasible."""

    source: np.ndarray
    target: np.ndarray
    status: np.ndarray
    total_time_s: np.ndarray
    total_energy_j: np.ndarray
    travel_time_s: np.ndarray
    node_time_s: np.ndarray
    rotation_time_s: np.ndarray
    """Per request: the time spent reassigning positions in flight (s; see
    :attr:`Route.rotation_time_s`)."""
    n_stops: np.ndarray
    n_hops: np.ndarray
    labels: np.ndarray
    optimal: np.ndarray
    lower_bound: np.ndarray
    """Per request: the proven lower bound of the optimum (see :attr:`Route.lower_bound`)."""
    elapsed_s: np.ndarray
    """Per request: its wall-clock time in the core (s), measured inside the batch."""
    routes: list[Route] | None = None

    @property
    def feasible(self) -> np.ndarray:
        """Per request: a route exists."""
        return np.asarray(self.status == 0)

    def gap(self, objective: str = "time") -> np.ndarray:
        """Per request: the proven relative gap in ``objective`` (that of the batch's requests;
        0 where proven optimal, NaN without a route or a bound)."""
        v = self.total_time_s if objective == "time" else self.total_energy_j
        return np.array([_gap(float(a), float(b)) for a, b in zip(v, self.lower_bound, strict=True)])

    def __len__(self) -> int:
        return int(self.status.shape[0])

    def _full(self) -> list[Route]:
        if self.routes is None:
            raise TypeError("this batch holds summary arrays only (route_many(..., full=False)); use full=True for "
                            "the routes")
        return self.routes

    @overload
    def __getitem__(self, k: int) -> Route: ...

    @overload
    def __getitem__(self, k: slice) -> list[Route]: ...

    def __getitem__(self, k: int | slice) -> Route | list[Route]:
        return self._full()[k]

    def __iter__(self) -> Iterator[Route]:
        return iter(self._full())

    def __repr__(self) -> str:
        c = self.counts()
        return (f"RouteBatch({len(self)} requests: " + ", ".join(f"{k} {v}" for k, v in c.items() if v)
                + ("" if self.routes is not None else "; summary only") + ")")

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its arrays (and routes, when it holds them)."""
        return (_restore, (RouteBatch, _fields(self)))

    @classmethod
    def concat(cls, parts: list[RouteBatch]) -> RouteBatch:
        """The batches one after the other (request order kept); routes only if every part has them."""
        if not parts:
            raise ValueError("RouteBatch.concat: no batches")
        names = [f.name for f in fields(cls) if f.name != "routes"]
        values: dict[str, Any] = {n: np.concatenate([getattr(p, n) for p in parts]) for n in names}
        routes = None
        if all(p.routes is not None for p in parts):
            routes = [r for p in parts for r in (p.routes or [])]
        return cls(**values, routes=routes)

    def counts(self) -> dict[str, int]:
        c = np.bincount(self.status.astype(np.int64), minlength=len(STATUS))
        return {name: int(c[k]) for k, name in enumerate(STATUS)}

