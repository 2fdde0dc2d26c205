"""Type stubs for the compiled module ``sdaas_fast._core`` (hand-written; checked by mypy.stubtest).

Every bad input raises ``sdaas_fast.errors.InputError`` (a ``ValueError``) with ``.arg`` and
``.index``; integer arguments of any size are accepted and checked (too large or negative is an
InputError naming the argument, never a bare OverflowError). Long calls (``Composer(...)``,
``route``, ``route_many``, ``station_graph_legs``, ``select`` on large inputs) stop within about
0.1 s of Ctrl-C and raise ``KeyboardInterrupt``, keeping nothing of their work.
"""

from collections.abc import Callable
from typing import Any, Final, final

import numpy as np
import numpy.typing as npt

from ._types import (
    AggregateArrays,
    Assignment,
    ComposerServices,
    FixedItems,
    Method,
    Mode,
    Objective,
    RouteArrays,
    RouteBatchArrays,
    RouteObjective,
    SelectionArrays,
    WindScaling,
)

__all__ = [
    "AGGREGATE_CHUNK",
    "BEAUFORT_LOWER_MPS",
    "DEFAULT_MAX_LABELS",
    "DEFAULT_PARALLEL_THRESHOLD",
    "DEFAULT_ROTATION_MAX_LABELS",
    "DEFAULT_STATION_GRAPH_MAX_ENTRIES",
    "EXACT_MAKESPAN_MAX_JOBS",
    "MAKESPAN_NODE_LIMIT",
    "MAX_DRONES",
    "MAX_POOLS",
    "MAX_THREADS",
    "ROTATION_ALL_MAX_DRONES",
    "UNSAFE_WIND_MPS",
    "ComposeOptions",
    "Composer",
    "EnergyModel",
    "FormationTable",
    "Swarm",
    "beaufort",
    "charge_schedule",
]

UNSAFE_WIND_MPS: Final[float]
BEAUFORT_LOWER_MPS: Final[list[float]]
DEFAULT_PARALLEL_THRESHOLD: Final[int]
AGGREGATE_CHUNK: Final[int]
"""Services per chunk of `select_aggregate`'s energy summation order (16384)."""
DEFAULT_MAX_LABELS: Final[int]
DEFAULT_ROTATION_MAX_LABELS: Final[int]
"""Label budget of the routing search over every assignment (``assignment="best"``)."""
ROTATION_ALL_MAX_DRONES: Final[int]
"""Largest swarm for which routing with rotation searches over every assignment (6)."""
DEFAULT_STATION_GRAPH_MAX_ENTRIES: Final[int]
MAX_THREADS: Final[int]
"""Largest ``threads`` accepted (256); more raises InputError(arg="threads")."""
MAX_POOLS: Final[int]
"""At most this many thread pools (one per distinct ``threads``) are kept, least recently used
dropped first."""
MAX_DRONES: Final[int]
"""Largest swarm a formation table may describe (64)."""
EXACT_MAKESPAN_MAX_JOBS: Final[int]
"""Up to this many non-empty charge jobs the makespan is always proven optimal."""
MAKESPAN_NODE_LIMIT: Final[int]
"""Node budget of the makespan branch and bound beyond EXACT_MAKESPAN_MAX_JOBS jobs."""

@final
class FormationTable:
    """A formation table: drag (N) per formation, wind direction and drone at a reference wind
    speed, and upwash/downwash power (W) per formation and drone; checked in Rust."""

    def __new__(
        cls,
        drag: npt.NDArray[np.float64],
        upwash: npt.NDArray[np.float64],
        n_formations: int,
        n_directions: int,
        n_drones: int,
        ref_wind_mps: float,
        ref_drone_speed_mps: float,
    ) -> FormationTable: ...
    @staticmethod
    def paper() -> FormationTable:
        """The paper's Tables 3/4 (Alkouz & Bouguettaya 2020), from the Rust constants."""
    @property
    def n_formations(self) -> int: ...
    @property
    def n_directions(self) -> int: ...
    @property
    def n_drones(self) -> int: ...
    @property
    def drag(self) -> npt.NDArray[np.float64]:
        """Drag (N), flat `[formation][direction][drone]`."""
    @property
    def upwash(self) -> npt.NDArray[np.float64]:
        """Upwash/downwash power (W), flat `[formation][drone]`."""
    @property
    def ref_wind_mps(self) -> float: ...
    @property
    def ref_drone_speed_mps(self) -> float: ...

@final
class Swarm:
    """The swarm: one drone type, per-drone payload, battery level and reserve; checked in Rust."""

    def __new__(
        cls,
        speed_mps: float,
        battery_mah: float,
        voltage_v: float,
        drone_mass_kg: float,
        base_power_w: float,
        payload_kg: npt.NDArray[np.float64],
        battery_level: npt.NDArray[np.float64],
        reserve: npt.NDArray[np.float64],
    ) -> Swarm: ...
    @staticmethod
    def phantom3(n_drones: int = 5) -> Swarm:
        """The paper's swarm of `n_drones` DJI Phantom 3 drones (full, no payload, no reserve)."""
    @property
    def n_drones(self) -> int: ...
    @property
    def speed_mps(self) -> float: ...
    @property
    def battery_mah(self) -> float: ...
    @property
    def voltage_v(self) -> float: ...
    @property
    def drone_mass_kg(self) -> float: ...
    @property
    def base_power_w(self) -> float: ...
    @property
    def payload_kg(self) -> npt.NDArray[np.float64]: ...
    @property
    def battery_level(self) -> npt.NDArray[np.float64]: ...
    @property
    def reserve(self) -> npt.NDArray[np.float64]: ...

@final
class EnergyModel:
    """The energy model for one formation table, swarm and wind scaling, checked once; used by
    `select` and by `Composer`."""

    def __new__(cls, table: FormationTable, swarm: Swarm, scaling: WindScaling) -> EnergyModel: ...
    @property
    def capacity_j(self) -> float:
        """Battery capacity of one drone (J)."""
    @property
    def available_j(self) -> npt.NDArray[np.float64]:
        """Energy each drone may spend before its reserve (J)."""
    @property
    def base_power_w(self) -> npt.NDArray[np.float64]:
        """Base flight power per drone, with its payload (W)."""
    @property
    def n_drones(self) -> int: ...
    @property
    def n_formations(self) -> int: ...
    @property
    def n_directions(self) -> int: ...
    def wind_factor(self, wind_mps: float) -> float:
        """The wind factor s(w) for a wind speed (m/s); NaN, infinite or negative raise InputError."""
    def select(
        self,
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        mode: Mode,
        objective: Objective,
        drone_energy: bool = False,
        parallel_threshold: int = ...,
        threads: int | None = None,
        assignment: Assignment = "fixed",
    ) -> SelectionArrays:
        """Runs Fixed or Adaptive selection, drones on positions by ``assignment``; returns a dict
        of numpy arrays (``assignment`` only with ``"best"``)."""
    def select_into(
        self,
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        mode: Mode,
        objective: Objective,
        out: dict[str, npt.NDArray[Any]],
        parallel_threshold: int = ...,
        threads: int | None = None,
        assignment: Assignment = "fixed",
    ) -> FixedItems:
        """Runs the selection into the numpy arrays of `out` (a dict of output name -> writable,
        C-contiguous array of the output's dtype, one entry per service; `drone_energy_j` and
        `assignment` services x drones): only those outputs are computed and written. Returns
        the `fixed_*` items (Fixed only)."""
    def select_aggregate(
        self,
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        mode: Mode,
        objective: Objective,
        parallel_threshold: int = ...,
        threads: int | None = None,
        extremes: bool = False,
    ) -> AggregateArrays:
        """Per-scenario counts by reason and formation, selected energy totals and Fixed's choice
        over `[S, n]` winds, with no per-service arrays; a dict of numpy arrays (with
        `extremes`, also the selected services' largest worst fraction and least reserve)."""

def beaufort(wind_mps: float) -> int:
    """Beaufort number (0..=6) of a wind speed (m/s); >= 10.8 m/s is 6. NaN, infinite or negative
    speeds raise InputError(arg="wind_mps")."""

@final
class ComposeOptions:
    """The options of composition: formation rule and search budgets, all checked here."""

    def __new__(
        cls,
        mode: Mode = "adaptive",
        formation_objective: Objective = "energy",
        fixed_formation: int | None = None,
        max_labels: int = ...,
        station_graph_max_entries: int = ...,
        assignment: Assignment = "fixed",
        rotation_max_labels: int = ...,
        rotation_s: float = ...,
    ) -> ComposeOptions: ...
    @property
    def mode(self) -> Mode: ...
    @property
    def formation_objective(self) -> Objective: ...
    @property
    def fixed_formation(self) -> int | None: ...
    @property
    def max_labels(self) -> int: ...
    @property
    def station_graph_max_entries(self) -> int: ...
    @property
    def assignment(self) -> Assignment: ...
    @property
    def rotation_max_labels(self) -> int: ...
    @property
    def rotation_s(self) -> float: ...

@final
class Composer:
    """A skyway, its wind, charging stations, an energy model and the options, prepared once for
    many route queries."""

    def __new__(
        cls,
        model: EnergyModel,
        n_nodes: int,
        u: npt.NDArray[np.int64],
        v: npt.NDArray[np.int64],
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        pads: npt.NDArray[np.int64],
        charge_power_w: npt.NDArray[np.float64],
        options: ComposeOptions,
        node_order: npt.NDArray[np.int64] | None = None,
    ) -> Composer:
        """``node_order``: the composer's own numbering of the nodes (a permutation of
        ``0..n_nodes``, ``node_order[k]`` the node numbered ``k``; None: as given). It changes no
        answer, only memory locality; queries take and return the caller's node indices."""
    @property
    def n_nodes(self) -> int: ...
    @property
    def n_drones(self) -> int: ...
    @property
    def fixed_formation(self) -> int:
        """The formation Fixed chose for the whole trip (-1: Adaptive, or no service with safe wind)."""
    def services(self) -> ComposerServices:
        """Per-service arrays: formation, energy_j, travel_s, safe, flyable, drone_energy_j."""
    def station_graph_legs(self) -> int:
        """Builds (on first use; later calls are free) the station graph of lower-bound legs that
        the exact search's bounds use, and returns its number of station-to-station legs."""
    def route(
        self,
        source: int,
        target: int,
        objective: RouteObjective = "time",
        method: Method = "exact",
        epsilon: float = 0.0,
        time_limit_s: float | None = None,
    ) -> RouteArrays:
        """One route (node indices); returns a dict (see `sdaas_fast.compose.Route`). `epsilon`
        (>= 0) and `time_limit_s` (> 0 or None): the per-request limits of the exact search."""
    def route_many(
        self,
        sources: npt.NDArray[np.int64],
        targets: npt.NDArray[np.int64],
        objective: RouteObjective = "time",
        method: Method = "exact",
        full: bool = True,
        threads: int | None = None,
        epsilon: float = 0.0,
        time_limit_s: float | None = None,
        progress: Callable[[int], object] | None = None,
    ) -> RouteBatchArrays:
        """Many routes in parallel (rayon, GIL released). ``progress``: called with the number of
        requests answered since its last call, about every 50 ms and once at the end."""

def charge_schedule(
    jobs: npt.NDArray[np.float64], pads: int
) -> tuple[float, npt.NDArray[np.int32], npt.NDArray[np.float64], bool]:
    """Node time (s) of charge jobs (s) on `pads` identical pads (any count >= 1): (makespan, pad
    per job or -1, start per job, exact). Always exact up to EXACT_MAKESPAN_MAX_JOBS non-empty
    jobs; beyond, exact unless the branch and bound ran out of MAKESPAN_NODE_LIMIT nodes."""
