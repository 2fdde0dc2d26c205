"""The swarm: drone type, speed, battery, and per-drone payload, battery level and reserve.

Defaults are the paper's swarm of five DJI Phantom 3 (Professional/Advanced) drones flying at
15.6 m/s with 4480 mAh, 15.2 V batteries (245,145.6 J each).

Base flight power (the paper's undefined ``E_fr``; our decision, ``docs/model.md``, "Energy and feasibility"): momentum
theory, induced power grows with total mass to the power 1.5,
``P_fr(m) = P0 * ((m_drone + payload) / m_drone) ** 1.5``, with ``P0`` calibrated from the spec
endurance: 245,145.6 J over 23 min = 177.64 W for a 1.28 kg drone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._executor import content_token
from ..errors import InputError

__all__ = ["Swarm", "PHANTOM3"]

_PHANTOM3_CAPACITY_J = 4480.0 * 3.6 * 15.2
_PHANTOM3_ENDURANCE_S = 23 * 60


def _per_drone(name: str, value: float | Sequence[float] | np.ndarray, n: int, lo: float, hi: float, lo_open: bool) -> np.ndarray:
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:  # ragged lists
        raise TypeError(f"{name}: expected a number or {n} numbers (one per drone), got {value!r} ({e})") from None
    if isinstance(value, (bool, np.bool_)) or raw.dtype.kind not in "iuf" or raw.dtype.itemsize > 8 and raw.dtype.kind == "f":
        if raw.dtype == object and raw.ndim == 1 and all(
                isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))
                for x in raw.tolist()):
            pass  # e.g. a list mixing big ints and floats
        else:
            raise TypeError(f"{name}: expected a real number or {n} real numbers (one per drone), got "
                            f"{type(value).__name__} {value!r}")
    try:
        arr = np.array(raw, dtype=np.float64)  # a copy: the caller's array is never frozen
    except (TypeError, ValueError, OverflowError) as e:  # pragma: no cover - excluded above
        raise TypeError(f"{name}: expected real numbers, got {value!r} ({e})") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise InputError(f"{name}: expected a number or {n} values (one per drone), got shape {arr.shape}", arg=name)
    for i, x in enumerate(arr.tolist()):
        ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and x <= hi
        if not ok:
            bound = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
            raise InputError(f"{name}[{i}]: must be in {bound}, got {x}", arg=name, index=i)
    arr.setflags(write=False)
    return arr


def _power(p0: float, m: float, payload: float) -> float:
    try:
        return float(p0 * ((m + payload) / m) ** 1.5)
    except OverflowError:
        return math.inf


def _list_len(v: Any) -> int | None:
    """The length of a per-drone list or 1-D array (None for a number or anything else; the
    field's own check reports what is wrong with it)."""
    if isinstance(v, np.ndarray):
        return int(v.shape[0]) if v.ndim == 1 else None
    if isinstance(v, (list, tuple)):
        return len(v)
    return None


@dataclass(frozen=True, eq=False)
class Swarm:
    """A swarm of identical drones flying together.

    Args:
        n_drones: swarm size; must match the formation table's. Left out, it is the length of
            the per-drone lists (``Swarm(payload_kg=[0.2, 0.5, 0.0])`` is 3 drones; lists of
            different lengths are an error), else 5, the paper's.
        speed_mps: air speed of the swarm (m/s); sets the travel time ``t = L / v``.
        battery_mah: battery capacity per drone (mAh).
        voltage_v: battery voltage (V). Capacity in J is ``mAh * 3.6 * V``.
        drone_mass_kg: mass of one drone with battery, without payload (kg).
        base_power_w: base flight power of one unloaded drone (W), ``P0``.
        payload_kg: payload per drone (kg): one number for all, or one per drone.
        battery_level: battery level per drone as a fraction of capacity, in (0, 1].
        reserve: energy per drone that must stay in the battery, fraction of capacity, in
            [0, battery_level).
    """

    n_drones: int = None  # type: ignore[assignment]  # inferred in __post_init__ (5 without per-drone lists)
    speed_mps: float = 15.6
    battery_mah: float = 4480.0
    voltage_v: float = 15.2
    drone_mass_kg: float = 1.28
    base_power_w: float = _PHANTOM3_CAPACITY_J / _PHANTOM3_ENDURANCE_S
    payload_kg: float | Sequence[float] | np.ndarray = 0.0
    battery_level: float | Sequence[float] | np.ndarray = 1.0
    reserve: float | Sequence[float] | np.ndarray = 0.0

    def __post_init__(self) -> None:
        if self.n_drones is None:
            lens = {name: n for name in ("payload_kg", "battery_level", "reserve")
                    if (n := _list_len(getattr(self, name))) is not None}
            if len(set(lens.values())) > 1:
                raise InputError(f"n_drones: the per-drone lists have different lengths {lens}; give lists of one "
                                 "length, or n_drones", arg="n_drones")
            object.__setattr__(self, "n_drones", next(iter(lens.values())) if lens else 5)
        n = self.n_drones
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= int(n) <= 64:
            raise InputError(f"n_drones: expected an integer 1 to 64, got {n!r}", arg="n_drones")
        object.__setattr__(self, "n_drones", int(n))
        for name in ("speed_mps", "battery_mah", "voltage_v", "drone_mass_kg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not (math.isfinite(v) and v > 0):
                raise InputError(f"{name}: must be a finite number > 0, got {v!r}", arg=name)
            object.__setattr__(self, name, float(v))
        p0 = self.base_power_w
        if isinstance(p0, bool) or not isinstance(p0, (int, float, np.floating, np.integer)) or not (math.isfinite(p0) and p0 >= 0):
            raise InputError(f"base_power_w: must be a finite number >= 0, got {p0!r}", arg="base_power_w")
        object.__setattr__(self, "base_power_w", float(p0))
        payload = _per_drone("payload_kg", self.payload_kg, n, 0.0, math.inf, False)
        if not np.all(np.isfinite(payload)):
            raise InputError("payload_kg: must be finite", arg="payload_kg")
        level = _per_drone("battery_level", self.battery_level, n, 0.0, 1.0, True)
        reserve = _per_drone("reserve", self.reserve, n, 0.0, 1.0, False)
        for i in range(n):
            if not reserve[i] < level[i]:
                raise InputError(f"reserve[{i}]: must be below battery_level[{i}] = {level[i]}, got {reserve[i]}", arg="reserve", index=i)
        object.__setattr__(self, "payload_kg", payload)
        object.__setattr__(self, "battery_level", level)
        object.__setattr__(self, "reserve", reserve)
        # derived quantities must be finite too (the inputs can each be finite and their product not)
        if not (math.isfinite(self.capacity_j) and self.capacity_j > 0):
            raise InputError(f"battery_mah, voltage_v: the capacity battery_mah * 3.6 * voltage_v = {self.capacity_j} J "
                             "is not finite and > 0", arg="battery_mah, voltage_v")
        with np.errstate(over="ignore"):
            power = self.base_flight_power_w
        if not np.all(np.isfinite(power)):
            i = int(np.argmax(~np.isfinite(power)))
            raise InputError(f"payload_kg[{i}]: the base flight power with this payload is not finite "
                             f"(base_power_w * ((drone_mass_kg + payload) / drone_mass_kg) ** 1.5)", arg="payload_kg", index=i)

    @classmethod
    def from_endurance(cls, endurance_s: float, **kwargs: object) -> Swarm:
        """A swarm whose base power is calibrated so a full battery lasts ``endurance_s`` seconds
        of unloaded flight in still air: ``P0 = capacity / endurance``."""
        if not (math.isfinite(endurance_s) and endurance_s > 0):
            raise InputError(f"endurance_s: must be finite and > 0, got {endurance_s!r}", arg="endurance_s")
        probe = cls(**kwargs)  # type: ignore[arg-type]
        return cls(**{**kwargs, "base_power_w": probe.capacity_j / endurance_s})  # type: ignore[arg-type]

    @property
    def capacity_j(self) -> float:
        """Battery capacity of one drone (J): ``mAh * 3.6 * V``."""
        return self.battery_mah * 3.6 * self.voltage_v

    @property
    def available_j(self) -> np.ndarray:
        """Energy each drone may spend before its reserve (J): ``(level - reserve) * capacity``."""
        out: np.ndarray = (np.asarray(self.battery_level) - np.asarray(self.reserve)) * self.capacity_j
        return out

    @property
    def base_flight_power_w(self) -> np.ndarray:
        """Base flight power of each drone with its payload (W)."""
        m = self.drone_mass_kg
        return np.array([_power(self.base_power_w, m, p) for p in np.asarray(self.payload_kg).tolist()])

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its parameters (checked again on the other side)."""
        return (Swarm, (self.n_drones, self.speed_mps, self.battery_mah, self.voltage_v, self.drone_mass_kg,
                        self.base_power_w, self.payload_kg, self.battery_level, self.reserve))

    def token(self) -> str:
        """A content token (hex digest): equal swarms have equal tokens in every process."""
        return content_token("Swarm", self.n_drones, self.speed_mps, self.battery_mah, self.voltage_v,
                             self.drone_mass_kg, self.base_power_w, np.asarray(self.payload_kg),
                             np.asarray(self.battery_level), np.asarray(self.reserve))

    def __repr__(self) -> str:
        def short(a: object) -> object:
            arr = np.asarray(a)
            return float(arr[0]) if arr.size and np.all(arr == arr.flat[0]) else arr.tolist()

        return (
            f"Swarm(n_drones={self.n_drones}, speed_mps={self.speed_mps}, battery_mah={self.battery_mah}, "
            f"voltage_v={self.voltage_v}, drone_mass_kg={self.drone_mass_kg}, base_power_w={self.base_power_w:.4g}, "
            f"payload_kg={short(self.payload_kg)}, battery_level={short(self.battery_level)}, reserve={short(self.reserve)})"
        )


PHANTOM3 = Swarm()
"""The paper's swarm: five DJI Phantom 3 drones, 15.6 m/s, 4480 mAh x 15.2 V, no payload."""
