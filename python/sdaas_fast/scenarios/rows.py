"""One row per scenario: what a scenario's selection and routing come to, as plain numbers.

:func:`selection_rows` is the one place a sweep runs selections. It takes every wind of one
(skyway, energy model, mode, objective) group at once and returns only the aggregates, from
:func:`sdaas_fast.selection.aggregate` (one Rust call per batch of winds, no per-service
arrays). Its energy total is the aggregate's, in the documented summation order
(:func:`~sdaas_fast.selection.ordered_energy_sum` of a per-service result, bit for bit; numpy's
pairwise ``energy_j[selected].sum()`` agrees to 1e-12 relative).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..energy.model import EnergyModel, Mode, Objective
from ..routing.defaults import STATUS
from ..routing.route import RouteBatch
from ..selection.result import SelectionResult
from ..selection.scenarios import SelectionAggregate, aggregate
from ..skyway import Skyway
from ..wind.service import ServiceWind

__all__ = ["SELECTION_COLUMNS", "batch_row", "selection_row", "selection_rows"]

SELECTION_COLUMNS = ("services", "selected", "battery", "unsafe_wind", "energy_total_j", "energy_mean_j",
                     "worst_fraction_max", "min_reserve_min_j", "wind_mean_mps", "fixed_formation",
                     "fixed_wind_speed_mps", "fixed_wind_dir")
"""The selection columns of a sweep row, before the ``formation_<name>`` counts."""


def selection_row(res: SelectionResult, wind: ServiceWind | None) -> dict[str, Any]:
    """Counts by reason and by formation (of the selected services), energy totals over the
    selected services, and Fixed's choice (formation, averaged wind speed and direction)."""
    c = res.counts()
    sel = res.selected
    n_sel = int(c["selected"])
    e = res.energy_j[sel]
    row: dict[str, Any] = {
        "services": int(c["total"]), "selected": n_sel, "battery": int(c["battery"]), "unsafe_wind": int(c["unsafe wind"]),
        "energy_total_j": float(e.sum()), "energy_mean_j": float(e.mean()) if n_sel else float("nan"),
        "worst_fraction_max": float(res.worst_fraction[sel].max()) if n_sel else float("nan"),
        "min_reserve_min_j": float(res.min_reserve_j[sel].min()) if n_sel else float("nan"),
        "wind_mean_mps": float(wind.speed_mps.mean()) if wind is not None and len(wind) else 0.0,
        "fixed_formation": res.fixed_formation_name,
        "fixed_wind_speed_mps": float("nan") if res.fixed_wind_speed is None else float(res.fixed_wind_speed),
        "fixed_wind_dir": (None if res.fixed_wind_dir is None or res.fixed_wind_dir < 0
                           else res.directions[int(res.fixed_wind_dir)]),
    }
    counts = np.bincount(res.formation[sel].astype(np.int64), minlength=len(res.formations)) if n_sel else \
        np.zeros(len(res.formations), dtype=np.int64)
    for name, k in zip(res.formations, counts.tolist(), strict=True):
        row[f"formation_{name}"] = int(k)
    return row


def selection_rows(sky: Skyway, model: EnergyModel, mode: Mode, objective: Objective,
                   winds: Sequence[ServiceWind | None], threads: int | None = None) -> list[dict[str, Any]]:
    """The row of each wind over one skyway and model (None: calm), as :func:`selection_row`
    gives it from a per-service result (but for the energy total's summation order, see the
    module docs): :func:`~sdaas_fast.selection.aggregate` over batches of
    :data:`ROWS_BATCH` winds."""
    n = sky.n_services
    out: list[dict[str, Any]] = []
    for b0 in range(0, len(winds), ROWS_BATCH):
        batch = winds[b0:b0 + ROWS_BATCH]
        speed = np.zeros((len(batch), n))
        codes = np.zeros((len(batch), n), dtype=np.int64)
        for i, w in enumerate(batch):
            if w is not None:  # as select(sky.with_wind(w)) reads it
                speed[i] = w.select_speed_mps
                codes[i] = w.codes_for(model.table)
        a = aggregate(sky.length_m, (speed, codes), mode=mode, objective=objective, model=model, threads=threads,
                      extremes=True)
        out.extend(_aggregate_row(a, i, w, model) for i, w in enumerate(batch))
    return out


ROWS_BATCH = 32
"""Winds per :func:`~sdaas_fast.selection.aggregate` call of :func:`selection_rows` (bounds its
input arrays: 16 bytes per service and wind)."""


def _aggregate_row(a: SelectionAggregate, i: int, wind: ServiceWind | None, model: EnergyModel) -> dict[str, Any]:
    """Row ``i`` of an aggregate, with the columns of :func:`selection_row`."""
    reason = a.reason_count[i]
    n_sel = int(reason[0])
    worst, least = a.worst_fraction_max, a.min_reserve_min_j
    assert worst is not None and least is not None, "selection_rows asks for the extremes"
    total = float(a.selected_energy_j[i])
    fixed = None if a.fixed_formation is None else int(a.fixed_formation[i])
    fixed_dir = None if a.fixed_wind_dir is None else int(a.fixed_wind_dir[i])
    row: dict[str, Any] = {
        "services": a.n_services, "selected": n_sel, "battery": int(reason[1]), "unsafe_wind": int(reason[2]),
        "energy_total_j": total, "energy_mean_j": total / n_sel if n_sel else float("nan"),
        "worst_fraction_max": float(worst[i]), "min_reserve_min_j": float(least[i]),
        "wind_mean_mps": float(wind.speed_mps.mean()) if wind is not None and len(wind) else 0.0,
        "fixed_formation": None if fixed is None or fixed < 0 else a.formations[fixed],
        "fixed_wind_speed_mps": float("nan") if a.fixed_wind_speed is None else float(a.fixed_wind_speed[i]),
        "fixed_wind_dir": None if fixed_dir is None or fixed_dir < 0 else model.table.directions[fixed_dir],
    }
    for name, k in zip(a.formations, a.selected_formation_count[i].tolist(), strict=True):
        row[f"formation_{name}"] = int(k)
    return row


def batch_row(b: RouteBatch) -> dict[str, Any]:
    """Served share, delivery time statistics over the served requests (mean, median, p90, s),
    mean stops and energy, proven-optimal count, and counts by status."""
    ok = b.status == 0
    n = len(b)
    served = int(np.count_nonzero(ok))
    t = b.total_time_s[ok]
    counts = b.counts()
    row: dict[str, Any] = {
        "route_requests": n, "route_served": served, "route_served_share": served / n if n else float("nan"),
        "route_time_mean_s": float(t.mean()) if served else float("nan"),
        "route_time_median_s": float(np.median(t)) if served else float("nan"),
        "route_time_p90_s": float(np.percentile(t, 90)) if served else float("nan"),
        "route_stops_mean": float(b.n_stops[ok].mean()) if served else float("nan"),
        "route_energy_mean_j": float(b.total_energy_j[ok].mean()) if served else float("nan"),
        "route_optimal": int(np.count_nonzero(b.optimal[ok])),
        "route_labels": int(b.labels.sum()),
    }
    for name in STATUS[1:]:
        row[f"route_{name.replace(' ', '_')}"] = int(counts[name])
    return row

