"""Composition: the best delivery route of a swarm through directed skyway services, with
charging stations of limited pads (MODEL.md section 8; the model is in ``docs/compose.md``).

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
from .._types import ComposerServices, RouteArrays
from .._input import check_choice
from ..energy.formation import FormationTable
from ..energy.model import MODES, OBJECTIVES, EnergyModel, Mode, Objective, resolve
from ..energy.swarm import Swarm
from ..errors import InputError
from ..skyway import Skyway
from ..wind.scaling import SCALINGS, Scaling
from ..wind.service import ServiceWind
from .defaults import (
    DEFAULT_MAX_LABELS,
    DEFAULT_STATION_GRAPH_MAX_ENTRIES,
    METHODS,
    REASONS,
    ROUTE_OBJECTIVES,
    STATUS,
    Method,
    RouteObjective,
)
from .route import Route, RouteBatch, Stop
from .stations import Stations, resolve_stations

__all__ = ["PLANNER_CACHE_SIZE", "Planner", "clear_planner_cache", "compose", "compose_many", "planner_cache_info",
           "service_wind"]


def service_wind(skyway: Skyway, wind: ServiceWind | None, table: FormationTable) -> tuple[np.ndarray, np.ndarray]:
    w = wind if wind is not None else skyway.wind
    if w is None:  # calm: no wind at all, direction code 0
        return np.zeros(skyway.n_services), np.zeros(skyway.n_services, dtype=np.int64)
    if not isinstance(w, ServiceWind):
        raise TypeError(f"wind: expected a ServiceWind, got {type(w).__name__}")
    if len(w) != skyway.n_services:
        raise InputError(f"wind: has {len(w)} services but the skyway has {skyway.n_services}", arg="wind")
    return np.ascontiguousarray(w.select_speed_mps, dtype=np.float64), np.ascontiguousarray(w.codes_for(table), dtype=np.int64)



class Planner:
    """A skyway, its wind, stations, a swarm and a formation rule, prepared once (in Rust) for
    many route queries. :func:`compose` and :func:`compose_many` build one per call.

    Args: see :func:`compose`. ``formation`` (Fixed only) names the formation for the whole trip
    instead of the core's Fixed choice from the averaged wind of all the skyway's services.
    ``station_graph_max_entries`` is the memory budget of the station graph
    (:data:`DEFAULT_STATION_GRAPH_MAX_ENTRIES`; see :meth:`prepare`).
    """

    def __init__(self, skyway: Skyway, *, swarm: Swarm | None = None, table: FormationTable | None = None,
                 mode: Mode = "adaptive", stations: Stations | Mapping[Any, Any] | None = None,
                 wind: ServiceWind | None = None, formation_objective: Objective = "energy",
                 wind_scaling: Scaling = "paper", formation: str | None = None,
                 max_labels: int = DEFAULT_MAX_LABELS,
                 station_graph_max_entries: int = DEFAULT_STATION_GRAPH_MAX_ENTRIES,
                 model: EnergyModel | None = None) -> None:
        if not isinstance(skyway, Skyway):
            raise TypeError(f"skyway: expected a Skyway, got {type(skyway).__name__}")
        check_choice("mode", mode, MODES)
        check_choice("formation_objective", formation_objective, OBJECTIVES)
        check_choice("wind_scaling", wind_scaling, SCALINGS)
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
        self._args: dict[str, Any] = {
            "skyway": skyway, "wind": wind, "stations": st, "model": model, "mode": mode,
            "formation_objective": formation_objective, "formation": formation, "max_labels": int(max_labels),
            "station_graph_max_entries": int(station_graph_max_entries)}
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
        self.options = _core.ComposeOptions(mode, formation_objective, fixed, int(max_labels),
                                            int(station_graph_max_entries))
        self._core = _core.Composer(
            model.handle, skyway.n_nodes,
            np.ascontiguousarray(skyway.u, dtype=np.int64), np.ascontiguousarray(skyway.v, dtype=np.int64),
            np.ascontiguousarray(skyway.length_m, dtype=np.float64), speed, codes,
            np.ascontiguousarray(st.pads, dtype=np.int64), np.ascontiguousarray(st.charge_power_w, dtype=np.float64),
            self.options,
        )
        with _LOCK:
            _STATS["builds"] += 1

    # ------------------------------------------------------------------ pickling
    def token(self) -> str:
        """A content token (hex digest) of everything the planner was built from (network, wind,
        stations, energy model, options): equal planners have equal tokens in every process."""
        if self._token is None:
            a = self._args
            w = a["wind"]
            wind = None if w is None else (w.speed_mps, w.direction, w.head_mps, w.cross_mps)
            self._token = content_token("Planner", a["skyway"].token(), wind, a["stations"].token(), a["model"].token(),
                                        a["mode"], a["formation_objective"], a["formation"], a["max_labels"],
                                        a["station_graph_max_entries"])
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
    def fixed_formation(self) -> str | None:
        """The formation of the whole trip under Fixed (None for Adaptive or no safe service)."""
        f = self._core.fixed_formation
        return None if f < 0 else self.table.formations[f]

    def services(self) -> ComposerServices:
        """Per-service formation code, energy_j, travel_s, safe, flyable, drone_energy_j."""
        return self._core.services()

    def index(self, arg: str, node: Any) -> int:
        try:
            return self.skyway.node_index(node)
        except KeyError:
            raise KeyError(f"{arg}: node {node!r} is not in this skyway") from None

    def _route(self, d: RouteArrays, source: Any, target: Any, objective: RouteObjective, method: Method) -> Route:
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

    def route(self, source: Any, target: Any, *, objective: RouteObjective = "time", method: Method = "exact") -> Route:
        """One route between two node ids."""
        check_choice("objective", objective, ROUTE_OBJECTIVES)
        check_choice("method", method, METHODS)
        s, t = self.index("source", source), self.index("target", target)
        d = self._core.route(s, t, objective, method)
        return self._route(d, source, target, objective, method)

    def _pairs(self, pairs: Iterable[tuple[Any, Any]] | np.ndarray, by_index: bool) -> tuple[np.ndarray, np.ndarray, list[Any] | None]:
        if by_index:
            arr = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
            bad = np.flatnonzero((arr < 0).any(axis=1) | (arr >= self.skyway.n_nodes).any(axis=1))
            if bad.size:
                raise InputError(f"pairs[{bad[0]}]: {tuple(arr[bad[0]].tolist())}: node indices must be in 0..{self.skyway.n_nodes}", arg="pairs")
            return np.ascontiguousarray(arr[:, 0]), np.ascontiguousarray(arr[:, 1]), None
        plist = list(pairs)
        for k, p in enumerate(plist):
            if not (isinstance(p, (tuple, list)) and len(p) == 2):
                raise TypeError(f"pairs[{k}]: expected a (source, target) pair, got {p!r}")
        src = np.array([self.index(f"pairs[{k}] source", p[0]) for k, p in enumerate(plist)], dtype=np.int64)
        tgt = np.array([self.index(f"pairs[{k}] target", p[1]) for k, p in enumerate(plist)], dtype=np.int64)
        return src, tgt, plist

    def _batch(self, src: np.ndarray, tgt: np.ndarray, objective: RouteObjective, method: Method, full: bool,
               threads: int | None) -> RouteBatch:
        src = aligned(np.asarray(src, dtype=np.int64))  # arrays sent through Dask may arrive unaligned
        tgt = aligned(np.asarray(tgt, dtype=np.int64))
        out = self._core.route_many(src, tgt, objective, method, bool(full), threads)
        routes = None
        if full:
            sky = self.skyway
            routes = [self._route(d, sky._id(sky.node_ids, src[k]), sky._id(sky.node_ids, tgt[k]), objective, method)
                      for k, d in enumerate(out["routes"])]
        return RouteBatch(source=src, target=tgt, status=out["status"], total_time_s=out["total_time_s"],
                          total_energy_j=out["total_energy_j"], travel_time_s=out["travel_time_s"],
                          node_time_s=out["node_time_s"], n_stops=out["n_stops"], n_hops=out["n_hops"],
                          labels=out["labels"], optimal=out["optimal"], routes=routes)

    def route_many(self, pairs: Iterable[tuple[Any, Any]] | np.ndarray, *, objective: RouteObjective = "time", method: Method = "exact",
                   full: bool = True, threads: int | None = None, by_index: bool = False, client: Any = None,
                   chunk_size: int | None = None, retries: int = DEFAULT_RETRIES,
                   progress: Callable[[int], None] | None = None) -> RouteBatch:
        """Many routes in parallel in Rust (rayon, GIL released); results do not depend on
        ``threads``. ``pairs`` are (source, target) node ids, or node indices with ``by_index``.
        With ``full`` the batch also holds every :class:`Route`.

        On a Dask cluster (``client``, a ``distributed.Client``; the ``distributed`` extra) the
        requests are cut into chunks of ``chunk_size`` (default: about 4 chunks per worker
        thread), one task each. The planner goes to every worker once (scattered, keyed by
        :meth:`token`) and each worker builds it, with its station graph, once and keeps it for
        every chunk (and later calls; :func:`planner_cache_info`). A chunk that fails is re-run
        up to ``retries`` times, one on a worker that dies is given to another. The batch comes
        back in request order, identical to the local run. ``threads`` (default: the host's cores
        shared among its Dask threads) is the Rust thread count of each chunk.

        Locally, ``chunk_size`` routes the requests chunk by chunk (same results).
        ``progress(k)`` is called with the number of requests each finished chunk held.
        """
        check_choice("objective", objective, ROUTE_OBJECTIVES)
        check_choice("method", method, METHODS)
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
            raise InputError(f"threads: expected an integer >= 1 or None, got {threads!r}", arg="threads")
        size = check_chunk_size(chunk_size)
        if client is not None:
            check_client(client)
        src, tgt, ids = self._pairs(pairs, by_index)
        n = int(src.shape[0])
        if client is not None and n:
            size = size or auto_chunk_size(n, client)
            by_host = host_threads(client) if threads is None else {}
            items = [(src[c], tgt[c], objective, method, bool(full), threads, by_host) for c in chunks(n, size)]
            tick = None if progress is None else (lambda k: progress(len(items[k][0])))
            batch = RouteBatch.concat(map_ordered(client, _route_chunk, self, items, retries=retries,
                                                  label="sdaas-route", progress=tick))
        elif size is not None and n:
            parts = []
            for c in chunks(n, size):
                parts.append(self._batch(src[c], tgt[c], objective, method, full, threads))
                if progress is not None:
                    progress(c.stop - c.start)
            batch = RouteBatch.concat(parts)
        else:
            batch = self._batch(src, tgt, objective, method, full, threads)
            if progress is not None:
                progress(n)
        if ids is not None and batch.routes is not None:
            routes = [r if (r.source is a and r.target is b) else dataclasses.replace(r, source=a, target=b)
                      for r, (a, b) in zip(batch.routes, ids, strict=True)]
            batch = dataclasses.replace(batch, routes=routes)
        return batch


def _route_chunk(planner: Planner, item: tuple[Any, ...]) -> RouteBatch:
    """One chunk of :meth:`Planner.route_many` on a Dask worker (by node index)."""
    src, tgt, objective, method, full, threads, by_host = item
    t = threads if threads is not None else task_threads(by_host)
    return planner._batch(src, tgt, objective, method, full, t)


_LOCK = threading.Lock()
_STATS = {"builds": 0, "restores": 0}
PLANNER_CACHE_SIZE = 4
"""Planners a process keeps after unpickling them (least recently used dropped first)."""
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
            (see :mod:`sdaas_fast.experiments.baselines`).
        max_labels: stop the search beyond this many labels (status 'label limit').
        model: an :class:`~sdaas_fast.energy.EnergyModel` instead of swarm, table and wind_scaling.

    Returns:
        A :class:`Route`; ``route.feasible`` is False with ``route.reason`` when there is none.
    """
    p = Planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                max_labels=max_labels, model=model)
    return p.route(source, target, objective=objective, method=method)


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
    client: Any = None,
    chunk_size: int | None = None,
) -> list[Route]:
    """:func:`compose` for many (source, target) pairs of node ids, run in parallel in Rust
    (rayon, GIL released). Results do not depend on ``threads``. For summary arrays only (faster
    on large batches) use ``Planner(...).route_many(pairs, full=False)``. With ``client`` (a
    ``distributed.Client``) the pairs run in chunks of ``chunk_size`` on the Dask cluster
    (:meth:`Planner.route_many`); the routes come back in order, identical to the local run."""
    p = Planner(skyway, swarm=swarm, table=table, mode=mode, stations=stations, wind=wind,
                formation_objective=formation_objective, wind_scaling=wind_scaling, formation=formation,
                max_labels=max_labels, model=model)
    batch = p.route_many(pairs, objective=objective, method=method, full=True, threads=threads, client=client,
                         chunk_size=chunk_size)
    assert batch.routes is not None
    return batch.routes
