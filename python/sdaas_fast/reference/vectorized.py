"""A numpy-vectorized selection: the baseline the benchmarks run beside the Rust core.

Same model, same arithmetic order, same signature and result as :func:`sdaas_fast.select`.
Works on chunks of services to bound the temporary (services x formations x drones) arrays.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._input import check_values
from ..energy.formation import FormationTable
from ..energy.model import Mode, Objective
from ..selection.result import Reason, SelectionResult
from ..selection.selector import prepare
from ..energy.swarm import Swarm
from ..wind.scaling import BEAUFORT_LOWER_MPS, Scaling, UNSAFE_WIND_MPS, beaufort

__all__ = ["select"]

CHUNK = 262_144


def _wind_factor(w: np.ndarray, scaling: str, ref_wind: float) -> np.ndarray:
    if scaling == "paper":
        b = np.searchsorted(np.asarray(BEAUFORT_LOWER_MPS), w, side="right")
        out: np.ndarray = np.ldexp(1.0, (b - beaufort(ref_wind)).astype(np.int32))
        return out
    r: np.ndarray = w / ref_wind
    sq: np.ndarray = r * r
    return sq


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
) -> SelectionResult:
    """Fixed or Adaptive selection with numpy array operations (no Python loop per service)."""
    length, speed, codes, swarm, table = prepare(length_m, wind_speed, wind_dir, mode, objective, wind_scaling, swarm, table)
    check_values(length, speed, codes, len(table.directions))
    n, nd = len(length), table.n_drones
    aero = table.drag_n * table.drone_speed_mps + table.upwash_w[:, None, :]  # (F, D, nd)
    aero_sum = np.zeros(aero.shape[:2])
    for i in range(nd):  # left to right, as the core
        aero_sum = aero_sum + aero[:, :, i]
    m = swarm.drone_mass_kg
    # Python's float power per drone (C pow, as the core's powf): numpy's array `**` may differ
    # from it in the last place
    base = np.array([swarm.base_power_w * ((m + p) / m) ** 1.5 for p in np.asarray(swarm.payload_kg, dtype=float).tolist()])
    base_sum = 0.0
    for x in base.tolist():
        base_sum += x
    available = (np.asarray(swarm.battery_level) - np.asarray(swarm.reserve)) * (swarm.battery_mah * 3.6 * swarm.voltage_v)
    safe = speed < UNSAFE_WIND_MPS

    def best(t: np.ndarray, s: np.ndarray, d: np.ndarray) -> np.ndarray:
        if objective == "energy":
            e = t[:, None] * (base_sum + s[:, None] * aero_sum[:, d].T)  # (k, F)
            best_e: np.ndarray = np.argmin(e, axis=1)
            return best_e
        per = t[:, None, None] * (base[None, None, :] + s[:, None, None] * aero[:, d, :].transpose(1, 0, 2))  # (k, F, nd)
        r = (available[None, None, :] - per).min(axis=2)
        best_r: np.ndarray = np.argmax(r, axis=1)
        return best_r

    fixed: dict[str, Any] = {}
    fixed_f = -1
    if mode == "fixed":
        count = int(np.count_nonzero(safe))
        if count:
            # The core sums left to right; np.sum is pairwise, so use a sequential cumulative sum.
            avg_w = float(np.cumsum(speed[safe])[-1]) / count
            avg_l = float(np.cumsum(length[safe])[-1]) / count
            modal = int(np.argmax(np.bincount(codes[safe], minlength=len(table.directions))))
            s0 = _wind_factor(np.array([avg_w]), wind_scaling, table.reference_wind_speed_mps)
            fixed_f = int(best(np.array([avg_l / swarm.speed_mps]), s0, np.array([modal]))[0])
            fixed = {"fixed_formation": fixed_f, "fixed_wind_speed": avg_w, "fixed_wind_dir": modal, "fixed_length_m": avg_l}
        else:
            fixed = {"fixed_formation": -1, "fixed_wind_speed": math.nan, "fixed_wind_dir": -1, "fixed_length_m": math.nan}

    selected = np.zeros(n, dtype=bool)
    formation = np.full(n, -1, dtype=np.int8)
    energy = np.full(n, np.nan)
    reason = np.full(n, Reason.UNSAFE_WIND.value, dtype=np.uint8)
    worst = np.full(n, np.nan)
    reserve = np.full(n, np.nan)
    drones = np.full((n, nd), np.nan) if return_drone_energy else None
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        idx = lo + np.flatnonzero(safe[lo:hi])
        if idx.size == 0:
            continue
        t = length[idx] / swarm.speed_mps
        s = _wind_factor(speed[idx], wind_scaling, table.reference_wind_speed_mps)
        d = codes[idx]
        f = np.full(idx.size, fixed_f) if mode == "fixed" else best(t, s, d)
        per = t[:, None] * (base[None, :] + s[:, None] * aero[f, d, :])  # (k, nd)
        ok = np.all(per <= available[None, :], axis=1)
        selected[idx] = ok
        formation[idx] = f
        energy[idx] = t * (base_sum + s * aero_sum[f, d])
        reason[idx] = np.where(ok, Reason.OK.value, Reason.BATTERY.value)
        worst[idx] = (per / available[None, :]).max(axis=1)
        reserve[idx] = (available[None, :] - per).min(axis=1)
        if drones is not None:
            drones[idx] = per
    return SelectionResult(
        selected=selected, formation=formation, energy_j=energy, reason=reason, worst_fraction=worst,
        min_reserve_j=reserve, drone_energy_j=drones, mode=mode, objective=objective, wind_scaling=wind_scaling,
        formations=table.formations, directions=table.directions, **fixed,
    )
