"""Type stubs for the compiled module ``sdaas_fast._core`` (hand-written; checked by mypy.stubtest)."""

from typing import Any, Final, final

import numpy as np
import numpy.typing as npt

__all__ = ["beaufort", "EnergyModel", "InputError", "UNSAFE_WIND_MPS", "BEAUFORT_LOWER_MPS", "DEFAULT_PARALLEL_THRESHOLD"]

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
