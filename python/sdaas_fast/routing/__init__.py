"""Composition: delivery routes of a swarm with charging stops. Stations (:class:`Stations`), the
results (:class:`Route`, :class:`Stop`, :class:`RouteBatch`), the prepared :class:`Planner` and
the one-call :func:`compose` / :func:`compose_many`; :func:`charge_schedule` gives the node time
of a stop. The model: ``docs/compose.md``."""

from __future__ import annotations

from .defaults import (
    DEFAULT_CHARGE_POWER_W,
    DEFAULT_MAX_LABELS,
    DEFAULT_PADS,
    DEFAULT_ROTATION_MAX_LABELS,
    DEFAULT_STATION_GRAPH_MAX_ENTRIES,
    DEFAULT_STATION_SHARE,
    METHODS,
    ROUTE_OBJECTIVES,
    STATUS,
    Method,
    RouteObjective,
)
from .planner import Planner, cached_planner, clear_planner_cache, compose, compose_many, planner_cache_info
from .route import Route, RouteBatch, Stop
from .schedule import charge_schedule
from .stations import Stations

__all__ = [
    "DEFAULT_CHARGE_POWER_W",
    "DEFAULT_MAX_LABELS",
    "DEFAULT_PADS",
    "DEFAULT_ROTATION_MAX_LABELS",
    "DEFAULT_STATION_GRAPH_MAX_ENTRIES",
    "DEFAULT_STATION_SHARE",
    "METHODS",
    "ROUTE_OBJECTIVES",
    "STATUS",
    "Method",
    "Planner",
    "Route",
    "RouteBatch",
    "RouteObjective",
    "Stations",
    "Stop",
    "charge_schedule",
    "cached_planner",
    "clear_planner_cache",
    "compose",
    "compose_many",
    "planner_cache_info",
]
