"""Charging stations per node (:class:`Stations`): pads (0 = none) and charge power per pad (W)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._input import as_float64
from .._executor import aligned, content_token
from ..errors import InputError
from ..skyway import Skyway
from ..skyway.build import MAX_PADS, node_values
from .defaults import DEFAULT_CHARGE_POWER_W, DEFAULT_PADS, DEFAULT_STATION_SHARE

__all__ = ["Stations", "resolve_stations"]


@dataclass(frozen=True, eq=False)
class Stations:
    """Charging stations per node: ``pads`` (int64, 0 = no station) and ``charge_power_w``
    (W per pad; ignored where pads is 0)."""

    pads: np.ndarray
    charge_power_w: np.ndarray

    def __post_init__(self) -> None:
        pads = np.asarray(self.pads)
        if pads.ndim != 1:
            raise InputError(f"stations.pads: expected a 1-D array, got shape {pads.shape}", arg="pads")
        if pads.dtype.kind not in "iub":
            raise TypeError(f"stations.pads: expected integers, got {pads.dtype}")
        if pads.dtype.kind == "u" and pads.size and int(pads.max()) > MAX_PADS:
            i = int(np.argmax(pads > MAX_PADS))
            raise InputError(f"stations.pads[{i}] = {int(pads[i])}: pads must be 0 to {MAX_PADS}", arg="pads", index=i)
        pads = pads.astype(np.int64)
        power = np.asarray(self.charge_power_w)
        if power.ndim != 1:
            raise InputError(f"stations.charge_power_w: expected a 1-D array, got shape {power.shape}", arg="charge_power_w")
        power = as_float64("charge_power_w", power) if power.dtype != object else node_values(
            "charge_power_w", power, power.shape[0])
        if power.shape != pads.shape:
            raise InputError(f"stations.charge_power_w: has shape {power.shape} but pads has {pads.shape}", arg="charge_power_w")
        bad = np.flatnonzero((pads < 0) | (pads > MAX_PADS))
        if bad.size:
            raise InputError(f"stations.pads[{bad[0]}] = {pads[bad[0]]}: pads must be 0 to {MAX_PADS}", arg="pads",
                             index=int(bad[0]))
        bad = np.flatnonzero((pads > 0) & ~(np.isfinite(power) & (power > 0)))
        if bad.size:
            raise InputError(f"stations.charge_power_w[{bad[0]}] = {power[bad[0]]}: a station needs a finite power > 0 (W)",
                             arg="charge_power_w", index=int(bad[0]))
        pads.setflags(write=False)
        power.setflags(write=False)
        object.__setattr__(self, "pads", pads)
        object.__setattr__(self, "charge_power_w", power)

    def __len__(self) -> int:
        return int(self.pads.shape[0])

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as its two arrays (checked again on the other side)."""
        return (_restore, (self.pads, self.charge_power_w))

    def token(self) -> str:
        """A content token (hex digest): equal stations have equal tokens in every process."""
        return content_token("Stations", self.pads, self.charge_power_w)

    @property
    def n_stations(self) -> int:
        return int(np.count_nonzero(self.pads > 0))

    @classmethod
    def none(cls, n_nodes: int) -> Stations:
        """No stations at all."""
        return cls(np.zeros(n_nodes, dtype=np.int64), np.full(n_nodes, np.nan))

    @classmethod
    def from_skyway(cls, skyway: Skyway, *, default_power_w: float = DEFAULT_CHARGE_POWER_W) -> Stations:
        """The skyway's own ``pads`` and ``charge_power_w``; unknown power (NaN) at a station is
        ``default_power_w``."""
        pads = np.asarray(skyway.pads, dtype=np.int64)
        power = np.asarray(skyway.charge_power_w, dtype=np.float64)
        power = np.where((pads > 0) & np.isnan(power), float(default_power_w), power)
        return cls(pads, power)

    @classmethod
    def random(cls, skyway: Skyway | int, *, share: float = DEFAULT_STATION_SHARE, pads: int = DEFAULT_PADS,
               charge_power_w: float = DEFAULT_CHARGE_POWER_W, seed: int = 0) -> Stations:
        """A seeded random share of the nodes as stations, each with ``pads`` pads of
        ``charge_power_w`` W: exactly ``round(share * n_nodes)`` nodes, drawn without replacement
        by ``numpy.random.default_rng(seed)``."""
        n = skyway if isinstance(skyway, (int, np.integer)) else skyway.n_nodes
        if not (isinstance(share, (int, float)) and 0.0 <= share <= 1.0):
            raise InputError(f"share: expected a number in [0, 1], got {share!r}", arg="share")
        if isinstance(pads, bool) or not isinstance(pads, (int, np.integer)) or not 1 <= pads <= MAX_PADS:
            raise InputError(f"pads: expected an integer 1 to {MAX_PADS}, got {pads!r}", arg="pads")
        if (isinstance(charge_power_w, bool) or not isinstance(charge_power_w, (int, float, np.integer, np.floating))
                or not (math.isfinite(charge_power_w) and charge_power_w > 0)):
            raise InputError(f"charge_power_w: expected a finite power > 0 (W), got {charge_power_w!r}", arg="charge_power_w")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"seed: expected an integer >= 0, got {seed!r}", arg="seed")
        if isinstance(n, bool) or n < 0:
            raise InputError(f"skyway: expected a Skyway or a node count >= 0, got {skyway!r}", arg="skyway")
        rng = np.random.default_rng(seed)
        k = int(round(share * n))
        chosen = rng.choice(n, size=k, replace=False) if k else np.zeros(0, dtype=np.int64)
        p = np.zeros(n, dtype=np.int64)
        p[chosen] = int(pads)
        return cls(p, np.where(p > 0, float(charge_power_w), np.nan))

    @classmethod
    def from_mapping(cls, skyway: Skyway, mapping: Mapping[Any, Any], *,
                     default_power_w: float = DEFAULT_CHARGE_POWER_W) -> Stations:
        """``{node_id: pads}`` or ``{node_id: (pads, charge_power_w)}``; other nodes have none."""
        n = skyway.n_nodes
        p = np.zeros(n, dtype=np.int64)
        w = np.full(n, np.nan)
        for node, val in mapping.items():
            try:
                i = skyway.node_index(node)
            except KeyError:
                raise KeyError(f"stations: node {node!r} is not in this skyway") from None
            if isinstance(val, (tuple, list)):
                if len(val) != 2:
                    raise InputError(f"stations[{node!r}]: expected pads or (pads, charge_power_w), got {val!r} "
                                     f"({len(val)} values)", arg="stations", index=i)
                k, power = val
            else:
                k, power = val, default_power_w
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
                raise TypeError(f"stations[{node!r}]: pads must be an integer, got {k!r}")
            if not 0 <= int(k) <= MAX_PADS:
                raise InputError(f"stations[{node!r}]: pads must be 0 to {MAX_PADS}, got {int(k)}", arg="stations", index=i)
            if isinstance(power, bool) or not isinstance(power, (int, float, np.integer, np.floating)):
                raise TypeError(f"stations[{node!r}]: charge_power_w must be a real number (W), got {power!r}")
            p[i] = int(k)
            w[i] = float(power)
        return cls(p, w)


def _restore(pads: np.ndarray, charge_power_w: np.ndarray) -> Stations:
    """Unpickles :class:`Stations` (aligned copies of what Dask may hand over unaligned)."""
    return Stations(aligned(pads), aligned(charge_power_w))


def resolve_stations(skyway: Skyway, stations: Any) -> Stations:
    if stations is None:
        return Stations.from_skyway(skyway)
    if isinstance(stations, Stations):
        if len(stations) != skyway.n_nodes:
            raise InputError(f"stations: has {len(stations)} nodes but the skyway has {skyway.n_nodes}", arg="stations")
        return stations
    if isinstance(stations, Mapping):
        return Stations.from_mapping(skyway, stations)
    raise TypeError(f"stations: expected None, a Stations or a {{node_id: pads}} mapping, got {type(stations).__name__}")
