"""The pure-Python brute force for composition: the oracle :func:`sdaas_fast.compose` is tested
against. Slow and literal on purpose; only for small networks.

It enumerates every route of the form (``docs/compose.md``, "Why walks of simple segments")::

    source -> (simple path) -> stop 1 -> (simple path) -> stop 2 ... -> (simple path) -> target

where the stops are distinct stations (the source may be one) at which every drone charges to
full, and every other node is passed without charging. There is an optimal route of this form
among all walks (cycles between two stops and a second charge at the same station never help),
so its optimum is the optimum of the label-setting search, which searches all walks.

Per service, the formation, per-drone energies and swarm energy come from the literal selection
of :mod:`sdaas_fast.reference` (Adaptive: the best formation for the service's own wind; Fixed:
Algorithm 1's one formation from the averaged wind of all services, or ``formation``). The node
time is the makespan of the charge jobs on the pads, minimised over *every* assignment of the
drones to the pads.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import selection as reference
from ..routing.planner import service_wind
from ..routing.stations import resolve_stations
from ..energy.formation import FormationTable
from ..energy.model import resolve
from ..energy.swarm import Swarm
from ..wind.scaling import Scaling, UNSAFE_WIND_MPS

if TYPE_CHECKING:  # pragma: no cover
    from ..skyway import Skyway
    from ..wind.service import ServiceWind

__all__ = ["ReferenceRoute", "brute_force", "makespan"]

TIE_REL = 1e-9
"""Primary values within this relative distance of the best count as ties (then the secondary
criterion decides)."""


def makespan(jobs: list[float], pads: int) -> float:
    """The optimal makespan of ``jobs`` (s) on ``pads`` identical pads, over every assignment."""
    work = [j for j in jobs if j > 0.0]
    if not work:
        return 0.0
    best = math.inf
    for assign in itertools.product(range(pads), repeat=len(work)):
        loads = [0.0] * pads
        for j, p in zip(work, assign, strict=True):
            loads[p] += j
        best = min(best, max(loads))
    return best


@dataclass(frozen=True)
class ReferenceRoute:
    """The brute-force optimum: ``feasible``, the node indices, the stops (positions in
    ``nodes`` where the swarm charges), ``total_time_s``, ``total_energy_j``; ``n_routes`` is
    how many complete routes were enumerated."""

    feasible: bool
    nodes: list[int]
    stops: list[int]
    total_time_s: float
    total_energy_j: float
    n_routes: int


def brute_force(
    skyway: Skyway,
    source: Any,
    target: Any,
    *,
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    mode: str = "adaptive",
    objective: str = "time",
    stations: Any = None,
    wind: ServiceWind | None = None,
    formation_objective: str = "energy",
    wind_scaling: Scaling = "paper",
    formation: str | None = None,
    assignment: str = "fixed",
    rotation_s: float = 0.0,
) -> ReferenceRoute:
    """The optimal route by enumeration (same arguments as :func:`sdaas_fast.compose`). With
    ``assignment="best"`` (rotation in flight) every hop is tried under every permutation of
    drones to positions (``itertools.permutations``, so keep swarms small); ``rotation_s`` (s)
    is added to every hop flown under another permutation than the hop before it, unless the
    swarm charged (landed) between them or the hop is the first."""
    swarm, table = resolve(swarm, table)
    st = resolve_stations(skyway, stations)
    speed, codes = service_wind(skyway, wind, table)
    src = skyway.node_index(source)
    tgt = skyway.node_index(target)
    model = reference._Model(swarm, table, wind_scaling)
    n = table.n_drones
    lengths = np.asarray(skyway.length_m).tolist()
    speeds = speed.tolist()
    dirs = codes.tolist()
    us = np.asarray(skyway.u).tolist()
    vs = np.asarray(skyway.v).tolist()

    # the formation of each service, as the selection chooses it
    fixed = -1
    if mode == "fixed":
        if formation is not None:
            fixed = table.formations.index(formation)
        else:
            sel = reference.select(lengths, speeds, dirs, mode="fixed", objective=formation_objective,  # type: ignore[arg-type]
                                   swarm=swarm, table=table, wind_scaling=wind_scaling)
            fixed = int(sel.fixed_formation) if sel.fixed_formation is not None else -1
    # per service the energy of each drone in each position: options[k] lists the per-drone
    # energy vectors of every assignment (one, the identity, under "fixed")
    perms = list(itertools.permutations(range(n))) if assignment == "best" else [tuple(range(n))]
    options: list[list[tuple[list[float], tuple[int, ...]]]] = []
    drone_e: list[list[float] | None] = []
    swarm_e: list[float] = []
    travel: list[float] = []
    for k in range(len(lengths)):
        t = lengths[k] / model.v
        travel.append(t)
        w = speeds[k]
        if w >= UNSAFE_WIND_MPS or (mode == "fixed" and fixed < 0):
            options.append([])
            drone_e.append(None)
            swarm_e.append(math.nan)
            continue
        s = model.s(w)
        d = dirs[k]
        f = fixed if mode == "fixed" else model.select_formation(formation_objective, d, t, s)
        drone_e.append(model.drone_energies(f, d, t, s))
        swarm_e.append(model.swarm_energy(f, d, t, s))
        # every assignment's energies; without a rotation cost each distinct vector once
        # (positions of equal power give equal vectors: the same outcomes, enumerated once)
        vectors = [(tuple(t * (model.base[i] + s * model.aero[f][d][p[i]]) for i in range(n)), p) for p in perms]
        if not rotation_s:
            vectors = list({v: p for v, p in reversed(vectors)}.items())
        options.append([(list(v), p) for v, p in vectors])

    capacity = swarm.battery_mah * 3.6 * swarm.voltage_v
    level = np.asarray(swarm.battery_level, dtype=np.float64).tolist()
    reserve = np.asarray(swarm.reserve, dtype=np.float64).tolist()
    start = [(level[i] - reserve[i]) * capacity for i in range(n)]  # energy above the reserve
    full = [(1.0 - reserve[i]) * capacity for i in range(n)]
    pads = st.pads.tolist()
    power = st.charge_power_w.tolist()
    out_services: list[list[int]] = [[] for _ in range(skyway.n_nodes)]
    for k, a in enumerate(us):
        out_services[a].append(k)

    found: list[tuple[float, float, list[int], list[int]]] = []  # (time, energy, nodes, stops)

    def finish(t: float, e: float, nodes: list[int], stops: list[int]) -> None:
        found.append((t, e, list(nodes), list(stops)))

    def walk(x: int, battery: list[float], t: float, e: float, in_segment: set[int], used: set[int],
             nodes: list[int], stops: list[int], last: tuple[int, ...] | None = None) -> None:
        if x == tgt:
            finish(t, e, nodes, stops)
            return
        # stop here and charge every drone to full
        if pads[x] > 0 and x not in used:
            jobs = [(full[i] - battery[i]) / power[x] if battery[i] < full[i] else 0.0 for i in range(n)]
            node_time = makespan(jobs, pads[x])
            walk(x, list(full), t + node_time, e, {x}, used | {x}, nodes, [*stops, len(nodes) - 1])
        for k in out_services[x]:
            y = vs[k]
            if drone_e[k] is None or y in in_segment:
                continue
            for energies, perm in options[k]:
                if any(energies[i] > battery[i] for i in range(n)):
                    continue  # some drone would go below its reserve
                after = [battery[i] - energies[i] for i in range(n)]
                turn = rotation_s if last is not None and perm != last else 0.0
                walk(y, after, t + travel[k] + turn, e + swarm_e[k], in_segment | {y}, used, [*nodes, y], stops, perm)

    walk(src, start, 0.0, 0.0, {src}, set(), [src], [])
    if not found:
        return ReferenceRoute(False, [], [], math.nan, math.nan, 0)
    def key(r: tuple[float, float, list[int], list[int]]) -> tuple[float, float]:
        return (r[0], r[1]) if objective == "time" else (r[1], r[0])

    p_best = min(key(r)[0] for r in found)
    # ties in the primary (within TIE_REL) go to the least secondary
    tied = [r for r in found if key(r)[0] <= p_best + TIE_REL * abs(p_best)]
    r = min(tied, key=lambda r: key(r)[1])
    return ReferenceRoute(True, r[2], r[3], r[0], r[1], len(found))
