"""Wind per directed service: synthesized (seeded, reproducible) or measured.

Three sources, one result type, :class:`ServiceWind`:

* :func:`paper_wind` -- the paper's synthesis: a Beaufort class per service (uniform over 0..6
  by default, or user weights), the speed uniform inside the class, the relative direction
  uniform over front, right and left.
* :func:`field_wind` -- a prevailing wind (speed m/s, meteorological *from* bearing, degrees)
  that varies smoothly over the node coordinates (:class:`WindField`), projected on each
  service's heading.
* :func:`measured_wind` -- arrays the user measured: per-service speed with a relative direction,
  or speed with an absolute from-bearing (then projected like the field).

Geometry (see ``docs/skyway.md``). For a service with heading ``theta`` (degrees clockwise from
north) and wind coming *from* bearing ``phi``, the relative angle is
``alpha = wrap(phi - theta)`` in (-180, 180]: 0 is a wind from straight ahead, +90 from the right,
-90 from the left, 180 from behind. Head component ``h = w cos(alpha)`` (m/s, > 0 opposes the
motion, < 0 is tail wind); cross component ``c = w sin(alpha)`` (m/s, > 0 from the right).

Paper-mode direction: the nearest of front (0), right (+90), left (-90):
front for ``|alpha| <= 45``, right for ``45 < alpha <= 180``, left for ``-180 < alpha < -45``.

Tail-wind rule: the head part of a tail wind contributes no drag (the paper: "it helps"; we take
no credit for it). The wind speed that drives the aerodynamic term is
``drag_speed = hypot(max(h, 0), c)``, so a service with wind mostly from behind is classed by its
cross component (right/left) and flown at ``|c|``. Safety is about the ambient wind: a service
whose ambient speed is >= 13.8 m/s stays unsafe whatever its direction
(:meth:`ServiceWind.select_speed_mps`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .wind import BEAUFORT_LOWER_MPS, BEAUFORT_UPPER_MPS, UNSAFE_WIND_MPS

if TYPE_CHECKING:  # pragma: no cover
    from .formation import FormationTable
    from .skyway import Skyway

__all__ = [
    "DIRECTIONS",
    "ServiceWind",
    "WindField",
    "field_wind",
    "measured_wind",
    "paper_wind",
    "relative_wind",
]

DIRECTIONS: tuple[str, str, str] = ("front", "right", "left")
"""Relative wind directions; :attr:`ServiceWind.direction` holds codes into this tuple."""

Seed = int | np.random.SeedSequence | np.random.Generator


def _rng(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer, np.random.SeedSequence)):
        raise TypeError(f"seed: expected an int, a numpy SeedSequence or Generator, got {type(seed).__name__}")
    if isinstance(seed, (int, np.integer)) and seed < 0:
        raise ValueError(f"seed: must be >= 0, got {seed}")
    return np.random.default_rng(seed)


def _readonly(*arrays: np.ndarray) -> None:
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
                raise ValueError(f"{name}: expected shape ({n},) like speed_mps, got {getattr(self, name).shape}")
        if self.from_bearing_deg is not None and self.from_bearing_deg.shape != (n,):
            raise ValueError(f"from_bearing_deg: expected shape ({n},), got {self.from_bearing_deg.shape}")

    def __len__(self) -> int:
        return int(self.speed_mps.shape[0])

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
            raise ValueError(f"table: the wind needs directions {DIRECTIONS} in the formation table ({e})") from None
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


def _n_services(n_or_skyway: Any) -> int:
    from .skyway import Skyway

    if isinstance(n_or_skyway, Skyway):
        return n_or_skyway.n_services
    if isinstance(n_or_skyway, bool) or not isinstance(n_or_skyway, (int, np.integer)) or n_or_skyway < 0:
        raise TypeError(f"n_or_skyway: expected a Skyway or a number of services >= 0, got {n_or_skyway!r}")
    return int(n_or_skyway)


def _weights(name: str, w: Sequence[float] | np.ndarray | None, k: int) -> np.ndarray:
    if w is None:
        return np.full(k, 1.0 / k)
    arr = np.asarray(w, dtype=np.float64) if not isinstance(w, str) else np.array([])
    if arr.shape != (k,):
        raise ValueError(f"{name}: expected {k} weights, got {np.asarray(w).shape if not isinstance(w, str) else w!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or arr.sum() <= 0:
        raise ValueError(f"{name}: weights must be finite, >= 0 and not all 0, got {arr.tolist()}")
    return np.asarray(arr / arr.sum(), dtype=np.float64)


def _components(speed: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head and cross components of a relative direction code: front -> (w, 0), right -> (0, w),
    left -> (0, -w)."""
    head = np.where(direction == 0, speed, 0.0)
    cross = np.where(direction == 1, speed, np.where(direction == 2, -speed, 0.0))
    return head, cross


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
    n = _n_services(n_or_skyway)
    w = _weights("weights", weights, 7)
    dw = _weights("direction_weights", direction_weights, 3)
    rng = _rng(seed)
    lo = np.array([0.0, *BEAUFORT_LOWER_MPS])
    hi = np.array(BEAUFORT_UPPER_MPS)
    cls = rng.choice(7, size=n, p=w)
    speed = lo[cls] + rng.random(n) * (hi[cls] - lo[cls])
    direction = rng.choice(3, size=n, p=dw).astype(np.int8)
    head, cross = _components(speed, direction)
    _readonly(speed, direction, head, cross)
    params = {"seed": seed if isinstance(seed, (int, np.integer)) else None, "weights": w.tolist(),
              "direction_weights": dw.tolist()}
    return ServiceWind(speed, direction, head, cross, "paper", None, params)


def relative_wind(speed_mps: np.ndarray, from_bearing_deg: np.ndarray, heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projects a wind (speed m/s, from-bearing degrees) on headings (degrees clockwise from north).

    Returns ``(direction codes int8, head m/s, cross m/s)``. Services with an unknown (NaN)
    heading get direction front and zero head and cross components (no drag term).
    """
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
                raise ValueError(f"{name}: expected a finite number, got {v!r}")
            if v < lo or (lo_open and v == lo) or v > hi or (hi_open and v == hi):
                raise ValueError(f"{name}: must be in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}, got {v}")
            object.__setattr__(self, name, float(v))

        num("speed_mps", 0.0, math.inf)
        num("from_bearing_deg", -math.inf, math.inf)
        num("speed_variation", 0.0, 1.0, hi_open=True)
        num("direction_variation_deg", 0.0, 180.0)
        num("length_scale_m", 0.0, math.inf, lo_open=True)
        if isinstance(self.n_modes, bool) or not isinstance(self.n_modes, (int, np.integer)) or not 1 <= self.n_modes <= 64:
            raise ValueError(f"n_modes: expected an integer 1..64, got {self.n_modes!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed!r}")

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
        from .skyway import EARTH_RADIUS_M

        la = np.asarray(lat, dtype=np.float64)
        lo = np.asarray(lon, dtype=np.float64)
        if la.shape != lo.shape:
            raise ValueError(f"lat and lon: shapes differ, {la.shape} and {lo.shape}")
        if not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))):
            raise ValueError("lat/lon: the wind field needs finite coordinates at every point")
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


def _require_headings(skyway: Skyway, what: str) -> None:
    if not skyway.has_coordinates:
        raise ValueError(f"skyway: {what} needs node coordinates to compute headings; this skyway has none")
    nohead = ~np.isfinite(skyway.heading_deg) & (skyway.length_m > 0)
    if np.any(nohead):
        idx = np.flatnonzero(nohead)
        from .skyway import _warn

        _warn(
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
    _require_headings(skyway, "field_wind")
    lat_m, lon_m = skyway.service_midpoints()
    origin = (float(np.mean(skyway.lat)), float(np.mean(skyway.lon))) if skyway.n_nodes else (0.0, 0.0)
    speed, bearing = wf.at(lat_m, lon_m, origin=origin)
    direction, head, cross = relative_wind(speed, bearing, skyway.heading_deg)
    _readonly(speed, bearing, direction, head, cross)
    params = {"seed": seed, "speed_mps": wf.speed_mps, "from_bearing_deg": wf.from_bearing_deg,
              "speed_variation": wf.speed_variation, "direction_variation_deg": wf.direction_variation_deg,
              "length_scale_m": wf.length_scale_m, "n_modes": wf.n_modes}
    return ServiceWind(speed, direction, head, cross, "field", bearing, params)


def _per_service(name: str, x: Any, skyway: Skyway | None, n: int) -> np.ndarray:
    """A float array per service; per-road arrays (one value per road) are given to both
    directions when a skyway is known."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected numbers, got {np.asarray(x).dtype}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if skyway is not None and arr.shape[0] == skyway.n_roads and skyway.n_roads != n:
        arr = arr[skyway.road]
    if arr.shape[0] != n:
        extra = f" or {skyway.n_roads} (one per road)" if skyway is not None else ""
        raise ValueError(f"{name}: expected {n} values (one per service){extra}, got {arr.shape[0]}")
    bad = ~np.isfinite(arr)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(f"{name}[{i}] = {arr[i]}: must be finite")
    return arr


def measured_wind(
    skyway_or_n: Skyway | int,
    speed_mps: Any,
    *,
    direction: Any = None,
    from_bearing_deg: Any = None,
) -> ServiceWind:
    """Wind the user measured, per service.

    Give ``speed_mps`` (m/s, >= 0) and exactly one of:

    * ``direction``: relative direction per service, codes 0..2 into (front, right, left) or names;
    * ``from_bearing_deg``: meteorological from-bearing per service (degrees), projected on each
      service's heading like the field mode (needs a Skyway with coordinates). With a Skyway,
      per-road arrays (one value per road) are accepted for ``speed_mps`` and ``from_bearing_deg``
      and apply to both directions.
    """
    from .skyway import Skyway

    sky = skyway_or_n if isinstance(skyway_or_n, Skyway) else None
    n = _n_services(skyway_or_n)
    if (direction is None) == (from_bearing_deg is None):
        raise ValueError("measured_wind: give exactly one of direction= (relative) or from_bearing_deg= (absolute)")
    speed = _per_service("speed_mps", speed_mps, sky, n)
    if np.any(speed < 0):
        i = int(np.argmax(speed < 0))
        raise ValueError(f"speed_mps[{i}] = {speed[i]}: wind speeds must be >= 0 (m/s)")
    if direction is not None:
        d = np.asarray(direction)
        if d.ndim != 1 or d.shape[0] != n:
            raise ValueError(f"direction: expected {n} values (one per service), got shape {d.shape}")
        if d.dtype.kind in "UO":
            lookup: dict[Any, int] = {name: k for k, name in enumerate(DIRECTIONS)}
            lookup.update({str(k): k for k in range(3)})  # codes that numpy turned into text
            vals = d.tolist()
            bad = [i for i, v in enumerate(vals) if v not in lookup and not (isinstance(v, int) and 0 <= v < 3)]
            if bad:
                raise ValueError(f"direction[{bad[0]}] = {vals[bad[0]]!r}: expected one of {DIRECTIONS} or a code 0..2")
            codes = np.array([lookup.get(v, v) for v in vals], dtype=np.int8)
        elif d.dtype.kind in "iu" or (d.dtype.kind == "f" and np.all(d == np.round(d))):
            out_of_range = (d < 0) | (d > 2)
            if np.any(out_of_range):
                i = int(np.argmax(out_of_range))
                raise ValueError(f"direction[{i}] = {d[i]}: expected a code 0..2 into {DIRECTIONS}")
            codes = d.astype(np.int8)
        else:
            raise TypeError(f"direction: expected codes 0..2 or names in {DIRECTIONS}, got dtype {d.dtype}")
        head, cross = _components(speed, codes)
        speed = speed.copy()
        _readonly(speed, codes, head, cross)
        return ServiceWind(speed, codes, head, cross, "measured", None, {"relative": True})
    if sky is None:
        raise TypeError("measured_wind: from_bearing_deg needs a Skyway (for the service headings), not a count")
    bearing = np.mod(_per_service("from_bearing_deg", from_bearing_deg, sky, n), 360.0)
    _require_headings(sky, "measured_wind")
    codes, head, cross = relative_wind(speed, bearing, sky.heading_deg)
    speed = speed.copy()
    _readonly(speed, bearing, codes, head, cross)
    return ServiceWind(speed, codes, head, cross, "measured", bearing, {"relative": False})
