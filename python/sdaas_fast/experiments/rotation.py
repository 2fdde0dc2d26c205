"""Rotation in flight on delivery routes (issue 14, ``sdaas reproduce`` section 8): a heterogeneous
swarm flies from a depot to seeded targets, once with drone ``i`` in position ``i`` throughout
(``assignment="fixed"``, the paper) and once reassigning positions before every service
(``assignment="best"``). Two measures: the share of deliveries the swarm can fly without any
charge, by distance from the depot (the range before the first charge), and, with charging
stations, the delivery time."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._geo import haversine_m
from ..energy.swarm import Swarm
from ..routing import Planner, Stations
from ..skyway import Skyway


@dataclass(frozen=True)
class RotationRun:
    """Per request: the distance from the depot (m), and for ``fixed`` and ``best`` whether the
    delivery is feasible without charging, and its time with the stations (s; NaN if none)."""

    depot: Any
    targets: list[Any]
    distance_m: np.ndarray
    no_charge: dict[str, np.ndarray]
    time_s: dict[str, np.ndarray]
    optimal_best: np.ndarray
    gap_best: np.ndarray
    stations: int


def run(sky: Skyway, swarm: Swarm, *, n_requests: int = 300, seed: int = 0,
        progress: bool = False) -> RotationRun:
    """Routes ``n_requests`` seeded deliveries from the depot (the node nearest the network's
    median point) on ``sky`` (its own wind) with both assignments; see :class:`RotationRun`."""
    lat0, lon0 = float(np.median(sky.lat)), float(np.median(sky.lon))
    depot_i = int(np.argmin(haversine_m(sky.lat, sky.lon, lat0, lon0)))
    rng = np.random.default_rng(seed)
    tgt = rng.choice(np.delete(np.arange(sky.n_nodes), depot_i), size=min(n_requests, sky.n_nodes - 1), replace=False)
    pairs = np.stack([np.full(len(tgt), depot_i), tgt], axis=1).astype(np.int64)
    dist = haversine_m(sky.lat[depot_i], sky.lon[depot_i], sky.lat[tgt], sky.lon[tgt])
    st = Stations.random(sky, seed=seed)
    none: dict[Any, int] = {}
    no_charge: dict[str, np.ndarray] = {}
    time_s: dict[str, np.ndarray] = {}
    optimal = gap = np.zeros(0)
    for a in ("fixed", "best"):
        p0 = Planner(sky, swarm=swarm, stations=none, assignment=a)
        b0 = p0.route_many(pairs, by_index=True, full=False, progress=progress)
        no_charge[a] = np.asarray(b0.feasible)
        p1 = Planner(sky, swarm=swarm, stations=st, assignment=a)
        b1 = p1.route_many(pairs, by_index=True, full=False, progress=progress)
        ok = np.asarray(b1.feasible)
        time_s[a] = np.where(ok, np.asarray(b1.total_time_s), math.nan)
        if a == "best":
            optimal = np.asarray(b1.optimal)
            gap = b1.gap("time")
    return RotationRun(sky.node_id(depot_i), [sky.node_id(int(t)) for t in tgt], dist, no_charge, time_s, optimal,
                       gap, st.n_stations)


def bins(r: RotationRun, width_m: float = 500.0) -> list[tuple[float, float, int, float, float]]:
    """Per distance band ``[lo, hi)`` (m): requests, and the share flyable without a charge under
    ``fixed`` and ``best``."""
    out = []
    top = float(np.max(r.distance_m)) if len(r.distance_m) else 0.0
    for lo in np.arange(0.0, top + width_m, width_m):
        m = (r.distance_m >= lo) & (r.distance_m < lo + width_m)
        n = int(m.sum())
        if n:
            out.append((float(lo), float(lo + width_m), n, float(r.no_charge["fixed"][m].mean()),
                        float(r.no_charge["best"][m].mean())))
    return out
