"""The aggregate-only selection by its definition: run a per-service selection (the numpy
:mod:`~sdaas_fast.reference.vectorized` version, or the literal :func:`~sdaas_fast.reference.select`)
for each wind scenario and aggregate its arrays. The oracle of :func:`sdaas_fast.selection.aggregate`."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..energy.formation import FormationTable
from ..energy.model import Mode, Objective
from ..energy.swarm import Swarm
from ..selection.result import SelectionResult
from ..selection.scenarios import SelectionAggregate, ordered_energy_sum
from ..wind.scaling import Scaling
from . import vectorized
from .selection import select as literal_select

__all__ = ["aggregate", "aggregate_results"]


def aggregate_results(results: list[SelectionResult], n_formations: int) -> dict[str, np.ndarray]:
    """The aggregates of per-service results, one row per result: counts by reason, by formation
    (safe wind) and by formation (selected), the selected energy in the documented order, and the
    selected services' largest worst fraction and least reserve (NaN when none is selected)."""
    s = len(results)
    reason = np.zeros((s, 3), dtype=np.int64)
    form = np.zeros((s, n_formations), dtype=np.int64)
    sel_form = np.zeros((s, n_formations), dtype=np.int64)
    energy = np.zeros(s)
    worst, least = np.full(s, np.nan), np.full(s, np.nan)
    for i, r in enumerate(results):
        reason[i] = np.bincount(r.reason, minlength=3)
        form[i] = np.bincount(r.formation[r.formation >= 0], minlength=n_formations)
        sel_form[i] = np.bincount(r.formation[r.selected], minlength=n_formations)
        energy[i] = ordered_energy_sum(r.energy_j, r.selected)
        if r.selected.any():
            worst[i] = r.worst_fraction[r.selected].max()
            least[i] = r.min_reserve_j[r.selected].min()
    return {"reason_count": reason, "formation_count": form, "selected_formation_count": sel_form,
            "selected_energy_j": energy, "worst_fraction_max": worst, "min_reserve_min_j": least}


def aggregate(
    length_m: Any,
    wind_speed: Any,
    wind_dir: Any,
    *,
    mode: Mode = "adaptive",
    objective: Objective = "energy",
    swarm: Swarm | None = None,
    table: FormationTable | None = None,
    wind_scaling: Scaling = "paper",
    impl: Literal["vectorized", "literal"] = "vectorized",
) -> SelectionAggregate:
    """One per-service selection per row of the (S, n) winds, aggregated (slow on purpose)."""
    table = FormationTable.paper() if table is None else table
    run = vectorized.select if impl == "vectorized" else literal_select
    speed, codes = np.asarray(wind_speed), np.asarray(wind_dir)
    results = [run(length_m, speed[i], codes[i], mode=mode, objective=objective, swarm=swarm, table=table,
                   wind_scaling=wind_scaling) for i in range(speed.shape[0])]
    a = aggregate_results(results, len(table.formations))
    fixed: dict[str, Any] = {}
    if mode == "fixed":
        fixed = {
            "fixed_formation": np.array([r.fixed_formation for r in results], dtype=np.int64),
            "fixed_wind_speed": np.array([r.fixed_wind_speed for r in results], dtype=np.float64),
            "fixed_wind_dir": np.array([r.fixed_wind_dir for r in results], dtype=np.int64),
            "fixed_length_m": np.array([r.fixed_length_m for r in results], dtype=np.float64),
        }
    return SelectionAggregate(n_services=len(np.asarray(length_m)), mode=mode, objective=objective,
                              wind_scaling=wind_scaling, formations=table.formations, **a, **fixed)
