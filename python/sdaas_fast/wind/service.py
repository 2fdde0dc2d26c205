"""Wind on each directed service, :class:`ServiceWind`: ambient speed, relative direction, and
head and cross components (m/s). Geometry and the tail-wind rule: :mod:`sdaas_fast.wind`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._executor import aligned
from ..errors import InputError
from .scaling import UNSAFE_WIND_MPS

if TYPE_CHECKING:  # pragma: no cover
    from ..energy.formation import FormationTable

__all__ = ["DIRECTIONS", "ServiceWind", "components", "readonly"]

DIRECTIONS: tuple[str, str, str] = ("front", "right", "left")
"""Relative wind directions; :attr:`ServiceWind.direction` holds codes into this tuple."""



def readonly(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class ServiceWind:
    """Wind on each directed service (arrays of one entry per service).

    Attributes:
        speed_mps: ambient wind speed (m/s).
        direction: int8 relative direction code into :data:`DIRECTIONS` (front, right, left).
        head_mps: head-wind component (m/s); > 0 against the motion, < 0 a tail wind.
        cross_mps: cross-wind component (m/s); > 0 from the right, < 0 from the left.
        model: ``"paper"``, ``"field"`` or ``"measured"``.
        from_bearing_deg: meteorological from-bearing per service (degrees), when known.
        params: how the wind was made (seed and parameters), for the record.
    """

    speed_mps: np.ndarray
    direction: np.ndarray
    head_mps: np.ndarray
    cross_mps: np.ndarray
    model: str
    from_bearing_deg: np.ndarray | None = None
    params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.speed_mps.shape[0]
        for name in ("direction", "head_mps", "cross_mps"):
            if getattr(self, name).shape != (n,):
                raise InputError(f"{name}: expected shape ({n},) like speed_mps, got {getattr(self, name).shape}", arg=name)
        if self.from_bearing_deg is not None and self.from_bearing_deg.shape != (n,):
            raise InputError(f"from_bearing_deg: expected shape ({n},), got {self.from_bearing_deg.shape}",
                             arg="from_bearing_deg")

    def __len__(self) -> int:
        return int(self.speed_mps.shape[0])

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its arrays; they come back read-only."""
        return (_restore, (self.speed_mps, self.direction, self.head_mps, self.cross_mps, self.model,
                           self.from_bearing_deg, dict(self.params)))

    @property
    def drag_speed_mps(self) -> np.ndarray:
        """Wind speed that drives the aerodynamic term (m/s): ``hypot(max(head, 0), cross)``.
        Equal to ``speed_mps`` except for services with a tail component (the tail-wind rule)."""
        return np.asarray(np.hypot(np.maximum(self.head_mps, 0.0), self.cross_mps), dtype=np.float64)

    @property
    def select_speed_mps(self) -> np.ndarray:
        """The wind speed handed to :func:`sdaas_fast.select` (m/s): the drag speed, except where the
        ambient wind is unsafe (>= 13.8 m/s), where it is the ambient speed so the service stays
        unsafe."""
        return np.asarray(np.where(self.speed_mps >= UNSAFE_WIND_MPS, self.speed_mps, self.drag_speed_mps), dtype=np.float64)

    @property
    def direction_names(self) -> np.ndarray:
        """Relative direction per service as text."""
        names: np.ndarray = np.array(DIRECTIONS, dtype=object)[self.direction]
        return names

    def codes_for(self, table: FormationTable) -> np.ndarray:
        """Direction codes (int64) into ``table.directions`` (which may order them differently)."""
        try:
            perm = np.array([table.direction_index(d) for d in DIRECTIONS], dtype=np.int64)
        except ValueError as e:
            raise InputError(f"table: the wind needs directions {DIRECTIONS} in the formation table ({e})",
                             arg="table") from None
        return perm[self.direction.astype(np.int64)]

    @property
    def n_unsafe(self) -> int:
        """Services whose ambient wind is unsafe (>= 13.8 m/s)."""
        return int(np.count_nonzero(self.speed_mps >= UNSAFE_WIND_MPS))

    def summary(self) -> dict[str, Any]:
        """Counts and statistics, for printing."""
        n = len(self)
        counts = np.bincount(self.direction.astype(np.int64), minlength=3)
        out: dict[str, Any] = {"model": self.model, "services": n}
        if n:
            out.update(
                speed_mean_mps=float(self.speed_mps.mean()),
                speed_min_mps=float(self.speed_mps.min()),
                speed_max_mps=float(self.speed_mps.max()),
            )
        out.update({d: int(c) for d, c in zip(DIRECTIONS, counts, strict=True)})
        out["tail"] = int(np.count_nonzero(self.head_mps < 0))
        out["unsafe"] = self.n_unsafe
        return out

    def take(self, index: np.ndarray) -> ServiceWind:
        """The wind of a subset of services (an index array or boolean mask)."""
        fb = None if self.from_bearing_deg is None else self.from_bearing_deg[index]
        return ServiceWind(self.speed_mps[index], self.direction[index], self.head_mps[index], self.cross_mps[index],
                           self.model, fb, dict(self.params))



def _restore(speed: np.ndarray, direction: np.ndarray, head: np.ndarray, cross: np.ndarray, model: str,
             from_bearing: np.ndarray | None, params: dict[str, Any]) -> ServiceWind:
    """Unpickles a :class:`ServiceWind`."""
    speed, direction, head, cross, from_bearing = (aligned(a) for a in (speed, direction, head, cross, from_bearing))
    readonly(speed, direction, head, cross, *(() if from_bearing is None else (from_bearing,)))
    return ServiceWind(speed, direction, head, cross, model, from_bearing, params)


def components(speed: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head and cross components of a relative direction code: front -> (w, 0), right -> (0, w),
    left -> (0, -w)."""
    head = np.where(direction == 0, speed, 0.0)
    cross = np.where(direction == 1, speed, np.where(direction == 2, -speed, 0.0))
    return head, cross
