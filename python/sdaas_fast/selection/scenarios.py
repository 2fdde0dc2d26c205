"""Aggregate-only selection over many wind scenarios (:func:`aggregate`): per scenario the counts
by reason and by formation, the selected services' energy total and Fixed's choice, computed in
ONE call of the Rust core without any per-service array.

The energy total's summation order is fixed (so it does not depend on the thread count): the
services are cut into chunks of :data:`AGGREGATE_CHUNK`, each chunk's selected energies are added
left to right from 0.0, then the chunk sums left to right. :func:`ordered_energy_sum` is that
order in numpy; numpy's own ``energy_j[selected].sum()`` (pairwise) differs by rounding only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._input import as_codes, as_float64, check_choice, check_parallel_threshold, check_threads
from ..energy.formation import FormationTable
from ..energy.model import AGGREGATE_CHUNK, DEFAULT_PARALLEL_THRESHOLD, MODES, OBJECTIVES, EnergyModel, Mode, Objective
from ..energy.swarm import Swarm
from ..errors import InputError
from ..skyway import Skyway
from ..wind.scaling import Scaling
from ..wind.service import ServiceWind
from .selector import model_for

__all__ = ["AGGREGATE_CHUNK", "SelectionAggregate", "aggregate", "ordered_energy_sum"]

def ordered_energy_sum(energy_j: np.ndarray, selected: np.ndarray) -> float:
    """The selected services' energy total in the aggregate's summation order (see the module
    docs): equal, bit for bit, to :attr:`SelectionAggregate.selected_energy_j`."""
    e = np.where(np.asarray(selected, dtype=bool), np.asarray(energy_j, dtype=np.float64), 0.0)
    if e.size == 0:
        return 0.0
    pad = (-e.size) % AGGREGATE_CHUNK
    chunks = np.concatenate([e, np.zeros(pad)]).reshape(-1, AGGREGATE_CHUNK)
    sums = np.cumsum(chunks, axis=1)[:, -1]  # left to right within each chunk
    return float(np.cumsum(sums)[-1])  # then the chunk sums left to right


@dataclass(frozen=True, eq=False)
class SelectionAggregate:
    """Per-scenario aggregates of a selection (one row per wind scenario).

    Attributes:
        reason_count: (S, 3) int64, services by :class:`~sdaas_fast.selection.Reason` (ok,
            battery, unsafe wind); ``reason_count[:, 0]`` is the number selected.
        formation_count: (S, F) int64, services with safe wind by the formation chosen for them
            (``np.bincount(result.formation[result.formation >= 0], minlength=F)``).
        selected_formation_count: (S, F) int64, selected services by formation.
        selected_energy_j: (S,) float64, energy of the selected services (J), in the documented
            summation order (:func:`ordered_energy_sum`).
        worst_fraction_max: (S,) float64, the largest ``worst_fraction`` of a selected service
            (``result.worst_fraction[result.selected].max()``); NaN when none is selected. None
            unless asked for (``aggregate(..., extremes=True)``).
        min_reserve_min_j: (S,) float64, the least ``min_reserve_j`` of a selected service (J);
            NaN when none is selected. None unless asked for.
        fixed_formation, fixed_wind_speed, fixed_wind_dir, fixed_length_m: (S,) Fixed's choice
            and the averaged wind it was chosen from, per scenario; None for Adaptive.
    """

    n_services: int
    mode: Mode
    objective: Objective
    wind_scaling: Scaling
    formations: tuple[str, ...]
    reason_count: np.ndarray
    formation_count: np.ndarray
    selected_formation_count: np.ndarray
    selected_energy_j: np.ndarray
    fixed_formation: np.ndarray | None = None
    fixed_wind_speed: np.ndarray | None = None
    fixed_wind_dir: np.ndarray | None = None
    fixed_length_m: np.ndarray | None = None
    worst_fraction_max: np.ndarray | None = None
    min_reserve_min_j: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.reason_count.shape[0])

    @property
    def n_selected(self) -> np.ndarray:
        """(S,) selected services per scenario."""
        out: np.ndarray = self.reason_count[:, 0]
        return out

    def __repr__(self) -> str:
        return (f"SelectionAggregate(mode={self.mode!r}, objective={self.objective!r}, scenarios={len(self)}, "
                f"n_services={self.n_services})")


def _winds_2d(winds: Any, n: int, m: EnergyModel) -> tuple[np.ndarray, np.ndarray]:
    """``winds`` as (S, n) float64 speeds and int64 codes: a pair of (S, n) arrays, or a sequence
    of :class:`ServiceWind` (their selection speed and codes)."""
    if isinstance(winds, Sequence) and all(isinstance(w, ServiceWind) for w in winds) and len(winds) > 0:
        speed = np.empty((len(winds), n))
        codes = np.empty((len(winds), n), dtype=np.int64)
        for i, w in enumerate(winds):
            if len(w) != n:
                raise InputError(f"winds[{i}]: has {len(w)} services, the skyway {n}", arg="winds")
            speed[i] = w.select_speed_mps
            codes[i] = w.codes_for(m.table)
        return speed, codes
    if not isinstance(winds, (tuple, list)) or len(winds) != 2:
        raise TypeError("winds: expected (wind_speed, wind_dir) arrays of shape (scenarios, services), "
                        "or a sequence of ServiceWind")
    out = []
    for name, x in (("wind_speed", winds[0]), ("wind_dir", winds[1])):
        try:
            a = np.asarray(x)
        except Exception as e:  # ragged lists and the like
            raise TypeError(f"{name}: cannot be read as an array ({e})") from None
        if a.ndim != 2 or a.shape[1] != n:
            raise InputError(f"{name}: expected shape (scenarios, {n}), got {a.shape}", arg=name)
        out.append(a)
    s = out[0].shape[0]
    if out[1].shape[0] != s:
        raise InputError(f"wind_dir: has {out[1].shape[0]} scenarios, wind_speed {s}", arg="wind_dir")
    speed = as_float64("wind_speed", out[0].reshape(-1)).reshape(s, n)
    codes = as_codes("wind_dir", out[1].reshape(-1), m.table.directions).reshape(s, n)
    return speed, codes


def aggregate(
    skyway_or_lengths: Any,
    winds: Any,
    *,
    mode: Mode = "adaptive",
    objective: Objective = "energy",
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    wind_scaling: Scaling = "paper",
    model: EnergyModel | None = None,
    parallel_threshold: int = DEFAULT_PARALLEL_THRESHOLD,
    threads: int | None = None,
    extremes: bool = False,
) -> SelectionAggregate:
    """The per-scenario aggregates of :func:`~sdaas_fast.select` for S wind scenarios over one
    set of services, in one call (rayon over scenarios x chunks, GIL released, Ctrl-C stops it).

    Args:
        skyway_or_lengths: a :class:`~sdaas_fast.Skyway` (its service lengths) or 1-D lengths (m).
        winds: ``(wind_speed, wind_dir)``, arrays of shape (S, n) (speeds m/s as passed to
            ``select``, direction codes or names), or a sequence of S
            :class:`~sdaas_fast.wind.ServiceWind` (each as ``select(sky.with_wind(w))`` uses it).
        mode, objective, swarm, table, wind_scaling, model, threads: as for ``select``.
        parallel_threshold: run in parallel from this many values (scenarios x services) on.
        extremes: also the selected services' largest worst fraction and least reserve per
            scenario (``worst_fraction_max``, ``min_reserve_min_j``; about 15 % more time).

    Returns:
        A :class:`SelectionAggregate`: the counts equal those of the per-service results, the
        energy totals equal :func:`ordered_energy_sum` of them bit for bit. A bad value raises
        InputError with the index into the flattened (row-major) wind arrays.
    """
    check_choice("mode", mode, MODES)
    check_choice("objective", objective, OBJECTIVES)
    m = model_for(model, swarm, table, wind_scaling)
    lengths = skyway_or_lengths.length_m if isinstance(skyway_or_lengths, Skyway) else skyway_or_lengths
    length = as_float64("length_m", lengths)
    speed, codes = _winds_2d(winds, len(length), m)
    check_parallel_threshold(parallel_threshold)
    check_threads(threads)
    if not isinstance(extremes, bool):
        raise TypeError(f"extremes: expected a bool, got {type(extremes).__name__}")
    a = m.select_aggregate(length, speed, codes, mode, objective, int(parallel_threshold), threads, extremes)
    return SelectionAggregate(
        n_services=len(length), mode=mode, objective=objective, wind_scaling=m.wind_scaling,
        formations=m.table.formations, reason_count=a["reason_count"], formation_count=a["formation_count"],
        selected_formation_count=a["selected_formation_count"], selected_energy_j=a["selected_energy_j"],
        worst_fraction_max=a.get("worst_fraction_max"), min_reserve_min_j=a.get("min_reserve_min_j"),
        fixed_formation=a.get("fixed_formation"), fixed_wind_speed=a.get("fixed_wind_speed"),
        fixed_wind_dir=a.get("fixed_wind_dir"), fixed_length_m=a.get("fixed_length_m"),
    )
