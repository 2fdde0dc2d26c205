"""The energy model: a formation table, a swarm and a wind scaling, checked once and held as
ONE compiled handle that selection and routing share (:class:`EnergyModel`).

This module and :mod:`sdaas_fast.routing.planner` / :mod:`sdaas_fast.routing.schedule` are the
only places that call the compiled core ``sdaas_fast._core``.
"""

from __future__ import annotations

import functools
from typing import Any, Literal, final

import numpy as np

from .. import _core
from .._executor import content_token
from .._types import AggregateArrays, FixedItems, SelectionArrays
from .._input import check_choice
from ..errors import InputError
from ..wind.scaling import SCALINGS, Scaling
from .formation import FormationTable
from .swarm import Swarm

__all__ = ["AGGREGATE_CHUNK", "ASSIGNMENTS", "DEFAULT_PARALLEL_THRESHOLD", "MODES", "OBJECTIVES", "Assignment",
           "EnergyModel", "Mode", "Objective", "energy_model", "resolve"]

AGGREGATE_CHUNK: int = _core.AGGREGATE_CHUNK
"""Services per chunk of the aggregate's energy summation order (see
:mod:`sdaas_fast.selection.scenarios`)."""
DEFAULT_PARALLEL_THRESHOLD: int = _core.DEFAULT_PARALLEL_THRESHOLD
"""Selections of at least this many services run in parallel (rayon, GIL released)."""

Mode = Literal["adaptive", "fixed"]
"""Selection mode: Adaptive (the paper's Algorithm 2) or Fixed (Algorithm 1)."""
Objective = Literal["energy", "reserve"]
"""Formation objective: least swarm energy, or largest worst-drone reserve."""
Assignment = Literal["fixed", "best"]
"""Who flies where: ``"fixed"``, drone i flies position i (the paper); ``"best"``, per service the
assignment of drones to positions with the largest worst-drone reserve (docs/model.md)."""
MODES: tuple[Mode, ...] = ("adaptive", "fixed")
ASSIGNMENTS: tuple[Assignment, ...] = ("fixed", "best")
OBJECTIVES: tuple[Objective, ...] = ("energy", "reserve")


def core_table(table: FormationTable) -> _core.FormationTable:
    """The formation table as the compiled core's value (checked there)."""
    return _core.FormationTable(
        np.ascontiguousarray(table.drag_n, dtype=np.float64).ravel(),
        np.ascontiguousarray(table.upwash_w, dtype=np.float64).ravel(),
        len(table.formations), len(table.directions), table.n_drones,
        table.reference_wind_speed_mps, table.drone_speed_mps)


def core_swarm(swarm: Swarm) -> _core.Swarm:
    """The swarm as the compiled core's value (checked there)."""
    return _core.Swarm(
        swarm.speed_mps, swarm.battery_mah, swarm.voltage_v, swarm.drone_mass_kg, swarm.base_power_w,
        np.ascontiguousarray(swarm.payload_kg, dtype=np.float64),
        np.ascontiguousarray(swarm.battery_level, dtype=np.float64),
        np.ascontiguousarray(swarm.reserve, dtype=np.float64))


@functools.cache
def _default_swarm(n_drones: int) -> Swarm:
    return Swarm(n_drones=n_drones)


def resolve(swarm: Swarm | None, table: FormationTable | None) -> tuple[Swarm, FormationTable]:
    """Defaults (the paper's swarm and table) and the swarm-size check."""
    table = FormationTable.paper() if table is None else table
    if not isinstance(table, FormationTable):
        raise TypeError(f"table: expected a FormationTable, got {type(table).__name__}")
    swarm = _default_swarm(table.n_drones) if swarm is None else swarm
    if not isinstance(swarm, Swarm):
        raise TypeError(f"swarm: expected a Swarm, got {type(swarm).__name__}")
    if swarm.n_drones != table.n_drones:
        raise InputError(f"swarm: has {swarm.n_drones} drones but the formation table describes {table.n_drones}",
                         arg="swarm")
    return swarm, table


@final
class EnergyModel:
    """A formation table, a swarm and a wind scaling, checked once (immutable).

    Args:
        table: the formation table (default: :meth:`FormationTable.paper`).
        swarm: the swarm (default: the paper's five DJI Phantom 3).
        wind_scaling: ``"paper"`` (doubling per Beaufort number) or ``"quadratic"``.

    Pass it as ``model=`` to :func:`sdaas_fast.select` and :class:`sdaas_fast.routing.Planner`
    so both use the one compiled model.
    """

    __slots__ = ("_handle", "_swarm", "_table", "_wind_scaling")

    _table: FormationTable
    _swarm: Swarm
    _wind_scaling: Scaling
    _handle: _core.EnergyModel

    def __init__(self, table: FormationTable | None = None, swarm: Swarm | None = None,
                 wind_scaling: Scaling = "paper") -> None:
        check_choice("wind_scaling", wind_scaling, SCALINGS)
        swarm, table = resolve(swarm, table)
        handle = _core.EnergyModel(core_table(table), core_swarm(swarm), wind_scaling)
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_swarm", swarm)
        object.__setattr__(self, "_wind_scaling", wind_scaling)
        object.__setattr__(self, "_handle", handle)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"EnergyModel is immutable: cannot set {name!r}; build a new one", name=name, obj=self)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its table, swarm and scaling; the compiled handle is built again on the
        other side (it cannot be pickled)."""
        return (EnergyModel, (self._table, self._swarm, self._wind_scaling))

    def token(self) -> str:
        """A content token (hex digest) of the table, swarm and scaling."""
        return content_token("EnergyModel", self._table.token(), self._swarm.token(), self._wind_scaling)

    def __repr__(self) -> str:
        return (f"EnergyModel(table={self._table.source or 'user table'!r}, swarm={self._swarm!r}, "
                f"wind_scaling={self._wind_scaling!r})")

    @property
    def table(self) -> FormationTable:
        """The formation table."""
        return self._table

    @property
    def swarm(self) -> Swarm:
        """The swarm."""
        return self._swarm

    @property
    def wind_scaling(self) -> Scaling:
        """The wind scaling rule, ``"paper"`` or ``"quadratic"``."""
        return self._wind_scaling

    @property
    def n_drones(self) -> int:
        return self._table.n_drones

    @property
    def n_formations(self) -> int:
        return len(self._table.formations)

    @property
    def n_directions(self) -> int:
        return len(self._table.directions)

    @property
    def capacity_j(self) -> float:
        """Battery capacity of one drone (J)."""
        return float(self._handle.capacity_j)

    @property
    def available_j(self) -> np.ndarray:
        """Energy each drone may spend before its reserve (J)."""
        return self._handle.available_j

    @property
    def base_power_w(self) -> np.ndarray:
        """Base flight power per drone, with its payload (W)."""
        return self._handle.base_power_w

    def wind_factor(self, wind_mps: float) -> float:
        """The wind factor ``s(w)`` for a wind speed (m/s)."""
        return float(self._handle.wind_factor(wind_mps))

    def select(self, length_m: np.ndarray, wind_speed: np.ndarray, wind_dir: np.ndarray, mode: Mode,
               objective: Objective, drone_energy: bool = False,
               parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD, threads: int | None = None,
               assignment: Assignment = "fixed") -> SelectionArrays:
        """The core's selection on C-contiguous float64 lengths (m) and wind speeds (m/s) and int64
        direction codes; a dict of numpy arrays (use :func:`sdaas_fast.select` for a result)."""
        return self._handle.select(length_m, wind_speed, wind_dir, mode, objective, drone_energy,
                                   parallel_threshold, threads, assignment)

    def select_into(self, length_m: np.ndarray, wind_speed: np.ndarray, wind_dir: np.ndarray, mode: Mode,
                    objective: Objective, out: dict[str, np.ndarray],
                    parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD, threads: int | None = None,
                    assignment: Assignment = "fixed") -> FixedItems:
        """The core's selection into the arrays of ``out`` (output name -> writable C-contiguous
        array; ``drone_energy_j`` and ``assignment`` services x drones); only those outputs are
        computed. Returns Fixed's choice (``fixed_*`` items)."""
        return self._handle.select_into(length_m, wind_speed, wind_dir, mode, objective, out,
                                        parallel_threshold, threads, assignment)

    def select_aggregate(self, length_m: np.ndarray, wind_speed: np.ndarray, wind_dir: np.ndarray, mode: Mode,
                         objective: Objective, parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD,
                         threads: int | None = None, extremes: bool = False) -> AggregateArrays:
        """The core's per-scenario aggregate over ``[S, n]`` wind speeds and direction codes."""
        return self._handle.select_aggregate(length_m, wind_speed, wind_dir, mode, objective,
                                             parallel_threshold, threads, extremes)

    @property
    def handle(self) -> _core.EnergyModel:
        """The compiled model (``sdaas_fast._core.EnergyModel``) that selection and routing share."""
        return self._handle


def energy_model(swarm: Swarm | None = None, table: FormationTable | None = None, *,
                 wind_scaling: Scaling = "paper") -> EnergyModel:
    """The energy model for a swarm and table (checked once; reusable): ``EnergyModel(table, swarm,
    wind_scaling)``."""
    return EnergyModel(table, swarm, wind_scaling)


@functools.lru_cache(maxsize=32)
def cached_model(swarm: Swarm, table: FormationTable, wind_scaling: Scaling) -> EnergyModel:
    """A shared :class:`EnergyModel`. Swarm and FormationTable are frozen with read-only arrays and
    hash by identity, so a cached model never goes stale; the cache holds at most 32."""
    return EnergyModel(table, swarm, wind_scaling)
