"""Type stubs for the compiled module ``sdaas_fast._core`` (hand-written; checked by mypy.stubtest)."""

from typing import Any, Final, final

import numpy as np
import numpy.typing as npt

__all__ = ["beaufort", "charge_schedule", "Composer", "EnergyModel", "InputError", "UNSAFE_WIND_MPS", "BEAUFORT_LOWER_MPS", "DEFAULT_PARALLEL_THRESHOLD"]

UNSAFE_WIND_MPS: Final[float]
BEAUFORT_LOWER_MPS: Final[list[float]]
DEFAULT_PARALLEL_THRESHOLD: Final[int]

class InputError(ValueError):
    """Bad input: the message names the argument and the first offending index."""

@final
class EnergyModel:
    """The energy model for one formation table, swarm and wind scaling, checked once."""

    def __new__(
        cls,
        drag: npt.NDArray[np.float64],
        upwash: npt.NDArray[np.float64],
        n_formations: int,
        n_directions: int,
        n_drones: int,
        ref_wind_mps: float,
        ref_drone_speed_mps: float,
        speed_mps: float,
        battery_mah: float,
        voltage_v: float,
        drone_mass_kg: float,
        base_power_w: float,
        payload_kg: npt.NDArray[np.float64],
        battery_level: npt.NDArray[np.float64],
        reserve: npt.NDArray[np.float64],
        scaling: str,
    ) -> EnergyModel: ...
    @property
    def capacity_j(self) -> float:
        """Battery capacity of one drone (J)."""
    @property
    def available_j(self) -> npt.NDArray[np.float64]:
        """Energy each drone may spend before its reserve (J)."""
    @property
    def base_power_w(self) -> npt.NDArray[np.float64]:
        """Base flight power per drone, with its payload (W)."""
    def wind_factor(self, wind_mps: float) -> float:
        """The wind factor s(w) for a wind speed (m/s)."""
    def select(
        self,
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        mode: str,
        objective: str,
        drone_energy: bool = False,
        parallel_threshold: int = ...,
        threads: int | None = None,
    ) -> dict[str, Any]:
        """Runs Fixed or Adaptive selection; returns a dict of numpy arrays."""

def beaufort(wind_mps: float) -> int:
    """Beaufort number (0..=6) of a wind speed (m/s); >= 10.8 m/s is 6."""

@final
class Composer:
    """A skyway, its wind, charging stations, a swarm and a formation rule, prepared once for many
    route queries."""

    def __new__(
        cls,
        drag: npt.NDArray[np.float64],
        upwash: npt.NDArray[np.float64],
        n_formations: int,
        n_directions: int,
        n_drones: int,
        ref_wind_mps: float,
        ref_drone_speed_mps: float,
        speed_mps: float,
        battery_mah: float,
        voltage_v: float,
        drone_mass_kg: float,
        base_power_w: float,
        payload_kg: npt.NDArray[np.float64],
        battery_level: npt.NDArray[np.float64],
        reserve: npt.NDArray[np.float64],
        scaling: str,
        n_nodes: int,
        u: npt.NDArray[np.int64],
        v: npt.NDArray[np.int64],
        length_m: npt.NDArray[np.float64],
        wind_speed: npt.NDArray[np.float64],
        wind_dir: npt.NDArray[np.int64],
        pads: npt.NDArray[np.int64],
        charge_power_w: npt.NDArray[np.float64],
        mode: str,
        formation_objective: str,
        fixed_formation: int | None = None,
        max_labels: int = ...,
        station_graph_max_entries: int = ...,
    ) -> Composer: ...
    @property
    def n_nodes(self) -> int: ...
    @property
    def n_drones(self) -> int: ...
    @property
    def fixed_formation(self) -> int:
        """The formation Fixed chose for the whole trip (-1: Adaptive, or no service with safe wind)."""
    def services(self) -> dict[str, Any]:
        """Per-service arrays: formation, energy_j, travel_s, safe, flyable, drone_energy_j."""
    def station_graph_legs(self) -> int:
        """Builds (once) the station graph of lower-bound legs behind the exact search's
        stop-aware bounds; returns its number of station-to-station legs."""
    def route(self, source: int, target: int, objective: str = "time", method: str = "exact") -> dict[str, Any]:
        """One route (node indices); returns a dict (see `sdaas_fast.compose.Route`)."""
    def route_many(
        self,
        sources: npt.NDArray[np.int64],
        targets: npt.NDArray[np.int64],
        objective: str = "time",
        method: str = "exact",
        full: bool = True,
        threads: int | None = None,
    ) -> dict[str, Any]:
        """Many routes in parallel (rayon, GIL released)."""

def charge_schedule(
    jobs: npt.NDArray[np.float64], pads: int
) -> tuple[float, npt.NDArray[np.int32], npt.NDArray[np.float64], bool]:
    """Node time (s) of charge jobs (s) on `pads` identical pads: (makespan, pad per job or -1,
    start per job, exact)."""
