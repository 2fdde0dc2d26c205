"""The service table: one row per directed service, with its wind and selection result."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..skyway import Skyway

if TYPE_CHECKING:  # pragma: no cover
    from ..selection.result import SelectionResult
    from ..wind.service import ServiceWind

__all__ = ["result_table"]


def result_table(sky: Skyway, result: SelectionResult | None = None, wind: ServiceWind | None = None, *,
                 coordinates: bool = True) -> dict[str, np.ndarray]:
    """One row per service: ids, geometry, wind (``wind``, default the skyway's) and the
    selection result (when given).

    Columns: service, u, v (node ids), road, length_m, heading_deg; with coordinates (and
    ``coordinates``): u_lat, u_lon, v_lat, v_lon (the endpoints, degrees) and mid_lat, mid_lon
    (:meth:`Skyway.service_midpoints`); with wind: wind_speed_mps,
    wind_dir, head_mps, cross_mps, drag_wind_mps (and wind_from_deg when known); with a result:
    selected, formation, energy_j, reason, worst_fraction, min_reserve_j.
    """
    if not isinstance(sky, Skyway):
        raise TypeError(f"sky: expected a Skyway, got {type(sky).__name__}")
    res = result
    if res is not None and not (hasattr(res, "selected") and hasattr(res, "formation")):  # a SelectionResult
        raise TypeError(f"result: expected a SelectionResult (from sdaas_fast.select) or None, got {type(res).__name__}")
    if res is not None and len(res) != sky.n_services:
        raise InputError(f"result: has {len(res)} services but the skyway has {sky.n_services}", arg="result")
    ids_u = sky.node_ids[sky.u]
    ids_v = sky.node_ids[sky.v]
    cols: dict[str, np.ndarray] = {
        "service": np.arange(sky.n_services, dtype=np.int64),
        "u": ids_u,
        "v": ids_v,
        "road": sky.road,
        "length_m": sky.length_m,
        "heading_deg": sky.heading_deg,
    }
    if coordinates and sky.has_coordinates:
        cols["u_lat"], cols["u_lon"] = sky.lat[sky.u], sky.lon[sky.u]
        cols["v_lat"], cols["v_lon"] = sky.lat[sky.v], sky.lon[sky.v]
        cols["mid_lat"], cols["mid_lon"] = sky.service_midpoints()
    if sky.highway is not None:
        cols["highway"] = sky.highway[sky.road]
    w = wind if wind is not None else sky.wind
    if w is not None:
        cols["wind_speed_mps"] = w.speed_mps
        if w.from_bearing_deg is not None:
            cols["wind_from_deg"] = w.from_bearing_deg
        cols["wind_dir"] = w.direction_names
        cols["head_mps"] = w.head_mps
        cols["cross_mps"] = w.cross_mps
        cols["drag_wind_mps"] = w.drag_speed_mps
    if res is not None:
        cols["selected"] = res.selected
        cols["formation"] = res.formation_names
        cols["energy_j"] = res.energy_j
        cols["reason"] = res.reason_labels
        cols["worst_fraction"] = res.worst_fraction
        cols["min_reserve_j"] = res.min_reserve_j
    return cols
