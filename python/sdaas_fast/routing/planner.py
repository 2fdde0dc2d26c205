"""Composition: the best delivery route of a swarm through directed skyway services, with
charging stations of limited pads (the model is in ``docs/compose.md``; ``docs/model.md`` section 8).

The Rust core (``rust/src/compose/``) runs an exact multi-criteria label-setting search over
(node, per-drone battery vector) states, in A* order with admissible bounds that count the stops
(a station graph of lower-bound legs, ``rust/src/compose/bounds.rs``);
:mod:`sdaas_fast.reference.routing` is the slow literal brute force it is tested against. Quick
start::

    import sdaas_fast as sf
    from sdaas_fast.routing import Stations
    sky = sf.datasets.copenhagen().paper_wind(seed=0)
    st = Stations.random(sky, share=0.1, pads=2, seed=0)
    r = sf.compose(sky, sky.node_ids[0], sky.node_ids[100], stations=st)
    r.feasible, r.total_time_s, r.total_energy_j
    print(r.table())
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import threading
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from .. import _core
from .._executor import (
    DEFAULT_RETRIES,
    TokenCache,
    aligned,
    auto_chunk_size,
    check_chunk_size,
    check_client,
    chunks,
    content_token,
    host_threads,
    map_ordered,
    task_threads,
)
from .._geo import hilbert_order
from .._types import ComposerServices, RouteArrays
from .._input import check_choice, check_threads
from ..energy.formation import FormationTable
from ..energy.model import ASSIGNMENTS, MODES, OBJECTIVES, Assignment, EnergyModel, Mode, Objective, resolve
from ..energy.swarm import Swarm
from ..errors import InputError
from ..skyway import Skyway
from ..skyway.places import DEFAULT_MAX_SNAP_M, check_max_snap, is_point, snap
from ..wind.scaling import SCALINGS, Scaling
from ..wind.service import ServiceWind
from .defaults import (
    DEFAULT_MAX_LABELS,
    DEFAULT_ROTATION_MAX_LABELS,
    DEFAULT_STATION_GRAPH_MAX_ENTRIES,
    LOCAL_CHUNK,
    METHODS,
    REASONS,
    ROUTE_OBJECTIVES,
    STATUS,
    Method,
    RouteObjective,
)
from .route import Route, RouteBatch, Stop
from .stations import Stations, resolve_stations

__all__ = ["PLANNER_CACHE_SIZE", "Planner", "cached_planner", "clear_planner_cache", "compose", "compose_many", "index_pairs",
           "planner_cache_info", "service_wind"]


def node_order(skyway: Skyway) -> np.ndarray | None:
    """The planner's own numbering of the skyway's nodes: along a Hilbert curve over their
    coordinates (None, the given numbering, without coordinates). It changes no answer (routes
    come back in the skyway's node indices); nodes close on the map then sit close in memory, so
    the searches touch fewer cache lines: on Porto, side by side on one core each, the station
    graph was built 1.29x faster and exact requests ran 1.04-1.06x faster, with the same labels
    (``docs/compose.md``, "City scale")."""
    if not skyway.has_coordinates or skyway.n_nodes < 2:
        return None
    return hilbert_order(skyway.lat, skyway.lon)


def service_wind(skyway: Skyway, wind: ServiceWind | None, table: FormationTable) -> tuple[np.ndarray, np.ndarray]:
    w = wind if wind is not None else skyway.wind
    if w is None:  # calm: no wind at all, direction code 0
        return np.zeros(skyway.n_services), np.zeros(skyway.n_services, dtype=np.int64)
    if not isinstance(w, ServiceWind):
        raise TypeError(f"wind: expected a ServiceWind, got {type(w).__name__}")
    if len(w) != skyway.n_services:
        raise InputError(f"wind: has {len(w)} services but the skyway has {skyway.n_services}", arg="wind")
    return np.ascontiguousarray(w.select_speed_mps, dtype=np.float64), np.ascontiguousarray(w.codes_for(table), dtype=np.int64)



def index_pairs(pairs: Any, n_nodes: int) -> np.ndarray:
    """``pairs`` of node indices as an (n, 2) int64 array: exactly that shape (never reshaped),
    integer values only (integral floats are accepted; NaN, fractions and bools are not), each
    in 0..n_nodes. Errors name ``pairs`` and the row."""
    try:
        a = np.array(pairs)  # a copy first: another thread writing into pairs cannot change it after the checks
    except (TypeError, ValueError) as e:  # ragged
        raise InputError(f"pairs: cannot be read as an (n, 2) array of node indices ({e})", arg="pairs") from None
    if a.size == 0 and a.ndim <= 2 and (a.ndim < 2 or a.shape[1] in (0, 2)):
        return np.zeros((0, 2), dtype=np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise InputError(f"pairs: expected shape (n, 2) of (source, target) node indices, got shape {a.shape}", arg="pairs")
    if a.dtype == object:
        flat = a.tolist()
        for r, row in enumerate(flat):
            for v in row:
                if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
                    raise InputError(f"pairs[{r}] = {tuple(row)!r}: node indices must be integers, got {v!r}",
                                     arg="pairs", index=r)
                if not 0 <= int(v) < n_nodes:
                    raise InputError(f"pairs[{r}] = {tuple(row)!r}: node indices must be in 0..{n_nodes}", arg="pairs",
                                     index=r)
        return np.array(flat, dtype=np.int64).reshape(-1, 2)
    kind = a.dtype.kind
    if kind == "f":
        ok = np.isfinite(a) & (a == np.round(a))
        if not np.all(ok):
            r = int(np.argmin(ok.all(axis=1)))
            v = a[r][~ok[r]][0].item()
            what = "NaN" if v != v else repr(v)
            raise InputError(f"pairs[{r}] = {tuple(a[r].tolist())}: {what} is not a node index (integers only)",
                             arg="pairs", index=r)
    elif kind not in "iu":
        raise InputError(f"pairs: expected integer node indices, got dtype {a.dtype}", arg="pairs")
    bad = ((a < 0) | (a >= n_nodes)).any(axis=1)
    if np.any(bad):
        r = int(np.argmax(bad))
        raise InputError(f"pairs[{r}] = {tuple(a[r].tolist())}: node indices must be in 0..{n_nodes}", arg="pairs", index=r)
    return np.ascontiguousarray(a, dtype=np.int64)


def check_limits(epsilon: Any, time_limit_s: Any) -> tuple[float, float | None]:
    """``epsilon`` (a number >= 0) and ``time_limit_s`` (a number > 0, or None), checked."""
    if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(epsilon)) or float(epsilon) < 0:
        raise InputError(f"epsilon: expected a finite number >= 0 (0: exact), got {epsilon!r}", arg="epsilon")
    if time_limit_s is None:
        return float(epsilon), None
    if isinstance(time_limit_s, bool) or not isinstance(time_limit_s, (int, float, np.integer, np.floating)) \
            or not float(time_limit_s) > 0 or math.isnan(float(time_limit_s)):
        raise InputError(f"time_limit_s: expected a number of seconds > 0 or None, got {time_limit_s!r}",
                         arg="time_limit_s")
    return float(epsilon), float(time_limit_s)


def _checked_args(skyway: Skyway, *, swarm: Swarm | None = None, table: FormationTable | None = None,
                  mode: Mode = "adaptive", stations: Stations | Mapping[Any, Any] | None = None,
                  wind: ServiceWind | None = None, formation_objective: Objective = "energy",
                  wind_scaling: Scaling = "paper", formation: str | None = None,
                  max_labels: int = DEFAULT_MAX_LABELS,
                  station_graph_max_entries: int = DEFAULT_STATION_GRAPH_MAX_ENTRIES,
                  model: EnergyModel | None = None, max_snap_m: float = DEFAULT_MAX_SNAP_M,
                  assignment: Assignment = "fixed",
                  rotation_max_labels: int = DEFAULT_ROTATION_MAX_LABELS,
                  rotation_s: float = 0.0) -> tuple[dict[str, Any], int | None, np.ndarray, np.ndarray]:
    """The arguments of a :class:`Planner`, checked and resolved (energy model, stations,
    formation index), without building anything compiled."""
    if not isinstance(skyway, Skyway):
        raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
    check_choice("mode", mode, MODES)
    check_choice("formation_objective", formation_objective, OBJECTIVES)
    check_choice("wind_scaling", wind_scaling, SCALINGS)
    check_choice("assignment", assignment, ASSIGNMENTS)
    if (isinstance(rotation_max_labels, bool) or not isinstance(rotation_max_labels, (int, np.integer))
            or rotation_max_labels < 0):
        raise InputError(f"rotation_max_labels: expected an integer >= 0, got {rotation_max_labels!r}",
                         arg="rotation_max_labels")
    if (isinstance(rotation_s, bool) or not isinstance(rotation_s, (int, float, np.integer, np.floating))
            or not math.isfinite(rotation_s) or rotation_s < 0):
        raise InputError(f"rotation_s: expected a finite number of seconds >= 0, got {rotation_s!r}",
                         arg="rotation_s")
    if isinstance(max_labels, bool) or not isinstance(max_labels, (int, np.integer)) or max_labels < 1:
        raise InputError(f"max_labels: expected an integer >= 1, got {max_labels!r}", arg="max_labels")
    if (isinstance(station_graph_max_entries, bool) or not isinstance(station_graph_max_entries, (int, np.integer))
            or station_graph_max_entries < 0):
        raise InputError(f"station_graph_max_entries: expected an integer >= 0, got {station_graph_max_entries!r}",
                         arg="station_graph_max_entries")
    if model is None:
        swarm, table = resolve(swarm, table)
        model = EnergyModel(table, swarm, wind_scaling)
    elif not isinstance(model, EnergyModel):
        raise TypeError(f"model: expected an EnergyModel, got {type(model).__name__}")
    elif swarm is not None or table is not None or wind_scaling not in ("paper", model.wind_scaling):
        raise InputError("model: give either model= or swarm=/table=/wind_scaling=, not both", arg="model")
    table, swarm = model.table, model.swarm
    fixed: int | None = None
    if formation is not None:
        if mode != "fixed":
            raise InputError("formation: only with mode='fixed' (Adaptive chooses per service)", arg="formation")
        if formation not in table.formations:
            raise InputError(f"formation: expected one of {table.formations}, got {formation!r}", arg="formation")
        fixed = table.formations.index(formation)
    st = resolve_stations(skyway, stations)
    speed, codes = service_wind(skyway, wind, table)
    args: dict[str, Any] = {
        "skyway": skyway, "wind": wind, "stations": st, "model": model, "mode": mode,
        "formation_objective": formation_objective, "formation": formation, "max_labels": int(max_labels),
        "station_graph_max_entries": int(station_graph_max_entries),
        "assignment": assignment, "rotation_max_labels": int(rotation_max_labels)}
    if rotation_s:  # only when set, so that the tokens of earlier planners stay the same
        args["rotation_s"] = float(rotation_s)
    return args, fixed, speed, codes


def _token_of(a: dict[str, Any]) -> str:
    """The content token of checked planner arguments (see :meth:`Planner.token`)."""
    w = a["wind"]
    wind = None if w is None else (w.speed_mps, w.direction, w.head_mps, w.cross_mps)
    return content_token("Planner", a["skyway"].token(), wind, a["stations"].token(), a["model"].token(),
                         a["mode"], a["formation_objective"], a["formation"], a["max_labels"],
                         a["station_graph_max_entries"], a.get("assignment", "fixed"),
                         a.get("rotation_max_labels", DEFAULT_ROTATION_MAX_LABELS),
                         *([a["rotation_s"]] if a.get("rotation_s") else []))


def cached_planner(skyway: Skyway, *, max_snap_m: float = DEFAULT_MAX_SNAP_M, **kwargs: Any) -> Planner:
    """The :class:`Planner` of these arguments (those of :class:`Planner`) from this process's
    planner cache, built (and kept) on a miss. :func:`compose` and :func:`compose_many` use it,
    so a loop of one-off calls on the same skyway, wind, stations and model pays for the
    planner and its station graph once. The cache holds the :data:`PLANNER_CACHE_SIZE` most
    recently used planners (a Porto planner with its station graph is about 0.5 GB);
    :func:`planner_cache_info` counts its hits, :func:`clear_planner_cache` empties it. The key
    is the planner's content token (:meth:`Planner.token`), so an equal skyway built again, or
    unpickled, finds the same planner."""
    snap_m = check_max_snap(max_snap_m)
    checked = _checked_args(skyway, **kwargs)

    def build() -> Planner:
        p = Planner.__new__(Planner)
        p._setup(checked, snap_m)
        return p

    return _CACHE.get_or_build(f"{_token_of(checked[0])}|max_snap_m={snap_m!r}", build)


class Planner:
    """A skyway, its wind, stations, a swarm and a formation rule, prepared once (in Rust) for
    many route queries. :func:`compose` and :func:`compose_many` take theirs from a small
    process-wide cache (:func:`cached_planner`), so repeated one-off calls build it once.

    Args: see :func:`compose`. ``formation`` (Fixed only) names the formation for the whole trip
    instead of the core's Fixed choice from the averaged wind of all the skyway's services.
    ``station_graph_max_entries`` is the memory budget of the station graph
    (:data:`DEFAULT_STATION_GRAPH_MAX_ENTRIES`; see :meth:`prepare`). ``max_snap_m``: a place
    given as ``(lat, lon)`` is snapped to its nearest node, and refused (InputError naming the
    distance) when that node is farther than this (m; default 500; ``math.inf``: no limit).
    """

    def __init__(self, skyway: Skyway, *, swarm: Swarm | None = None, table: FormationTable | None = None,
                 mode: Mode = "adaptive", stations: Stations | Mapping[Any, Any] | None = None,
                 wind: ServiceWind | None = None, formation_objective: Objective = "energy",
                 wind_scaling: Scaling = "paper", formation: str | None = None,
                 max_labels: int = DEFAULT_MAX_LABELS,
                 station_graph_max_entries: int = DEFAULT_STATION_GRAPH_MAX_ENTRIES,
                 model: EnergyModel | None = None, max_snap_m: float = DEFAULT_MAX_SNAP_M,
                 assignment: Assignment = "fixed",
                 rotation_max_labels: int = DEFAULT_ROTATION_MAX_LABELS, rotation_s: float = 0.0) -> None:
        self._setup(_checked_args(
            skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
            formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
            max_labels=max_labels, station_graph_max_entries=station_graph_max_entries, model=model,
            assignment=assignment, rotation_max_labels=rotation_max_labels, rotation_s=rotation_s), max_snap_m)

    def _setup(self, checked: tuple[dict[str, Any], int | None, np.ndarray, np.ndarray], max_snap_m: float) -> None:
        a, fixed, speed, codes = checked
        skyway, model, st = a["skyway"], a["model"], a["stations"]
        table, swarm = model.table, model.swarm
        mode, formation_objective = a["mode"], a["formation_objective"]
        max_labels, station_graph_max_entries = a["max_labels"], a["station_graph_max_entries"]
        self._args: dict[str, Any] = a
        self._token: str | None = None
        self.skyway = skyway
        self.model = model
        self.swarm = swarm
        self.table = table
        self.mode: Mode = mode
        self.stations = st
        self.formation_objective: Objective = formation_objective
        self.wind_scaling: Scaling = model.wind_scaling
        self.capacity_j = float(swarm.capacity_j)
        self.max_snap_m = check_max_snap(max_snap_m)
        self.assignment: Assignment = a.get("assignment", "fixed")
        self.options = _core.ComposeOptions(mode, formation_objective, fixed, int(max_labels),
                                            int(station_graph_max_entries), self.assignment,
                                            int(a.get("rotation_max_labels", DEFAULT_ROTATION_MAX_LABELS)),
                                            float(a.get("rotation_s", 0.0)))
        self._core = _core.Composer(
            model.handle, skyway.n_nodes,
            np.ascontiguousarray(skyway.u, dtype=np.int64), np.ascontiguousarray(skyway.v, dtype=np.int64),
            np.ascontiguousarray(skyway.length_m, dtype=np.float64), speed, codes,
            np.ascontiguousarray(st.pads, dtype=np.int64), np.ascontiguousarray(st.charge_power_w, dtype=np.float64),
            self.options, node_order(skyway),
        )
        with _LOCK:
            _STATS["builds"] += 1

    # ------------------------------------------------------------------ pickling
    def token(self) -> str:
        """A content token (hex digest) of everything the planner was built from (network, wind,
        stations, energy model, options): equal planners have equal tokens in every process."""
        if self._token is None:
            self._token = _token_of(self._args)
        return self._token

    def __dask_tokenize__(self) -> str:
        return self.token()

    def __reduce__(self) -> tuple[Any, ...]:
        """The compiled composer cannot be pickled: a planner pickles as what it was built from
        (skyway, wind, stations, energy model, options) and its token, and is built again on the
        other side. A process keeps the planners it unpickled in a small cache keyed by that
        token (:func:`planner_cache_info`), so a Dask worker builds a planner, and its station
        graph, once however many chunks and calls send it."""
        return (_restore, (self.token(), pickle.dumps(self._args, protocol=pickle.HIGHEST_PROTOCOL)))

    @property
    def rotation_s(self) -> float:
        """The time a reassignment in flight costs (s; 0: free), from the options."""
        return float(self.options.rotation_s)

    @property
    def fixed_formation(self) -> str | None:
        """The formation of the whole trip under Fixed (None for Adaptive or no safe service)."""
        f = self._core.fixed_formation
        return None if f < 0 else self.table.formations[f]

    def services(self) -> ComposerServices:
        """Per-service formation code, energy_j, travel_s, safe, flyable, drone_energy_j."""
        return self._core.services()

    def index(self, arg: str, node: Any) -> int:
        """The node index of a node id, or of the node a place ``(lat, lon)`` snaps to."""
        return self.locate(arg, node)[0]

    def locate(self, arg: str, node: Any) -> tuple[int, float | None]:
        """(node index, snap distance in m) of a node id (distance None) or of a place
        ``(lat, lon)``, snapped to its nearest node within :attr:`max_snap_m`."""
        if is_point(node):
            return snap(self.skyway, node[0], node[1], self.max_snap_m, arg)
        try:
            return self.skyway.node_index(node), None
        except KeyError:
            raise KeyError(f"{arg}: node {node!r} is not in this skyway") from None
        except TypeError as e:
            raise TypeError(f"{arg}: {e}") from None

    def _route(self, d: RouteArrays, source: Any, target: Any, objective: RouteObjective, method: Method,
               snap_m: tuple[float | None, float | None] = (None, None)) -> Route:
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
            feasible=status == 0, status=STATUS[status], reason=REASONS[status], source=source, target=target,
            objective=objective, mode=self.mode, method=method,
            nodes=[sky._id(sky.node_ids, i) for i in idx.tolist()], node_index=idx, services=svc, formation=names,
            energy_j=d["energy_j"], travel_s=d["travel_s"], battery_j=d["battery_j"], start_battery_j=d["start_battery_j"],
            capacity_j=self.capacity_j, stops=stops, total_time_s=float(d["total_time_s"]),
            total_energy_j=float(d["total_energy_j"]), travel_time_s=float(d["travel_time_s"]),
            node_time_s=float(d["node_time_s"]), rotation_time_s=float(d["rotation_time_s"]), labels=int(d["labels"]), optimal=bool(d["optimal"]), length_m=np.asarray(sky.length_m)[svc],
            lat=np.asarray(sky.lat)[idx], lon=np.asarray(sky.lon)[idx], source_snap_m=snap_m[0], target_snap_m=snap_m[1],
            lower_bound=float(d["lower_bound"]), elapsed_s=float(d["elapsed_s"]),
            assignment=d["assignment"],
        )

    def prepare(self) -> int:
        """Builds the station graph that the exact search's stop-aware bounds use (otherwise
        built by the first query that needs it; 4-6 s on Porto's 6,276 stations with 2 cores,
        milliseconds on Copenhagen). Later calls are free. Returns the number of
        station-to-station lower-bound legs: 0 when the graph would exceed
        ``station_graph_max_entries`` (the search then uses its other bounds: still exact, slower
        on trips with several stops)."""
        return int(self._core.station_graph_legs())

    def route(self, source: Any, target: Any, *, objective: RouteObjective = "time", method: Method = "exact",
              epsilon: float = 0.0, time_limit_s: float | None = None) -> Route:
        """One route between two nodes: node ids, or places ``(lat, lon)`` snapped to the nearest
        node (``route.source`` is then the node id and ``route.source_snap_m`` the distance).

        ``epsilon`` (>= 0, default 0: exact): a bounded approximation, the route is proven within
        ``(1 + epsilon)`` of the optimum. ``time_limit_s`` (> 0, default None): stop the search
        after this long and return the best route known (a baseline's), with its proven
        ``route.lower_bound`` and ``route.gap``; status 'time limit' when none is known. Both
        are for the exact method (the baselines ignore them)."""
        check_choice("objective", objective, ROUTE_OBJECTIVES)
        check_choice("method", method, METHODS)
        eps, lim = check_limits(epsilon, time_limit_s)
        (s, ds), (t, dt) = self.locate("source", source), self.locate("target", target)
        d = self._core.route(s, t, objective, method, eps, lim)
        sky = self.skyway
        a = sky.node_id(s) if ds is not None else source
        b = sky.node_id(t) if dt is not None else target
        return self._route(d, a, b, objective, method, (ds, dt))

    def _route_many_chunked(self, src: np.ndarray, tgt: np.ndarray, objective: RouteObjective, method: Method,
                            full: bool, threads: int | None, progress: bool | Callable[[int], None],
                            chunk_size: int | None = None,
                            limits: tuple[float, float | None] = (0.0, None)) -> dict[str, Any]:
        n = int(src.shape[0])
        tick = progress if callable(progress) else None
        # Without chunk_size, batches up to LOCAL_CHUNK requests are one core call, larger ones
        # chunks of it, and the progress comes from inside each call (the watcher thread reads
        # the count of answered requests about every 50 ms). Small chunks cost: each chunk's end
        # waits for its slowest request while the other threads idle, and a target's bounds are
        # computed again in each chunk that has its requests (Copenhagen's 10,000 requests took
        # 20 % longer in 20 chunks than in one call)
        inside = chunk_size is None
        size = LOCAL_CHUNK if chunk_size is None else chunk_size
        bar = None if tick is not None else _bar(n, bool(progress))
        update = tick if tick is not None else (bar.update if bar is not None else None)
        if n <= size:
            try:
                one = dict(self._core.route_many(src, tgt, objective, method, full, threads, *limits,
                                                 update if inside else None))
            finally:
                if bar is not None:
                    bar.close()
            if not inside and update is not None:
                update(n)
            return one
        parts: list[dict[str, Any]] = []
        # the exact method shares the bounds of a target among the requests of a core call that
        # go to it (rust/src/compose/search.rs, TargetBounds): the chunks are cut from the
        # requests sorted by target (stable), and the answers put back in request order
        perm = np.argsort(tgt, kind="stable") if method == "exact" else None
        if perm is not None:
            src, tgt = src[perm], tgt[perm]
        try:
            for a in range(0, n, size):
                b = min(a + size, n)
                parts.append(dict(self._core.route_many(np.ascontiguousarray(src[a:b]), np.ascontiguousarray(tgt[a:b]),
                                                        objective, method, full, threads, *limits,
                                                        update if inside else None)))
                if not inside and update is not None:
                    update(b - a)
        finally:
            if bar is not None:
                bar.close()
        out: dict[str, Any] = {}
        for k, v in parts[0].items():
            out[k] = [x for p in parts for x in p[k]] if isinstance(v, list) else np.concatenate([p[k] for p in parts])
        if perm is not None:
            inv = np.empty_like(perm)
            inv[perm] = np.arange(n)
            for k, v in out.items():
                out[k] = [v[j] for j in inv] if isinstance(v, list) else v[inv]
        return out

    def _batch(self, src: np.ndarray, tgt: np.ndarray, objective: RouteObjective, method: Method, full: bool,
               threads: int | None, limits: tuple[float, float | None] = (0.0, None)) -> RouteBatch:
        """One chunk by node index (a Dask task runs this on a worker)."""
        src = aligned(np.asarray(src, dtype=np.int64))  # arrays sent through Dask may arrive unaligned
        tgt = aligned(np.asarray(tgt, dtype=np.int64))
        out = self._core.route_many(src, tgt, objective, method, bool(full), threads, *limits)
        routes = None
        if full:
            sky = self.skyway
            routes = [self._route(d, sky._id(sky.node_ids, src[k]), sky._id(sky.node_ids, tgt[k]), objective, method)
                      for k, d in enumerate(out["routes"])]
        return RouteBatch(source=src, target=tgt, status=out["status"], total_time_s=out["total_time_s"],
                          total_energy_j=out["total_energy_j"], travel_time_s=out["travel_time_s"],
                          node_time_s=out["node_time_s"], rotation_time_s=out["rotation_time_s"],
                          n_stops=out["n_stops"], n_hops=out["n_hops"],
                          labels=out["labels"], optimal=out["optimal"], lower_bound=out["lower_bound"], elapsed_s=out["elapsed_s"],
                          routes=routes)

    def route_many(self, pairs: Iterable[tuple[Any, Any]] | np.ndarray, *, objective: RouteObjective = "time", method: Method = "exact",
                   full: bool = True, threads: int | None = None, by_index: bool = False,
                   progress: bool | Callable[[int], None] = True, client: Any = None, chunk_size: int | None = None,
                   retries: int = DEFAULT_RETRIES, epsilon: float = 0.0,
                   time_limit_s: float | None = None) -> RouteBatch:
        """Many routes in parallel in Rust (rayon, GIL released); results do not depend on
        ``threads`` (nor on the chunks). ``pairs`` are (source, target) node ids or places, or
        node indices with ``by_index``. With ``full`` the batch also holds every :class:`Route`
        (``batch[k]``, ``for route in batch``). ``progress``: a tqdm bar on stderr for a batch
        that takes more than 1 s, or a callable given the number of requests answered since its
        last call. Locally a batch of up to 16,384 requests (``routing.defaults.LOCAL_CHUNK``) is
        one GIL-free core call, a larger one chunks of that size, and each call reports about
        every 50 ms; with ``chunk_size`` the chunks are of that many requests, reported as each
        chunk ends. Ctrl-C stops between and inside chunks.

        On a Dask cluster (``client``, a ``distributed.Client``; the ``distributed`` extra) the
        requests are cut into chunks of ``chunk_size`` (default: about 4 chunks per worker
        thread), one task each. The planner goes to every worker once and each worker builds it,
        with its station graph, once and keeps it for every chunk (and later calls;
        :func:`planner_cache_info`). A chunk that fails is re-run up to ``retries`` times; one on
        a worker that dies is given to another. The batch comes back in request order, identical
        to the local run. ``threads`` (default: the host's cores shared among its Dask threads)
        is the Rust thread count of each chunk. ``epsilon`` and ``time_limit_s`` (per request):
        see :meth:`route`."""
        check_choice("objective", objective, ROUTE_OBJECTIVES)
        check_choice("method", method, METHODS)
        limits = check_limits(epsilon, time_limit_s)
        check_threads(threads)
        if not (isinstance(progress, bool) or callable(progress)):
            raise TypeError(f"progress: expected True or False (or a callable), got {progress!r}")
        size = check_chunk_size(chunk_size)
        if client is not None:
            check_client(client)
        locs: list[tuple[tuple[int, float | None], tuple[int, float | None]]] = []
        if by_index:
            arr = index_pairs(pairs, self.skyway.n_nodes)
            src, tgt = np.ascontiguousarray(arr[:, 0]), np.ascontiguousarray(arr[:, 1])
            ids = None
        else:
            plist = list(pairs)
            ids = plist
            for k, p in enumerate(plist):
                if not (isinstance(p, (tuple, list)) and len(p) == 2):
                    raise TypeError(f"pairs[{k}]: expected a (source, target) pair, got {p!r}")
            locs = [(self.locate(f"pairs[{k}] source", p[0]), self.locate(f"pairs[{k}] target", p[1]))
                    for k, p in enumerate(plist)]
            src = np.array([a[0] for a, _ in locs], dtype=np.int64)
            tgt = np.array([b[0] for _, b in locs], dtype=np.int64)
        n = int(src.shape[0])
        if client is not None and n:
            size = size or auto_chunk_size(n, client)
            by_host = host_threads(client) if threads is None else {}
            items = [(src[c], tgt[c], objective, method, bool(full), threads, by_host, limits)
                     for c in chunks(n, size)]
            bar = None if callable(progress) else _bar(n, bool(progress))
            user_tick = progress if callable(progress) else None
            tick = None
            if bar is not None:
                tick = lambda k: bar.update(len(items[k][0]))  # noqa: E731
            elif user_tick is not None:
                tick = lambda k: user_tick(len(items[k][0]))  # noqa: E731
            try:
                batch = RouteBatch.concat(map_ordered(client, _route_chunk, self, items, retries=retries,
                                                      label="sdaas-route", progress=tick))
            finally:
                if bar is not None:
                    bar.close()
            if ids is None or batch.routes is None:
                return batch
            out_routes = batch.routes
        else:
            out = self._route_many_chunked(src, tgt, objective, method, bool(full), threads, progress, size, limits)
            out_routes = None
        routes = None
        if full:
            sky = self.skyway
            routes = []
            for k in range(n):
                snaps: tuple[float | None, float | None] = (None, None)
                if ids is not None:
                    (_, ds), (_, dt) = locs[k]
                    snaps = (ds, dt)
                    a = sky.node_id(int(src[k])) if ds is not None else ids[k][0]
                    b = sky.node_id(int(tgt[k])) if dt is not None else ids[k][1]
                else:
                    a, b = sky._id(sky.node_ids, src[k]), sky._id(sky.node_ids, tgt[k])
                if out_routes is not None:
                    routes.append(dataclasses.replace(out_routes[k], source=a, target=b, source_snap_m=snaps[0],
                                                      target_snap_m=snaps[1]))
                else:
                    routes.append(self._route(out["routes"][k], a, b, objective, method, snaps))
        if out_routes is not None:
            return dataclasses.replace(batch, routes=routes)
        return RouteBatch(source=src, target=tgt, status=out["status"], total_time_s=out["total_time_s"],
                          total_energy_j=out["total_energy_j"], travel_time_s=out["travel_time_s"],
                          node_time_s=out["node_time_s"], rotation_time_s=out["rotation_time_s"],
                          n_stops=out["n_stops"], n_hops=out["n_hops"],
                          labels=out["labels"], optimal=out["optimal"], lower_bound=out["lower_bound"], elapsed_s=out["elapsed_s"],
                          routes=routes)



def _route_chunk(planner: Planner, item: tuple[Any, ...]) -> RouteBatch:
    """One chunk of :meth:`Planner.route_many` on a Dask worker (by node index)."""
    src, tgt, objective, method, full, threads, by_host, limits = item
    t = threads if threads is not None else task_threads(by_host)
    return planner._batch(src, tgt, objective, method, full, t, limits)


_LOCK = threading.Lock()
_STATS = {"builds": 0, "restores": 0}
PLANNER_CACHE_SIZE = 4
"""Planners a process keeps (least recently used dropped first): those it unpickled and those
:func:`compose` / :func:`compose_many` built (:func:`cached_planner`)."""
_CACHE = TokenCache(PLANNER_CACHE_SIZE)


def _restore(token: str, blob: bytes) -> Planner:
    """Unpickles a :class:`Planner`: the cached one of this token, or a new one (built once)."""
    with _LOCK:
        _STATS["restores"] += 1

    def build() -> Planner:
        args = pickle.loads(blob)
        skyway = args.pop("skyway")
        p = Planner(skyway, **args)
        p._token = token
        return p

    return _CACHE.get_or_build(token, build)


def planner_cache_info() -> dict[str, int]:
    """This process's planner counters: ``builds`` (compiled composers built, each with its own
    station graph), ``restores`` (planners unpickled), ``hits`` (unpickled planners taken from
    the cache, not built), ``cached`` (planners held). On a cluster:
    ``client.run(planner_cache_info)`` gives them per worker."""
    with _LOCK:
        return {"builds": _STATS["builds"], "restores": _STATS["restores"], "hits": _CACHE.hits,
                "cached": len(_CACHE)}


def clear_planner_cache() -> None:
    """Empties this process's planner cache and zeroes its counters."""
    _CACHE.clear()
    with _LOCK:
        _STATS["builds"] = _STATS["restores"] = 0


def _bar(total: int, enabled: bool) -> Any:
    """A tqdm bar on stderr shown after 1 s (None when disabled)."""
    if not isinstance(enabled, bool):
        raise TypeError(f"progress: expected True or False, got {enabled!r}")
    if not enabled:
        return None
    from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

    return tqdm(total=total, desc="routes", unit="route", delay=1.0, leave=False)


def compose(
    skyway: Skyway,
    source: Any,
    target: Any,
    *,
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    mode: Mode = "adaptive",
    objective: RouteObjective = "time",
    stations: Stations | Mapping[Any, Any] | None = None,
    wind: ServiceWind | None = None,
    formation_objective: Objective = "energy",
    wind_scaling: Scaling = "paper",
    formation: str | None = None,
    method: Method = "exact",
    max_labels: int = DEFAULT_MAX_LABELS,
    model: EnergyModel | None = None,
    max_snap_m: float = DEFAULT_MAX_SNAP_M,
    epsilon: float = 0.0,
    time_limit_s: float | None = None,
    assignment: Assignment = "fixed",
    rotation_max_labels: int = DEFAULT_ROTATION_MAX_LABELS,
    rotation_s: float = 0.0,
) -> Route:
    """The best delivery route of the swarm from ``source`` to ``target`` (node ids or places).

    Args:
        skyway: the network (:class:`~sdaas_fast.Skyway`).
        source, target: node ids (an unknown id is a KeyError naming it), or places
            ``(lat, lon)`` in degrees, snapped to the nearest node (:meth:`Skyway.nearest_node`);
            the route reports the distance in ``source_snap_m`` / ``target_snap_m``.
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
            (see :mod:`sdaas_fast.experiments.baselines`).
        max_labels: stop the search beyond this many labels (status 'label limit').
        model: an :class:`~sdaas_fast.energy.EnergyModel` instead of swarm, table and wind_scaling.
        max_snap_m: a place farther than this (m, default 500) from every node is an
            :class:`~sdaas_fast.InputError` naming the distance (``math.inf``: no limit).
        epsilon: a bounded approximation (>= 0; 0, the default, is exact): the route is proven
            within ``(1 + epsilon)`` of the optimum (``route.lower_bound``, ``route.gap``).
        time_limit_s: stop the exact search after this long (s) and return the best route
            known, not proven optimal, with its proven ``route.lower_bound`` and ``route.gap``
            (status 'time limit' when none is known).
        assignment: who flies which position (Table 3: the drag differs by position).
            ``"fixed"`` (default, the paper): drone ``i`` flies position ``i``. ``"best"``:
            rotation in flight, the swarm may reassign positions before every service
            (``route.assignment`` says who flew where); never slower than ``"fixed"``, proven
            optimal over every assignment when the search over them finishes within
            ``rotation_max_labels`` (docs/compose.md, "Rotation in flight").
        rotation_max_labels: label budget of that search (``assignment="best"`` only; default
            :data:`DEFAULT_ROTATION_MAX_LABELS`; 0 skips it).
        rotation_s: time a reassignment in flight costs (s, >= 0; default 0, free): added
            whenever the assignment changes between two services flown without landing; after a
            charging stop, and at the source, the swarm takes off in any assignment at no cost
            (``route.rotation_time_s``; ``assignment="best"`` only, ``"fixed"`` never reassigns).

    Returns:
        A :class:`Route`; ``route.feasible`` is False with ``route.reason`` when there is none.

    The planner (and its station graph, seconds to build on a city) comes from a small
    process-wide cache keyed by the content of these arguments (:func:`cached_planner`), so a
    loop of ``compose`` calls on one skyway costs what :meth:`Planner.route` costs after the
    first call.
    """
    p = cached_planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                       formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                       max_labels=max_labels, model=model, max_snap_m=max_snap_m,
                       assignment=assignment, rotation_max_labels=rotation_max_labels, rotation_s=rotation_s)
    return p.route(source, target, objective=objective, method=method, epsilon=epsilon, time_limit_s=time_limit_s)


def compose_many(
    skyway: Skyway,
    pairs: Iterable[tuple[Any, Any]],
    *,
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    mode: Mode = "adaptive",
    objective: RouteObjective = "time",
    stations: Stations | Mapping[Any, Any] | None = None,
    wind: ServiceWind | None = None,
    formation_objective: Objective = "energy",
    wind_scaling: Scaling = "paper",
    formation: str | None = None,
    method: Method = "exact",
    max_labels: int = DEFAULT_MAX_LABELS,
    threads: int | None = None,
    model: EnergyModel | None = None,
    max_snap_m: float = DEFAULT_MAX_SNAP_M,
    progress: bool = True,
    client: Any = None,
    chunk_size: int | None = None,
    epsilon: float = 0.0,
    time_limit_s: float | None = None,
    assignment: Assignment = "fixed",
    rotation_max_labels: int = DEFAULT_ROTATION_MAX_LABELS,
    rotation_s: float = 0.0,
) -> RouteBatch:
    """:func:`compose` for many (source, target) pairs of node ids or places, run in parallel in
    Rust (rayon, GIL released). Results do not depend on ``threads``. Returns a
    :class:`RouteBatch` with every route: ``len(batch)``, ``batch[k]`` (a :class:`Route`),
    ``for route in batch``, and the summary arrays. ``progress``: a tqdm bar after 1 s. With ``client`` (a ``distributed.Client``) the pairs run
    in chunks of ``chunk_size`` on the Dask cluster (:meth:`Planner.route_many`); the routes
    come back in order, identical to the local run. ``epsilon`` and ``time_limit_s`` (per
    request), ``assignment``, ``rotation_max_labels`` and ``rotation_s``: see :func:`compose`. For
    summary arrays only (faster on large batches) use ``Planner(...).route_many(pairs, full=False)``."""
    p = cached_planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                       formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                       max_labels=max_labels, model=model, max_snap_m=max_snap_m,
                       assignment=assignment, rotation_max_labels=rotation_max_labels, rotation_s=rotation_s)
    return p.route_many(pairs, objective=objective, method=method, full=True, threads=threads, progress=progress,
                        client=client, chunk_size=chunk_size, epsilon=epsilon, time_limit_s=time_limit_s)
