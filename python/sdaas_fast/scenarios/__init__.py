"""Scenario sweeps: a grid of wind, seeds, swarms, modes, objectives and wind scalings (and a
request set for routing sweeps), run locally on threads or on a Dask cluster, one row per
scenario (:func:`sweep`; the grid's forms in :mod:`~sdaas_fast.scenarios.grid`; the rows in
:mod:`~sdaas_fast.scenarios.rows`; GRID.toml files in :mod:`~sdaas_fast.scenarios.gridfile`;
the figure in :mod:`~sdaas_fast.scenarios.figure`). pandas and Dask come with the
``distributed`` extra and are imported only when used."""

from __future__ import annotations

from .grid import WIND_KINDS, Grid, Scenario, build_grid, make_wind, random_requests
from .gridfile import load_grid, read_requests
from .runner import run_chunk, sweep, write_table

__all__ = ["WIND_KINDS", "Grid", "Scenario", "build_grid", "load_grid", "make_wind", "random_requests",
           "read_requests", "run_chunk", "sweep", "write_table"]
