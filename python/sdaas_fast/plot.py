"""Maps with matplotlib (the ``plot`` extra): a selection coloured by formation, as
``sdaas reproduce`` draws it, and routes on the network with their charging stops.

    import sdaas_fast as sf
    from sdaas_fast import plot
    fig, ax = plot.routes(sky, batch, stations=st, path="routes.png")
    fig, ax = plot.selection(sky, sf.select(sky), path="selection.png")

Both return the matplotlib figure and axes; ``path`` writes the figure atomically.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError
from .experiments.plotting import pyplot, savefig
from .routing.route import Route, RouteBatch
from .routing.stations import Stations
from .selection.result import SelectionResult
from .skyway import Skyway

__all__ = ["FORMATION_COLOURS", "routes", "selection"]

FORMATION_COLOURS = {"column": "#1b9e77", "front": "#d95f02", "echelon": "#7570b3", "vee": "#e7298a",
                     "diamond": "#66a61e"}
"""Colours of the paper's formations (the same as ``sdaas reproduce``)."""

_ROUTE_COLOURS = ("#1f77b4", "#d62728", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#2ca02c")


def _xy(sky: Skyway) -> tuple[np.ndarray, np.ndarray, float]:
    if not sky.has_coordinates:
        raise InputError(f"{sky.name or 'skyway'}: a map needs node coordinates, and this network has none", arg="sky")
    k = math.cos(math.radians(float(np.mean(sky.lat))))
    return sky.lon * k, sky.lat, k


def _axes(ax: Any, figsize: tuple[float, float]) -> tuple[Any, Any]:
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    else:
        fig = ax.figure
    return fig, ax


def _network(ax: Any, sky: Skyway, x: np.ndarray, y: np.ndarray, colour: str = "#bbbbbb", width: float = 0.5) -> None:
    from matplotlib.collections import LineCollection

    a, b = sky.road_u, sky.road_v
    segs = np.stack([np.stack([x[a], y[a]], axis=1), np.stack([x[b], y[b]], axis=1)], axis=1)
    ax.add_collection(LineCollection(list(segs), colors=colour, linewidths=width, zorder=1))
    ax.set_xlim(float(x.min()), float(x.max()))
    ax.set_ylim(float(y.min()), float(y.max()))
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _finish(fig: Any, path: str | os.PathLike[str] | None, dpi: int) -> None:
    if path is not None:
        savefig(fig, path, dpi=dpi)


def routes(sky: Skyway, routes: Route | RouteBatch | Sequence[Route], *, stations: Stations | None = None,
           ax: Any = None, path: str | os.PathLike[str] | None = None, title: str | None = None,
           figsize: tuple[float, float] = (8.0, 8.0), dpi: int = 120) -> tuple[Any, Any]:
    """The network in grey, the stations (squares, sized by pads), and each feasible route as a
    coloured line from its source (circle) to its target (star), with its charging stops
    (triangles). Infeasible routes are listed in the legend. Returns (figure, axes)."""
    from matplotlib.lines import Line2D

    rs = [routes] if isinstance(routes, Route) else list(routes)
    for k, r in enumerate(rs):
        if not isinstance(r, Route):
            raise TypeError(f"routes[{k}]: expected a Route, got {type(r).__name__}")
    x, y, k_lon = _xy(sky)
    fig, ax = _axes(ax, figsize)
    _network(ax, sky, x, y)
    handles: list[Any] = []
    if stations is not None:
        on = np.flatnonzero(stations.pads > 0)
        if on.size:
            ax.scatter(x[on], y[on], s=12 + 10 * np.minimum(stations.pads[on], 5), marker="s", c="#444444",
                       zorder=3, label="station")
            handles.append(Line2D([0], [0], marker="s", color="#444444", lw=0, label=f"station ({on.size})"))
    for k, r in enumerate(rs):
        c = _ROUTE_COLOURS[k % len(_ROUTE_COLOURS)]
        if not r.feasible:
            handles.append(Line2D([0], [0], color=c, lw=2, ls=":", label=f"{r.source} -> {r.target}: {r.reason}"))
            continue
        rx, ry = r.lon * k_lon, r.lat
        ax.plot(rx, ry, color=c, lw=2.4, zorder=4, solid_capstyle="round")
        ax.scatter([rx[0]], [ry[0]], s=60, c=c, marker="o", edgecolors="black", zorder=5)
        ax.scatter([rx[-1]], [ry[-1]], s=120, c=c, marker="*", edgecolors="black", zorder=5)
        if r.stops:
            pos = [s.position for s in r.stops]
            ax.scatter(rx[pos], ry[pos], s=90, c="white", marker="^", edgecolors=c, linewidths=2, zorder=6)
        handles.append(Line2D([0], [0], color=c, lw=2.4,
                              label=f"{r.source} -> {r.target}: {r.total_time_s / 60:.1f} min, {len(r.stops)} stops"))
    if any(r.feasible and r.stops for r in rs):
        handles.append(Line2D([0], [0], marker="^", color="black", markerfacecolor="white", lw=0, label="charging stop"))
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(title if title is not None else f"{sky.name or 'skyway'}: {len(rs)} route{'s' if len(rs) != 1 else ''}",
                 fontsize=10)
    fig.tight_layout()
    _finish(fig, path, dpi)
    return fig, ax


def selection(sky: Skyway, result: SelectionResult, *, ax: Any = None, path: str | os.PathLike[str] | None = None,
              title: str | None = None, figsize: tuple[float, float] = (8.0, 8.0), dpi: int = 120) -> tuple[Any, Any]:
    """Each directed service drawn slightly to the right of its road, coloured by the formation
    it flies; services left out are black dashed lines. Returns (figure, axes)."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    if not isinstance(result, SelectionResult):
        raise TypeError(f"result: expected a SelectionResult, got {type(result).__name__}")
    if len(result) != sky.n_services:
        raise InputError(f"result: has {len(result)} services but the skyway has {sky.n_services}", arg="result")
    x, y, _ = _xy(sky)
    fig, ax = _axes(ax, figsize)
    x0, y0, x1, y1 = x[sky.u], y[sky.u], x[sky.v], y[sky.v]
    dx, dy = x1 - x0, y1 - y0
    norm = np.hypot(dx, dy)
    norm[norm == 0] = 1.0
    off = 6.0 / 111_000  # about 6 m
    ox, oy = dy / norm * off, -dx / norm * off
    segs = np.stack([np.stack([x0 + ox, y0 + oy], axis=1), np.stack([x1 + ox, y1 + oy], axis=1)], axis=1)
    colours = np.array([FORMATION_COLOURS.get(str(f), "#999999") for f in result.formation_names], dtype=object)
    ok = result.selected
    ax.add_collection(LineCollection(segs[ok], colors=list(colours[ok]), linewidths=0.7))
    if np.any(~ok):
        ax.add_collection(LineCollection(segs[~ok], colors="black", linewidths=1.4, linestyles="dashed"))
    ax.set_xlim(float(x.min()), float(x.max()))
    ax.set_ylim(float(y.min()), float(y.max()))
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    used = {str(f) for f in result.formation_names[ok]}
    handles = [Line2D([0], [0], color=c, lw=2, label=f) for f, c in FORMATION_COLOURS.items() if f in used]
    if np.any(~ok):
        handles.append(Line2D([0], [0], color="black", lw=2, ls="--", label="not selected"))
    ax.legend(handles=handles, loc="upper left", fontsize=8)
    ax.set_title(title if title is not None else
                 f"{sky.name or 'skyway'}, {result.mode}: {result.n_selected:,} of {len(result):,} services selected",
                 fontsize=10)
    fig.tight_layout()
    _finish(fig, path, dpi)
    return fig, ax
