"""The pure-Python reference: a literal transcription of the paper's Algorithms 1 and 2.

Slow and obvious on purpose; it is the oracle the Rust core is tested against. One loop per
service, plain floats, no numpy inside the loops (numpy only converts the inputs and packs the
result). Same signature and result as :func:`sdaas_fast.select`.

The model (``docs/model.md``: "Formation table", "Wind speed", "Energy and feasibility"), per drone ``i`` in formation ``f`` with wind from ``d``::

    t        = L / v
    P_fr[i]  = P0 * ((m + payload[i]) / m) ** 1.5
    P_a[f][d][i] = drag[f][d][i] * v_ref + upwash[f][i]
    E_i      = t * (P_fr[i] + s(w) * P_a[f][d][i])
    E_swarm  = t * (sum_i P_fr[i] + s(w) * sum_i P_a[f][d][i])
    feasible = E_i <= (level[i] - reserve[i]) * capacity for every drone

With ``assignment="best"`` (docs/model.md, "Who flies where") drone ``i`` flies position
``sigma(i)``: ``E_i = t * (P_fr[i] + s(w) * P_a[f][d][sigma(i)])``, and ``sigma`` maximises the worst
reserve ``min_i (available[i] - E_i)``, the lexicographically smallest among the optimal ones. For
swarms of up to 6 drones every permutation is enumerated, in lexicographic order; larger swarms
use the textbook bottleneck assignment (thresholds sorted, binary search, augmenting paths).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from .._input import check_values
from ..energy.formation import FormationTable
from .._input import check_choice
from ..energy.model import ASSIGNMENTS, Assignment, Mode, Objective
from ..selection.result import Reason, SelectionResult
from ..selection.selector import prepare
from ..energy.swarm import Swarm
from ..wind.scaling import Scaling, UNSAFE_WIND_MPS, wind_factor

__all__ = ["select"]


def _add_up(xs: list[float]) -> float:
    """Left-to-right sum (not Python 3.12's compensated ``sum``), as the Rust core does."""
    total = 0.0
    for x in xs:
        total += x
    return total


class _Model:
    """The per-swarm constants, computed literally."""

    def __init__(self, swarm: Swarm, table: FormationTable, scaling: Scaling) -> None:
        self.n_formations = len(table.formations)
        self.n_directions = len(table.directions)
        self.n = table.n_drones
        self.v = swarm.speed_mps
        self.scaling = scaling
        self.ref_wind = table.reference_wind_speed_mps
        drag = table.drag_n.tolist()
        upwash = table.upwash_w.tolist()
        v_ref = table.drone_speed_mps
        self.aero = [
            [[drag[f][d][i] * v_ref + upwash[f][i] for i in range(self.n)] for d in range(self.n_directions)]
            for f in range(self.n_formations)
        ]
        self.aero_sum = [[_add_up(self.aero[f][d]) for d in range(self.n_directions)] for f in range(self.n_formations)]
        m = swarm.drone_mass_kg
        self.base = [swarm.base_power_w * ((m + p) / m) ** 1.5 for p in np.asarray(swarm.payload_kg).tolist()]
        self.base_sum = _add_up(self.base)
        capacity = swarm.battery_mah * 3.6 * swarm.voltage_v
        self.available = [(b - r) * capacity for b, r in zip(np.asarray(swarm.battery_level).tolist(), np.asarray(swarm.reserve).tolist())]

    def s(self, w: float) -> float:
        return wind_factor(w, scaling=self.scaling, reference_wind_speed_mps=self.ref_wind)

    def drone_energies(self, f: int, d: int, t: float, s: float) -> list[float]:
        return [t * (self.base[i] + s * self.aero[f][d][i]) for i in range(self.n)]

    def swarm_energy(self, f: int, d: int, t: float, s: float) -> float:
        return t * (self.base_sum + s * self.aero_sum[f][d])

    def min_reserve(self, f: int, d: int, t: float, s: float) -> float:
        return float(min(a - e for a, e in zip(self.available, self.drone_energies(f, d, t, s))))

    def reserves(self, f: int, d: int, t: float, s: float) -> list[list[float]]:
        """R[i][p]: drone i's reserve after the flight in position p."""
        return [[self.available[i] - t * (self.base[i] + s * self.aero[f][d][p]) for p in range(self.n)]
                for i in range(self.n)]

    def best_assignment(self, f: int, d: int, t: float, s: float) -> tuple[list[int], float]:
        """The bottleneck assignment of formation f: (sigma, min_i R[i][sigma[i]])."""
        r = self.reserves(f, d, t, s)
        return _enumerate(r) if self.n <= 6 else _matching(r)

    def select_formation_assigned(self, d: int, t: float, s: float) -> int:
        """Formation and assignment together: the first formation with the largest best reserve."""
        best, best_value = 0, self.best_assignment(0, d, t, s)[1]
        for f in range(1, self.n_formations):
            value = self.best_assignment(f, d, t, s)[1]
            if value > best_value:
                best, best_value = f, value
        return best

    def select_formation(self, objective: str, d: int, t: float, s: float) -> int:
        """SelectFormation(WindS, WindDir): the best formation; ties go to the first."""
        best = 0
        if objective == "energy":
            best_value = self.swarm_energy(0, d, t, s)
            for f in range(1, self.n_formations):
                value = self.swarm_energy(f, d, t, s)
                if value < best_value:
                    best, best_value = f, value
        else:
            best_value = self.min_reserve(0, d, t, s)
            for f in range(1, self.n_formations):
                value = self.min_reserve(f, d, t, s)
                if value > best_value:
                    best, best_value = f, value
        return best


def _enumerate(r: list[list[float]]) -> tuple[list[int], float]:
    """Every permutation, in lexicographic order; the first with the largest minimum."""
    best: list[int] = []
    best_value = -math.inf
    for sigma in itertools.permutations(range(len(r))):
        value = min(r[i][p] for i, p in enumerate(sigma))
        if not best or value > best_value:
            best, best_value = list(sigma), value
    return best, best_value


def _matchable(r: list[list[float]], v: float, fixed: list[int]) -> bool:
    """Whether drones len(fixed).. can take the positions not in ``fixed`` with every R >= v
    (Kuhn's augmenting paths)."""
    n = len(r)
    owner: list[int | None] = [None] * n
    for i, p in enumerate(fixed):
        owner[p] = i
    locked = set(fixed)

    def augment(i: int, seen: set[int]) -> bool:
        for p in range(n):
            if p in seen or p in locked or r[i][p] < v:
                continue
            seen.add(p)
            o = owner[p]
            if o is None or augment(o, seen):
                owner[p] = i
                return True
        return False

    return all(augment(i, set()) for i in range(len(fixed), n))


def _matching(r: list[list[float]]) -> tuple[list[int], float]:
    """The bottleneck assignment by thresholds: the largest v with a perfect matching in R >= v
    (binary search over the sorted distinct values), then drone by drone the lowest position that
    leaves a perfect matching for the rest."""
    n = len(r)
    values = sorted({x for row in r for x in row})
    lo, hi = 0, len(values)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _matchable(r, values[mid], []):
            lo = mid
        else:
            hi = mid
    v = values[lo]
    sigma: list[int] = []
    for i in range(n):
        sigma.append(next(p for p in range(n) if p not in sigma and r[i][p] >= v and _matchable(r, v, sigma + [p])))
    return sigma, v


def select(
    length_m: Any,
    wind_speed: Any,
    wind_dir: Any,
    *,
    mode: Mode = "adaptive",
    objective: Objective = "energy",
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    wind_scaling: Scaling = "paper",
    return_drone_energy: bool = False,
    parallel_threshold: int = 0,
    threads: int | None = None,
    assignment: Assignment = "fixed",
) -> SelectionResult:
    """Algorithm 1 (``mode="fixed"``) or Algorithm 2 (``mode="adaptive"``), literally.
    ``parallel_threshold`` and ``threads`` are accepted for signature compatibility and ignored.
    ``assignment="best"``: per service the bottleneck assignment of drones to positions; the formation
    as with ``"fixed"``, except for Adaptive with ``objective="reserve"``, where formation and
    assignment are chosen together."""
    check_choice("assignment", assignment, ASSIGNMENTS)
    best = assignment == "best"
    length_a, speed_a, codes_a, swarm, table = prepare(length_m, wind_speed, wind_dir, mode, objective, wind_scaling, swarm, table)
    check_values(length_a, speed_a, codes_a, len(table.directions))
    model = _Model(swarm, table, wind_scaling)
    all_sdaas = list(zip(length_a.tolist(), speed_a.tolist(), codes_a.tolist()))

    fixed: dict[str, Any] = {}
    selected_formation = -1
    if mode == "fixed":
        # Algorithm 1, lines 2-9: total wind speed and direction counts (services with safe wind).
        t_wind_s = 0.0
        t_length = 0.0
        count = 0
        dir_count = [0] * model.n_directions
        for length, w, d in all_sdaas:
            if w < UNSAFE_WIND_MPS:
                t_wind_s += w
                t_length += length
                count += 1
                dir_count[d] += 1
        if count > 0:
            avg_wind_s = t_wind_s / count
            avg_length = t_length / count
            max_wind_dir = 0  # first direction with the largest count
            for d in range(1, model.n_directions):
                if dir_count[d] > dir_count[max_wind_dir]:
                    max_wind_dir = d
            selected_formation = model.select_formation(objective, max_wind_dir, avg_length / model.v, model.s(avg_wind_s))
            fixed = {"fixed_formation": selected_formation, "fixed_wind_speed": avg_wind_s,
                     "fixed_wind_dir": max_wind_dir, "fixed_length_m": avg_length}
        else:
            fixed = {"fixed_formation": -1, "fixed_wind_speed": math.nan, "fixed_wind_dir": -1, "fixed_length_m": math.nan}

    sel, form, energy, reason, worst, reserve, drones = [], [], [], [], [], [], []
    sigmas: list[list[int]] = []
    for length, w, d in all_sdaas:
        if w >= UNSAFE_WIND_MPS:
            sel.append(False)
            form.append(-1)
            energy.append(math.nan)
            reason.append(Reason.UNSAFE_WIND.value)
            worst.append(math.nan)
            reserve.append(math.nan)
            if return_drone_energy:
                drones.append([math.nan] * model.n)
            sigmas.append([-1] * model.n)
            continue
        t = length / model.v
        s = model.s(w)
        if mode == "fixed":
            f = selected_formation
        elif best and objective == "reserve":
            f = model.select_formation_assigned(d, t, s)
        else:
            f = model.select_formation(objective, d, t, s)
        if best:
            sigma = model.best_assignment(f, d, t, s)[0]
            e_c = [t * (model.base[i] + s * model.aero[f][d][sigma[i]]) for i in range(model.n)]
            sigmas.append(sigma)
        else:
            e_c = model.drone_energies(f, d, t, s)
        ok = all(e <= a for e, a in zip(e_c, model.available))
        sel.append(ok)
        form.append(f)
        energy.append(model.swarm_energy(f, d, t, s))
        reason.append(Reason.OK.value if ok else Reason.BATTERY.value)
        worst.append(max(e / a for e, a in zip(e_c, model.available)))
        reserve.append(min(a - e for e, a in zip(e_c, model.available)))
        if return_drone_energy:
            drones.append(e_c)

    return SelectionResult(
        selected=np.array(sel, dtype=bool),
        formation=np.array(form, dtype=np.int8),
        energy_j=np.array(energy, dtype=np.float64),
        reason=np.array(reason, dtype=np.uint8),
        worst_fraction=np.array(worst, dtype=np.float64),
        min_reserve_j=np.array(reserve, dtype=np.float64),
        drone_energy_j=np.array(drones, dtype=np.float64).reshape(len(drones), model.n) if return_drone_energy else None,
        assignment_rule=assignment,
        assignment=np.array(sigmas, dtype=np.int8).reshape(len(sigmas), model.n) if best else None,
        mode=mode,
        objective=objective,
        wind_scaling=wind_scaling,
        formations=table.formations,
        directions=table.directions,
        **fixed,
    )
