"""Wind per directed service: synthesized (seeded, reproducible) or measured.

Synthesized wind per directed service, seeded and reproducible: the paper's synthesis
(:func:`paper_wind`) and a smoothly varying prevailing wind (:func:`WindField`,
:func:`field_wind`), projected on each service's heading (:func:`relative_wind`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._geo import EARTH_RADIUS_M
from .._input import real_array
from ..errors import InputError, warn
from .scaling import BEAUFORT_LOWER_MPS, BEAUFORT_UPPER_MPS
from .service import ServiceWind, components, readonly

if TYPE_CHECKING:  # pragma: no cover
    from ..skyway import Skyway

__all__ = ["Seed", "WindField", "field_wind", "n_services", "paper_wind", "relative_wind", "require_headings"]

Seed = int | np.random.SeedSequence | np.random.Generator


def _rng(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer, np.random.SeedSequence)):
        raise TypeError(f"seed: expected an int, a numpy SeedSequence or Generator, got {type(seed).__name__}")
    if isinstance(seed, (int, np.integer)) and seed < 0:
        raise InputError(f"seed: must be >= 0, got {seed}", arg="seed")
    return np.random.default_rng(seed)



def n_services(n_or_skyway: Any) -> int:
    """The number of services of a skyway (anything with ``n_services``) or a count."""
    if hasattr(n_or_skyway, "n_services") and not isinstance(n_or_skyway, (int, np.integer)):
        return int(n_or_skyway.n_services)
    if isinstance(n_or_skyway, bool) or not isinstance(n_or_skyway, (int, np.integer)) or n_or_skyway < 0:
        raise TypeError(f"n_or_skyway: expected a Skyway or a number of services >= 0, got {n_or_skyway!r}")
    return int(n_or_skyway)


def _weights(name: str, w: Sequence[float] | np.ndarray | None, k: int) -> np.ndarray:
    if w is None:
        return np.full(k, 1.0 / k)
    arr = real_array(name, w)
    if arr.shape != (k,):
        raise InputError(f"{name}: expected {k} weights, got {np.asarray(w).shape if not isinstance(w, str) else w!r}",
                         arg=name)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or arr.sum() <= 0:
        raise InputError(f"{name}: weights must be finite, >= 0 and not all 0, got {arr.tolist()}", arg=name)
    return np.asarray(arr / arr.sum(), dtype=np.float64)



def paper_wind(
    n_or_skyway: Skyway | int,
    *,
    seed: Seed,
    weights: Sequence[float] | np.ndarray | None = None,
    direction_weights: Sequence[float] | np.ndarray | None = None,
) -> ServiceWind:
    """The paper's synthetic wind, independently per directed service.

    Args:
        n_or_skyway: a :class:`~sdaas_fast.Skyway` or a number of services.
        seed: int, ``SeedSequence`` or ``Generator`` (numpy PCG64); the same seed gives the same wind.
        weights: 7 weights for Beaufort classes 0..6 (default uniform). The speed is uniform in
            the class's half-open interval (m/s): 0 [0, 0.5), 1 [0.5, 1.6), 2 [1.6, 3.4),
            3 [3.4, 5.5), 4 [5.5, 8.0), 5 [8.0, 10.8), 6 [10.8, 13.8); so always safe.
        direction_weights: 3 weights for front, right, left (default uniform).
    """
    n = n_services(n_or_skyway)
    w = _weights("weights", weights, 7)
    dw = _weights("direction_weights", direction_weights, 3)
    rng = _rng(seed)
    lo = np.array([0.0, *BEAUFORT_LOWER_MPS])
    hi = np.array(BEAUFORT_UPPER_MPS)
    cls = rng.choice(7, size=n, p=w)
    speed = lo[cls] + rng.random(n) * (hi[cls] - lo[cls])
    direction = rng.choice(3, size=n, p=dw).astype(np.int8)
    head, cross = components(speed, direction)
    readonly(speed, direction, head, cross)
    params = {"seed": seed if isinstance(seed, (int, np.integer)) else None, "weights": w.tolist(),
              "direction_weights": dw.tolist()}
    return ServiceWind(speed, direction, head, cross, "paper", None, params)


def relative_wind(speed_mps: np.ndarray, from_bearing_deg: np.ndarray, heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projects a wind (speed m/s, from-bearing degrees) on headings (degrees clockwise from north).

    Returns ``(direction codes int8, head m/s, cross m/s)``. Services with an unknown (NaN)
    heading get direction front and zero head and cross components (no drag term).
    """
    speed_mps = real_array("speed_mps", speed_mps)
    from_bearing_deg = real_array("from_bearing_deg", from_bearing_deg)
    heading_deg = real_array("heading_deg", heading_deg)
    alpha = np.mod(from_bearing_deg - heading_deg + 180.0, 360.0) - 180.0  # [-180, 180)
    alpha = np.where(alpha == -180.0, 180.0, alpha)  # (-180, 180]
    known = np.isfinite(alpha)
    a = np.radians(np.where(known, alpha, 0.0))
    head = np.where(known, speed_mps * np.cos(a), 0.0)
    cross = np.where(known, speed_mps * np.sin(a), 0.0)
    direction = np.where(alpha > 45.0, 1, np.where(alpha < -45.0, 2, 0))
    direction = np.where(known, direction, 0).astype(np.int8)
    return direction, head, cross


@dataclass(frozen=True)
class WindField:
    """A prevailing wind that varies smoothly in space, seeded.

    ``speed(p) = speed_mps * (1 + speed_variation * g_s(p))`` and
    ``from_bearing(p) = from_bearing_deg + direction_variation_deg * g_d(p)``, where each ``g`` is the
    mean of ``n_modes`` plane sinusoids ``sin(2 pi (p . e_k) / lambda_k + psi_k)`` with random
    direction ``e_k``, wavelength ``lambda_k`` uniform in [1, 2] x ``length_scale_m`` and phase
    ``psi_k``, so ``g`` is in [-1, 1] and the speed stays in ``speed_mps * (1 +- speed_variation)``.
    ``p`` is the position in metres on a local equirectangular plane about ``origin``.
    """

    speed_mps: float
    from_bearing_deg: float
    seed: int = 0
    speed_variation: float = 0.2
    direction_variation_deg: float = 30.0
    length_scale_m: float = 2000.0
    n_modes: int = 3
    origin: tuple[float, float] | None = None  # (lat, lon) degrees; default: centroid of the points

    def __post_init__(self) -> None:
        def num(name: str, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> None:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                raise InputError(f"{name}: expected a finite number, got {v!r}", arg=name)
            if v < lo or (lo_open and v == lo) or v > hi or (hi_open and v == hi):
                raise InputError(f"{name}: must be in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}, got {v}",
                                 arg=name)
            object.__setattr__(self, name, float(v))

        num("speed_mps", 0.0, math.inf)
        num("from_bearing_deg", -math.inf, math.inf)
        num("speed_variation", 0.0, 1.0, hi_open=True)
        num("direction_variation_deg", 0.0, 180.0)
        num("length_scale_m", 0.0, math.inf, lo_open=True)
        if isinstance(self.n_modes, bool) or not isinstance(self.n_modes, (int, np.integer)) or not 1 <= self.n_modes <= 64:
            raise InputError(f"n_modes: expected an integer 1..64, got {self.n_modes!r}", arg="n_modes")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InputError(f"seed: expected an integer >= 0, got {self.seed!r}", arg="seed")

    def _modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rng = np.random.default_rng(self.seed)
        k = 2 * self.n_modes  # first half speed, second half direction
        angle = rng.uniform(0.0, 2.0 * math.pi, k)
        wavelength = self.length_scale_m * rng.uniform(1.0, 2.0, k)
        phase = rng.uniform(0.0, 2.0 * math.pi, k)
        kvec = np.stack([np.cos(angle), np.sin(angle)], axis=1) * (2.0 * math.pi / wavelength)[:, None]
        return kvec, phase, wavelength

    def at(self, lat: np.ndarray | Sequence[float], lon: np.ndarray | Sequence[float],
           origin: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Wind speed (m/s) and from-bearing (degrees in [0, 360)) at points (degrees)."""
        la = real_array("lat", lat)
        lo = real_array("lon", lon)
        if la.shape != lo.shape:
            raise InputError(f"lat and lon: shapes differ, {la.shape} and {lo.shape}", arg="lat, lon")
        if not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))):
            raise InputError("lat/lon: the wind field needs finite coordinates at every point", arg="lat, lon")
        org = origin if origin is not None else self.origin
        if org is None:
            org = (float(la.mean()), float(lo.mean())) if la.size else (0.0, 0.0)
        x = np.radians(lo - org[1]) * EARTH_RADIUS_M * math.cos(math.radians(org[0]))
        y = np.radians(la - org[0]) * EARTH_RADIUS_M
        kvec, phase, _ = self._modes()
        m = self.n_modes
        arg = x[..., None] * kvec[:, 0] + y[..., None] * kvec[:, 1] + phase
        s = np.sin(arg)
        g_speed = s[..., :m].mean(axis=-1)
        g_dir = s[..., m:].mean(axis=-1)
        speed = self.speed_mps * (1.0 + self.speed_variation * g_speed)
        bearing = np.mod(self.from_bearing_deg + self.direction_variation_deg * g_dir, 360.0)
        return speed, bearing



def require_headings(skyway: Skyway, what: str) -> None:
    if not skyway.has_coordinates:
        raise InputError(f"skyway: {what} needs node coordinates to compute headings; this skyway has none",
                         arg="skyway")
    nohead = ~np.isfinite(skyway.heading_deg) & (skyway.length_m > 0)
    if np.any(nohead):
        idx = np.flatnonzero(nohead)
        warn(
            f"{what}: {idx.size} services have no heading (their endpoints share coordinates) but a length > 0; "
            f"they get no drag term (direction front), e.g. services {idx[:5].tolist()}")


def field_wind(
    skyway: Skyway,
    *,
    speed_mps: float,
    from_bearing_deg: float,
    seed: int,
    speed_variation: float = 0.2,
    direction_variation_deg: float = 30.0,
    length_scale_m: float = 2000.0,
    n_modes: int = 3,
) -> ServiceWind:
    """Wind from a prevailing wind varying smoothly over the skyway (:class:`WindField`).

    The field is evaluated at each road's midpoint (the same wind vector for both directions of a
    road) and projected on each service's heading (:func:`relative_wind`).

    Args:
        skyway: the network (needs coordinates).
        speed_mps: prevailing wind speed (m/s).
        from_bearing_deg: prevailing meteorological from-bearing (degrees clockwise from north;
            270 is a westerly, blowing towards the east).
        seed: seeds the field's random modes.
        speed_variation: relative amplitude of the speed variation, in [0, 1).
        direction_variation_deg: amplitude of the direction variation (degrees).
        length_scale_m: shortest wavelength of the variation (m); larger is smoother.
        n_modes: sinusoids per component.
    """
    wf = WindField(speed_mps=speed_mps, from_bearing_deg=from_bearing_deg, seed=seed,
                   speed_variation=speed_variation, direction_variation_deg=direction_variation_deg,
                   length_scale_m=length_scale_m, n_modes=n_modes)
    require_headings(skyway, "field_wind")
    lat_m, lon_m = skyway.service_midpoints()
    origin = (float(np.mean(skyway.lat)), float(np.mean(skyway.lon))) if skyway.n_nodes else (0.0, 0.0)
    speed, bearing = wf.at(lat_m, lon_m, origin=origin)
    direction, head, cross = relative_wind(speed, bearing, skyway.heading_deg)
    readonly(speed, bearing, direction, head, cross)
    params = {"seed": seed, "speed_mps": wf.speed_mps, "from_bearing_deg": wf.from_bearing_deg,
              "speed_variation": wf.speed_variation, "direction_variation_deg": wf.direction_variation_deg,
              "length_scale_m": wf.length_scale_m, "n_modes": wf.n_modes}
    return ServiceWind(speed, direction, head, cross, "field", bearing, params)

