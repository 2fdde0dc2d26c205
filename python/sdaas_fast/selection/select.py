"""Fixed and Adaptive selection of SDaaS services (the paper's Algorithms 1 and 2), run by the
Rust core. See :mod:`sdaas_fast.reference` for the literal pure-Python transcription."""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from . import _core
from ._input import as_codes, as_float64, check_lengths
from .formation import FormationTable
from .swarm import Swarm
from .wind import SCALINGS

__all__ = ["Reason", "SelectionResult", "select", "energy_model", "DEFAULT_PARALLEL_THRESHOLD"]

DEFAULT_PARALLEL_THRESHOLD: int = _core.DEFAULT_PARALLEL_THRESHOLD
MODES = ("adaptive", "fixed")
OBJECTIVES = ("energy", "reserve")

Mode = Literal["adaptive", "fixed"]
Objective = Literal["energy", "reserve"]


class Reason(enum.IntEnum):
    """Why a service was or was not selected (``SelectionResult.reason`` holds these codes)."""

    OK = 0
    BATTERY = 1
    UNSAFE_WIND = 2

    @property
    def label(self) -> str:
        return ("ok", "battery", "unsafe wind")[self.value]


REASON_LABELS = tuple(r.label for r in Reason)


@dataclass(frozen=True, eq=False)
class SelectionResult:
    """Per-service results, as numpy arrays of one entry per input service.

    Attributes:
        selected: bool, the service is kept (every drone can fly it, wind is safe).
        formation: int8 code into ``formations``; -1 where the wind is unsafe.
        energy_j: swarm energy in the chosen formation (J); NaN where the wind is unsafe.
        reason: uint8 :class:`Reason` code: 0 ok, 1 battery, 2 unsafe wind.
        worst_fraction: the worst drone's energy as a fraction of what it may spend,
            ``max_i E_i / ((b_i - r_i) C)``; the service is feasible iff <= 1. With full
            batteries and no reserve this is the fraction of battery used. NaN if unsafe.
        min_reserve_j: the worst drone's energy left above its reserve after the flight (J).
        drone_energy_j: (services, drones) per-drone energy (J), when asked for.
        fixed_formation, fixed_wind_speed, fixed_wind_dir, fixed_length_m: for Fixed, the formation
            chosen and the averaged wind (mean speed m/s, modal direction code) and mean length
            (m) it was chosen from, over the services with safe wind; None for Adaptive.
    """

    selected: np.ndarray
    formation: np.ndarray
    energy_j: np.ndarray
    reason: np.ndarray
    worst_fraction: np.ndarray
    min_reserve_j: np.ndarray
    mode: str
    objective: str
    wind_scaling: str
    formations: tuple[str, ...]
    directions: tuple[str, ...]
    drone_energy_j: np.ndarray | None = None
    fixed_formation: int | None = None
    fixed_wind_speed: float | None = None
    fixed_wind_dir: int | None = None
    fixed_length_m: float | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.selected.shape[0])

    @property
    def n_selected(self) -> int:
        """Number of selected services."""
        return int(np.count_nonzero(self.selected))

    @property
    def formation_names(self) -> np.ndarray:
        """Formation name per service ('' where the wind is unsafe)."""
        names = np.array([*self.formations, ""], dtype=object)
        return names[np.where(self.formation >= 0, self.formation, len(self.formations))]

    @property
    def reason_labels(self) -> np.ndarray:
        """Reason per service as text: 'ok', 'battery' or 'unsafe wind'."""
        out: np.ndarray = np.array(REASON_LABELS, dtype=object)[self.reason]
        return out

    @property
    def fixed_formation_name(self) -> str | None:
        """Name of the formation Fixed chose, or None."""
        f = self.fixed_formation
        return None if f is None or f < 0 else self.formations[f]

    def counts(self) -> dict[str, int]:
        """How many services were kept and why the others were left out."""
        c = np.bincount(self.reason, minlength=3)
        return {"selected": self.n_selected, "battery": int(c[1]), "unsafe wind": int(c[2]), "total": len(self)}

    def total_energy_j(self) -> float:
        """Sum of swarm energy over the selected services (J)."""
        return float(self.energy_j[self.selected].sum())

    def __repr__(self) -> str:
        extra = ""
        if self.mode == "fixed":
            extra = f", fixed_formation={self.fixed_formation_name!r}"
        return f"SelectionResult(mode={self.mode!r}, objective={self.objective!r}, {self.counts()}{extra})"


def _check_choice(arg: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ValueError(f"{arg}: expected one of {choices}, got {value!r}")
    return str(value)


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
        raise ValueError(f"swarm: has {swarm.n_drones} drones but the formation table describes {table.n_drones}")
    return swarm, table


def prepare(length_m: Any, wind_speed: Any, wind_dir: Any, mode: Any, objective: Any, wind_scaling: Any,
            swarm: Swarm | None, table: FormationTable | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, Swarm, FormationTable]:
    """Checks options and converts the three service arrays (shared by all implementations)."""
    _check_choice("mode", mode, MODES)
    _check_choice("objective", objective, OBJECTIVES)
    _check_choice("wind_scaling", wind_scaling, SCALINGS)
    swarm, table = resolve(swarm, table)
    length = as_float64("length_m", length_m)
    speed = as_float64("wind_speed", wind_speed)
    codes = as_codes("wind_dir", wind_dir, table.directions)
    check_lengths(length, speed, codes)
    return length, speed, codes, swarm, table


def energy_model(swarm: Swarm | None = None, table: FormationTable | None = None, *, wind_scaling: str = "paper") -> _core.EnergyModel:
    """The compiled energy model for a swarm and table (checked once; reusable)."""
    _check_choice("wind_scaling", wind_scaling, SCALINGS)
    swarm, table = resolve(swarm, table)
    return _core.EnergyModel(
        np.ascontiguousarray(table.drag_n, dtype=np.float64).ravel(),
        np.ascontiguousarray(table.upwash_w, dtype=np.float64).ravel(),
        len(table.formations),
        len(table.directions),
        table.n_drones,
        table.reference_wind_speed_mps,
        table.drone_speed_mps,
        swarm.speed_mps,
        swarm.battery_mah,
        swarm.voltage_v,
        swarm.drone_mass_kg,
        swarm.base_power_w,
        np.ascontiguousarray(swarm.payload_kg, dtype=np.float64),
        np.ascontiguousarray(swarm.battery_level, dtype=np.float64),
        np.ascontiguousarray(swarm.reserve, dtype=np.float64),
        wind_scaling,
    )


@functools.lru_cache(maxsize=32)
def _model(swarm: Swarm, table: FormationTable, wind_scaling: str) -> _core.EnergyModel:
    # Swarm and FormationTable are frozen with read-only arrays and hash by identity, so a
    # cached model can never go stale; the cache holds at most 32 of them.
    return energy_model(swarm, table, wind_scaling=wind_scaling)


def select(
    length_m: Any,
    wind_speed: Any = None,
    wind_dir: Any = None,
    *,
    mode: Mode = "adaptive",
    objective: Objective = "energy",
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    wind_scaling: str = "paper",
    return_drone_energy: bool = False,
    parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD,
    threads: int | None = None,
) -> SelectionResult:
    """Selects the directed services the swarm can fly, and the formation for each.

    Args:
        length_m: service (segment) lengths (m), 1-D; or a :class:`~sdaas_fast.Skyway`, whose
            services and wind are then used (``select(skyway, mode=...)``).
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
        return_drone_energy: also return the (services, drones) per-drone energies (J).
        parallel_threshold: run in parallel (rayon, GIL released) from this many services on.
        threads: number of threads (default: all cores). Results do not depend on it.

    Returns:
        A :class:`SelectionResult`.
    """
    from .skyway import Skyway  # skyway imports this module, so not at the top

    if isinstance(length_m, Skyway):
        if wind_speed is not None or wind_dir is not None:
            raise TypeError("select(skyway, ...): the wind comes from skyway.wind; use skyway.select(wind=...) to override it")
        return length_m.select(mode=mode, objective=objective, swarm=swarm, table=table, wind_scaling=wind_scaling,
                               return_drone_energy=return_drone_energy, parallel_threshold=parallel_threshold, threads=threads)
    if wind_speed is None or wind_dir is None:
        raise TypeError("select: wind_speed and wind_dir are required when length_m is an array of lengths")
    length, speed, codes, swarm, table = prepare(length_m, wind_speed, wind_dir, mode, objective, wind_scaling, swarm, table)
    if isinstance(parallel_threshold, bool) or not isinstance(parallel_threshold, (int, np.integer)) or parallel_threshold < 0:
        raise ValueError(f"parallel_threshold: expected an integer >= 0, got {parallel_threshold!r}")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ValueError(f"threads: expected an integer >= 1 or None, got {threads!r}")
    model = _model(swarm, table, wind_scaling)
    out = model.select(length, speed, codes, mode, objective, bool(return_drone_energy), int(parallel_threshold), threads)
    return SelectionResult(
        selected=out["selected"],
        formation=out["formation"],
        energy_j=out["energy_j"],
        reason=out["reason"],
        worst_fraction=out["worst_fraction"],
        min_reserve_j=out["min_reserve_j"],
        drone_energy_j=out.get("drone_energy_j"),
        mode=mode,
        objective=objective,
        wind_scaling=wind_scaling,
        formations=table.formations,
        directions=table.directions,
        fixed_formation=out.get("fixed_formation"),
        fixed_wind_speed=out.get("fixed_wind_speed"),
        fixed_wind_dir=out.get("fixed_wind_dir"),
        fixed_length_m=out.get("fixed_length_m"),
    )
