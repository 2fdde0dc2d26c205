"""Fixed and Adaptive selection of SDaaS services (the paper's Algorithms 1 and 2), run by the
Rust core through the one :class:`~sdaas_fast.energy.EnergyModel`. See
:mod:`sdaas_fast.reference` for the literal pure-Python transcription."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, overload

import numpy as np

from .._types import OutputName
from .._input import as_codes, as_float64, check_choice, check_lengths, check_parallel_threshold, check_threads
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
from .result import OUTPUTS, PartialSelection, SelectionResult

__all__ = ["ASSIGNMENTS", "DEFAULT_PARALLEL_THRESHOLD", "DTYPES", "MODES", "OBJECTIVES", "Assignment", "Mode", "Objective",
           "check_outputs", "model_for", "prepare", "resolve", "select"]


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


DTYPES: dict[str, type] = {"selected": np.bool_, "formation": np.int8, "energy_j": np.float64, "reason": np.uint8,
                           "worst_fraction": np.float64, "min_reserve_j": np.float64}
"""The dtype of each per-service output."""


def check_outputs(outputs: Any) -> tuple[OutputName, ...]:
    """The output names asked for, in :data:`OUTPUTS` order (InputError(arg="outputs") otherwise)."""
    if isinstance(outputs, (str, bytes)) or not isinstance(outputs, Iterable):
        raise InputError(f"outputs: expected a sequence of output names from {OUTPUTS}, got {outputs!r}", arg="outputs")
    asked = list(outputs)
    for x in asked:
        if not isinstance(x, str) or x not in OUTPUTS:
            raise InputError(f"outputs: unknown output {x!r}; expected some of {OUTPUTS}", arg="outputs")
    return tuple(name for name in OUTPUTS if name in asked)


@overload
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
    out: SelectionResult | PartialSelection | None = None,
    outputs: None = None,
) -> SelectionResult: ...


@overload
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
    out: SelectionResult | PartialSelection | None = None,
    outputs: Iterable[OutputName],
) -> PartialSelection: ...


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
    out: SelectionResult | PartialSelection | None = None,
    outputs: Iterable[OutputName] | None = None,
) -> SelectionResult | PartialSelection:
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
        out: an earlier result (:class:`SelectionResult` or :class:`PartialSelection`) of the
            same number of services whose arrays are reused: the core writes into them (GIL
            released) instead of allocating new ones, and the result returned shares them. **The
            earlier result is overwritten** (its arrays now hold the new values; on an error,
            unspecified ones). It must hold every output asked for (and ``drone_energy_j`` with
            ``return_drone_energy``); mode and objective may differ. Its arrays must be writable,
            C-contiguous, of the output's dtype and length, and not share memory with the
            inputs, else InputError(arg="out").
        outputs: the names of the per-service outputs to compute (from :data:`OUTPUTS`:
            ``"selected"``, ``"formation"``, ``"energy_j"``, ``"reason"``, ``"worst_fraction"``,
            ``"min_reserve_j"``); the others are neither computed nor written, and the result is
            a :class:`PartialSelection`. Default: all, and a :class:`SelectionResult`. With
            ``assignment="best"`` the assignment rows are always written (into ``out.assignment``
            when ``out`` is given: it must then come from a ``"best"`` selection).

    Returns:
        A :class:`SelectionResult` (a :class:`PartialSelection` when ``outputs`` is given); the
        values are bit for bit the same with or without ``out`` and ``outputs``.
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
    check_parallel_threshold(parallel_threshold)
    check_choice("assignment", assignment, ASSIGNMENTS)
    check_threads(threads)
    if out is not None or outputs is not None:
        return _select_into(m, length, speed, codes, (mode, objective, assignment), bool(return_drone_energy),
                            int(parallel_threshold), threads, out, outputs)
    arrays = m.select(length, speed, codes, mode, objective, bool(return_drone_energy), int(parallel_threshold), threads,
                      assignment)
    return _result(m, mode, objective, assignment, dict(arrays))


def _result(m: EnergyModel, mode: Mode, objective: Objective, assignment: Assignment,
            out: dict[str, Any]) -> SelectionResult:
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


def _select_into(m: EnergyModel, length: np.ndarray, speed: np.ndarray, codes: np.ndarray,
                 rule: tuple[Mode, Objective, Assignment], drone_energy: bool, parallel_threshold: int,
                 threads: int | None, out: SelectionResult | PartialSelection | None,
                 outputs: Iterable[OutputName] | None) -> SelectionResult | PartialSelection:
    """``select`` with ``out`` or ``outputs``: the core writes into the buffers of ``out`` (or
    fresh uninitialised ones), only the outputs asked for; with ``assignment="best"`` the
    assignment rows too, always."""
    mode, objective, assignment = rule
    names = OUTPUTS if outputs is None else check_outputs(outputs)
    n = len(length)
    rows = (("drone_energy_j",) if drone_energy else ()) + (("assignment",) if assignment == "best" else ())
    bufs: dict[str, np.ndarray] = {}
    if out is not None:
        if not isinstance(out, (SelectionResult, PartialSelection)):
            raise TypeError(f"out: expected a SelectionResult or PartialSelection, got {type(out).__name__}")
        for name in names + rows:
            a = getattr(out, name)
            if a is None:
                raise InputError(f"out: has no {name} array to reuse (it was selected without that output)", arg="out")
            bufs[name] = a
    else:
        bufs = {name: np.empty(n, dtype=DTYPES[name]) for name in names}
        if drone_energy:
            bufs["drone_energy_j"] = np.empty((n, m.n_drones), dtype=np.float64)
        if assignment == "best":
            bufs["assignment"] = np.empty((n, m.n_drones), dtype=np.int8)
    fixed = m.select_into(length, speed, codes, mode, objective, bufs, parallel_threshold, threads, assignment)
    if outputs is None:
        return _result(m, mode, objective, assignment, {**bufs, **fixed})
    return PartialSelection(
        outputs=names, n_services=n, mode=mode, objective=objective, wind_scaling=m.wind_scaling,
        formations=m.table.formations, directions=m.table.directions,
        selected=bufs.get("selected"), formation=bufs.get("formation"), energy_j=bufs.get("energy_j"),
        reason=bufs.get("reason"), worst_fraction=bufs.get("worst_fraction"), min_reserve_j=bufs.get("min_reserve_j"),
        drone_energy_j=bufs.get("drone_energy_j"), fixed_formation=fixed.get("fixed_formation"),
        fixed_wind_speed=fixed.get("fixed_wind_speed"), fixed_wind_dir=fixed.get("fixed_wind_dir"),
        fixed_length_m=fixed.get("fixed_length_m"), assignment_rule=assignment, assignment=bufs.get("assignment"),
    )
