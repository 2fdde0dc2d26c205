"""Fixed and Adaptive selection of SDaaS services (the paper's Algorithms 1 and 2), run by the
Rust core through the one :class:`~sdaas_fast.energy.EnergyModel`. See
:mod:`sdaas_fast.reference` for the literal pure-Python transcription."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._input import as_codes, as_float64, check_choice, check_lengths
from ..energy.formation import FormationTable
from ..energy.model import (
    ASSIGNMENTS,
    DEFAULT_PARALLEL_THRESHOLD,
    MODES,
    OBJECTIVES,
    Assignment,
    EnergyModel,
    Mode,
    Objective,
    cached_model,
    resolve,
)
from ..energy.swarm import Swarm
from ..errors import InputError
from ..skyway import Skyway
from ..wind.scaling import SCALINGS, Scaling
from .result import SelectionResult

__all__ = ["ASSIGNMENTS", "DEFAULT_PARALLEL_THRESHOLD", "MODES", "OBJECTIVES", "Assignment", "Mode", "Objective",
           "model_for", "prepare", "resolve", "select"]


def prepare(length_m: Any, wind_speed: Any, wind_dir: Any, mode: Any, objective: Any, wind_scaling: Any,
            swarm: Swarm | None, table: FormationTable | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, Swarm, FormationTable]:
    """Checks options and converts the three service arrays (shared by all implementations)."""
    check_choice("mode", mode, MODES)
    check_choice("objective", objective, OBJECTIVES)
    check_choice("wind_scaling", wind_scaling, SCALINGS)
    swarm, table = resolve(swarm, table)
    length = as_float64("length_m", length_m)
    speed = as_float64("wind_speed", wind_speed)
    codes = as_codes("wind_dir", wind_dir, table.directions)
    check_lengths(length, speed, codes)
    return length, speed, codes, swarm, table


def model_for(model: EnergyModel | None, swarm: Swarm | None, table: FormationTable | None,
              wind_scaling: Any = "paper") -> EnergyModel:
    """``model`` as given (swarm and table must then be None), or the shared model of a swarm,
    table and wind scaling."""
    if model is not None:
        if not isinstance(model, EnergyModel):
            raise TypeError(f"model: expected an EnergyModel, got {type(model).__name__}")
        if swarm is not None or table is not None or wind_scaling not in ("paper", model.wind_scaling):
            raise InputError("model: give either model= or swarm=/table=/wind_scaling=, not both", arg="model")
        return model
    check_choice("wind_scaling", wind_scaling, SCALINGS)
    swarm, table = resolve(swarm, table)
    return cached_model(swarm, table, wind_scaling)


def select(
    length_m: Any,
    wind_speed: Any = None,
    wind_dir: Any = None,
    *,
    mode: Mode = "adaptive",
    objective: Objective = "energy",
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    wind_scaling: Scaling = "paper",
    model: EnergyModel | None = None,
    return_drone_energy: bool = False,
    parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD,
    threads: int | None = None,
    assignment: Assignment = "fixed",
) -> SelectionResult:
    """Selects the directed services the swarm can fly, and the formation for each.

    Args:
        length_m: service (segment) lengths (m), 1-D; or a :class:`~sdaas_fast.Skyway`, whose
            services and wind are then used (``select(sky, mode=...)``; the wind speed passed is
            :attr:`ServiceWind.select_speed_mps`, the tail-wind rule applied).
        wind_speed: wind speed per service (m/s), 1-D; >= 13.8 m/s is unsafe, never selected.
        wind_dir: relative wind direction per service: integer codes into ``table.directions``
            (or the names themselves).
        mode: ``"adaptive"`` (Algorithm 2: best formation per service) or ``"fixed"``
            (Algorithm 1: one formation from the averaged wind).
        objective: ``"energy"`` (least swarm energy, the paper's) or ``"reserve"`` (largest
            worst-drone reserve).
        swarm: the swarm (default: the paper's five DJI Phantom 3).
        table: the formation table (default: :meth:`FormationTable.paper`).
        wind_scaling: ``"paper"`` (doubling per Beaufort number) or ``"quadratic"``.
        model: an :class:`~sdaas_fast.energy.EnergyModel` instead of swarm, table and wind_scaling.
        return_drone_energy: also return the (services, drones) per-drone energies (J).
        parallel_threshold: run in parallel (rayon, GIL released) from this many services on.
        threads: number of threads (default: all cores). Results do not depend on it.
        assignment: who flies where. ``"fixed"`` (the paper): drone i flies position i of the
            formation. ``"best"``: per service, the assignment of drones to positions with the
            largest worst-drone reserve (ties: the lexicographically smallest); it keeps every
            service ``"fixed"`` keeps, never with a lower reserve, and the positions flown are in
            :attr:`SelectionResult.assignment`. See docs/model.md, "Who flies where".

    Returns:
        A :class:`SelectionResult`.
    """
    if isinstance(length_m, Skyway):
        if wind_speed is not None or wind_dir is not None:
            raise TypeError("select(skyway, ...): the wind comes from skyway.wind; use "
                            "select(skyway.with_wind(w), ...) for another wind")
        sky = length_m
        w = sky.wind
        if w is None:
            raise InputError("wind: this skyway has no wind; give it one first, e.g. sky = sky.paper_wind(seed=0), "
                             "sky.field_wind(speed_mps=8, from_bearing_deg=270, seed=0) or sky.measured_wind(...)",
                             arg="wind")
        m = model_for(model, swarm, table, wind_scaling)
        length_m, wind_speed, wind_dir = sky.length_m, w.select_speed_mps, w.codes_for(m.table)
        model, swarm, table, wind_scaling = m, None, None, m.wind_scaling
    if wind_speed is None or wind_dir is None:
        raise TypeError("select: wind_speed and wind_dir are required when length_m is an array of lengths")
    if model is None:
        length, speed, codes, swarm, table = prepare(length_m, wind_speed, wind_dir, mode, objective, wind_scaling, swarm, table)
        m = cached_model(swarm, table, wind_scaling)
    else:
        m = model_for(model, swarm, table, wind_scaling)
        length, speed, codes, _, _ = prepare(length_m, wind_speed, wind_dir, mode, objective, m.wind_scaling, m.swarm, m.table)
    if isinstance(parallel_threshold, bool) or not isinstance(parallel_threshold, (int, np.integer)) or parallel_threshold < 0:
        raise InputError(f"parallel_threshold: expected an integer >= 0, got {parallel_threshold!r}", arg="parallel_threshold")
    check_choice("assignment", assignment, ASSIGNMENTS)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise InputError(f"threads: expected an integer >= 1 or None, got {threads!r}", arg="threads")
    out = m.select(length, speed, codes, mode, objective, bool(return_drone_energy), int(parallel_threshold), threads,
                   assignment)
    return SelectionResult(
        selected=out["selected"],
        formation=out["formation"],
        energy_j=out["energy_j"],
        reason=out["reason"],
        worst_fraction=out["worst_fraction"],
        min_reserve_j=out["min_reserve_j"],
        drone_energy_j=out.get("drone_energy_j"),
        assignment_rule=assignment,
        assignment=out.get("assignment"),
        mode=mode,
        objective=objective,
        wind_scaling=m.wind_scaling,
        formations=m.table.formations,
        directions=m.table.directions,
        fixed_formation=out.get("fixed_formation"),
        fixed_wind_speed=out.get("fixed_wind_speed"),
        fixed_wind_dir=out.get("fixed_wind_dir"),
        fixed_length_m=out.get("fixed_length_m"),
    )
