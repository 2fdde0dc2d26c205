"""Types of the values that cross the boundary to the compiled core ``sdaas_fast._core``.

The dicts its functions return (``TypedDict``s) and the ``Literal`` options they take. Imports
nothing from the package, so every layer may import it.
"""

from __future__ import annotations

from typing import Literal, NotRequired, TypedDict

import numpy as np
import numpy.typing as npt

__all__ = [
    "Mode",
    "Objective",
    "Assignment",
    "WindScaling",
    "RouteObjective",
    "Method",
    "OutputName",
    "SelectionArrays",
    "FixedItems",
    "AggregateArrays",
    "StopArrays",
    "RouteArrays",
    "RouteBatchArrays",
    "ComposerServices",
]

Mode = Literal["adaptive", "fixed"]
"""Selection mode: per service the best formation (Adaptive) or one for all (Fixed)."""
Objective = Literal["energy", "reserve"]
"""What picks a formation: least swarm energy, or largest worst-drone reserve."""
Assignment = Literal["fixed", "best"]
"""Who flies where: drone i in position i (the paper), or per service the bottleneck assignment."""
WindScaling = Literal["paper", "quadratic"]
"""How the aerodynamic power scales with wind speed."""
RouteObjective = Literal["time", "energy"]
"""What a route minimises."""
Method = Literal["exact", "dijkstra_check", "dijkstra_node_time"]
"""How a route is found: the exact search or one of the two baselines."""
OutputName = Literal["selected", "formation", "energy_j", "reason", "worst_fraction", "min_reserve_j"]
"""A per-service output of the selection (``select(..., outputs=...)``)."""


class SelectionArrays(TypedDict):
    """``EnergyModel.select``: one entry per service; the ``fixed_*`` keys only for Fixed."""

    selected: npt.NDArray[np.bool_]
    formation: npt.NDArray[np.int8]
    energy_j: npt.NDArray[np.float64]
    reason: npt.NDArray[np.uint8]
    worst_fraction: npt.NDArray[np.float64]
    min_reserve_j: npt.NDArray[np.float64]
    drone_energy_j: NotRequired[npt.NDArray[np.float64]]
    assignment: NotRequired[npt.NDArray[np.int8]]
    fixed_formation: NotRequired[int]
    fixed_wind_speed: NotRequired[float]
    fixed_wind_dir: NotRequired[int]
    fixed_length_m: NotRequired[float]


class FixedItems(TypedDict):
    """``EnergyModel.select_into``: Fixed's choice (the keys only for Fixed)."""

    fixed_formation: NotRequired[int]
    fixed_wind_speed: NotRequired[float]
    fixed_wind_dir: NotRequired[int]
    fixed_length_m: NotRequired[float]


class AggregateArrays(TypedDict):
    """``EnergyModel.select_aggregate``: one row per wind scenario; the ``fixed_*`` keys only for
    Fixed."""

    reason_count: npt.NDArray[np.int64]
    formation_count: npt.NDArray[np.int64]
    selected_formation_count: npt.NDArray[np.int64]
    selected_energy_j: npt.NDArray[np.float64]
    worst_fraction_max: NotRequired[npt.NDArray[np.float64]]
    min_reserve_min_j: NotRequired[npt.NDArray[np.float64]]
    fixed_formation: NotRequired[npt.NDArray[np.int64]]
    fixed_wind_speed: NotRequired[npt.NDArray[np.float64]]
    fixed_wind_dir: NotRequired[npt.NDArray[np.int64]]
    fixed_length_m: NotRequired[npt.NDArray[np.float64]]


class StopArrays(TypedDict):
    """A charging stop of a route."""

    position: int
    charge_s: float
    wait_s: float
    pad: npt.NDArray[np.int32]
    start_s: npt.NDArray[np.float64]
    job_s: npt.NDArray[np.float64]
    exact: bool
    lower_bound_s: float
    """A lower bound of the optimal node time (s); equals ``charge_s + wait_s`` when ``exact``."""


class RouteArrays(TypedDict):
    """``Composer.route``: one route (node and service indices)."""

    status: int
    optimal: bool
    nodes: npt.NDArray[np.int64]
    services: npt.NDArray[np.int64]
    formation: npt.NDArray[np.int8]
    energy_j: npt.NDArray[np.float64]
    travel_s: npt.NDArray[np.float64]
    battery_j: npt.NDArray[np.float64]
    start_battery_j: npt.NDArray[np.float64]
    assignment: npt.NDArray[np.int8] | None
    """With rotation in flight: the position each drone flew on each hop (hops x drones)."""
    stops: list[StopArrays]
    total_time_s: float
    total_energy_j: float
    travel_time_s: float
    node_time_s: float
    rotation_time_s: float
    labels: int
    lower_bound: float
    """A proven lower bound of the optimum in the objective (s or J); NaN without one."""
    elapsed_s: float
    """Wall-clock time of the query in the core (s)."""


class RouteBatchArrays(TypedDict):
    """``Composer.route_many``: one entry per request; ``routes`` only when ``full``."""

    status: npt.NDArray[np.uint8]
    total_time_s: npt.NDArray[np.float64]
    total_energy_j: npt.NDArray[np.float64]
    travel_time_s: npt.NDArray[np.float64]
    node_time_s: npt.NDArray[np.float64]
    rotation_time_s: npt.NDArray[np.float64]
    n_stops: npt.NDArray[np.int64]
    n_hops: npt.NDArray[np.int64]
    labels: npt.NDArray[np.int64]
    optimal: npt.NDArray[np.bool_]
    lower_bound: npt.NDArray[np.float64]
    elapsed_s: npt.NDArray[np.float64]
    routes: NotRequired[list[RouteArrays]]


class ComposerServices(TypedDict):
    """``Composer.services``: one entry per service."""

    formation: npt.NDArray[np.int8]
    energy_j: npt.NDArray[np.float64]
    travel_s: npt.NDArray[np.float64]
    safe: npt.NDArray[np.bool_]
    flyable: npt.NDArray[np.bool_]
    drone_energy_j: npt.NDArray[np.float64]
