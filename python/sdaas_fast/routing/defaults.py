"""Defaults and option values of composition (routing): station draws, charge power, the
search's label cap and memory budget, objectives, methods and status codes."""

from __future__ import annotations

from typing import Literal

__all__ = ["DEFAULT_CHARGE_POWER_W", "DEFAULT_MAX_LABELS", "DEFAULT_PADS", "DEFAULT_ROTATION_MAX_LABELS",
           "DEFAULT_STATION_GRAPH_MAX_ENTRIES",
           "DEFAULT_STATION_SHARE", "METHODS", "REASONS", "ROUTE_OBJECTIVES", "STATUS", "Method", "RouteObjective"]

DEFAULT_CHARGE_POWER_W = 100.0
"""Charge power per pad (W) where a station's power is unknown: the DJI Phantom 3 charger is
rated 100 W (a full 245 kJ battery then takes 2,451 s, about 41 min)."""
DEFAULT_PADS = 2
"""Pads per station in :meth:`Stations.random` (the follow-up papers' setting)."""
DEFAULT_STATION_SHARE = 0.1
"""Share of nodes that are stations in :meth:`Stations.random`."""
DEFAULT_MAX_LABELS = 4_000_000
"""Cap on the labels one query may create; beyond it the query stops with status 'label limit'."""
DEFAULT_ROTATION_MAX_LABELS = 2_000
"""Label budget of the search over every assignment when routing with rotation in flight
(``assignment="best"``): within it the route is proven optimal over every assignment, beyond it
the route is the better of the fixed assignment's and the bottleneck rotation's, with its proven
gap (docs/compose.md, "Rotation in flight")."""
DEFAULT_STATION_GRAPH_MAX_ENTRIES = 100_000_000
"""Memory budget of the station graph behind the exact search's stop-aware bounds, in (station,
node in reach) entries of about 20 bytes (so about 2 GB); Porto needs far less. Over it the
graph is not kept and the search runs with its other bounds (still exact, slower)."""
LOCAL_CHUNK = 16_384
"""Requests of one core call of a local ``Planner.route_many`` without ``chunk_size``: a batch up
to this size is one call, a larger one runs in chunks of it. A call holds its routes in Rust until
it ends, so the chunks bound that memory; each chunk's end waits for its slowest request, which
this size makes rare."""

RouteObjective = Literal["time", "energy"]
"""Route objective: least delivery time, or least flight energy."""
Method = Literal["exact", "dijkstra_check", "dijkstra_node_time"]
"""Route method: the exact search, or one of the two Dijkstra baselines."""

ROUTE_OBJECTIVES: tuple[RouteObjective, ...] = ("time", "energy")
METHODS: tuple[Method, ...] = ("exact", "dijkstra_check", "dijkstra_node_time")
STATUS = ("ok", "unreachable", "battery", "label limit", "time limit")
REASONS = (
    "",
    "unreachable: no path from source to target over services with safe wind (< 13.8 m/s)",
    "battery: paths exist, but on none of them can every drone stay above its reserve, "
    "even charging at the stations",
    "label limit: the search created more than max_labels labels and stopped; raise max_labels",
    "time limit: the search ran out of time_limit_s before it knew any route; raise time_limit_s",
)
