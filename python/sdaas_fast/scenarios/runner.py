"""``sdaas_fast.sweep``: a grid of scenarios run locally on threads or on a Dask cluster, one row
per scenario, as a pandas DataFrame (the ``distributed`` extra brings pandas and pyarrow)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_path
from .._executor import (
    DEFAULT_RETRIES,
    auto_chunk_size,
    check_chunk_size,
    check_client,
    chunks,
    host_threads,
    map_ordered,
    task_threads,
)
from ..energy.formation import FormationTable
from ..energy.model import EnergyModel
from ..errors import InputError
from ..routing.defaults import DEFAULT_MAX_LABELS
from ..routing.planner import Planner
from ..skyway import Skyway
from ..wind.service import ServiceWind
from .grid import WIND_KINDS, Grid, Scenario, build_grid, make_wind
from .rows import batch_row, selection_rows

__all__ = ["pandas", "run_chunk", "sweep", "write_table"]

_HINT = "pip install 'sdaas-fast[distributed]'"


def pandas() -> Any:
    """The ``pandas`` module, or an ImportError with the install hint."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError(f"sweep: the rows are a pandas DataFrame; install pandas: {_HINT}") from None
    return pd


def run_chunk(grid: Grid, scenarios: Sequence[Scenario], threads: int | None = None) -> list[dict[str, Any]]:
    """The result columns of each scenario, in order (the same on any machine and executor)."""
    sky = grid.skyway
    models: dict[tuple[str, str], EnergyModel] = {}
    winds: dict[int, ServiceWind | None] = {}
    groups: dict[tuple[str, str, str, str], list[Scenario]] = {}
    for sc in scenarios:
        winds[sc.index] = make_wind(sky, sc.wind, sc.seed, grid.own_wind)
        mkey = (sc.swarm.token(), sc.wind_scaling)
        if mkey not in models:
            models[mkey] = EnergyModel(grid.table, sc.swarm, sc.wind_scaling)  # type: ignore[arg-type]
        groups.setdefault((*mkey, sc.mode, sc.objective), []).append(sc)
    rows: dict[int, dict[str, Any]] = {}
    for (tok, scaling, mode, objective), group in groups.items():
        model = models[(tok, scaling)]
        for sc, row in zip(group, selection_rows(sky, model, mode, objective,  # type: ignore[arg-type]
                                                 [winds[s.index] for s in group], threads), strict=True):
            rows[sc.index] = row
    if grid.routing:
        assert grid.src is not None and grid.tgt is not None
        pairs = np.stack([grid.src, grid.tgt], axis=1)
        for sc in scenarios:
            planner = Planner(sky, model=models[(sc.swarm.token(), sc.wind_scaling)], mode=sc.mode,  # type: ignore[arg-type]
                              stations=grid.stations, wind=winds[sc.index],
                              formation_objective=sc.objective, max_labels=grid.max_labels)  # type: ignore[arg-type]
            b = planner.route_many(pairs, by_index=True, full=False, objective=grid.route_objective,  # type: ignore[arg-type]
                                   method=grid.route_method, threads=threads)  # type: ignore[arg-type]
            rows[sc.index].update(batch_row(b))
    return [rows[sc.index] for sc in scenarios]


def _task(grid: Grid, item: tuple[Any, ...]) -> list[dict[str, Any]]:
    """One chunk of scenarios on a Dask worker."""
    scenarios, threads, by_host = item
    return run_chunk(grid, scenarios, threads if threads is not None else task_threads(by_host))


def _param_columns(grid: Grid) -> list[str]:
    cols = ["scenario", "network", "wind_kind"]
    present = {k for sc in grid.scenarios for k in sc.wind if k != "kind"}
    for kind in WIND_KINDS.values():
        cols += [f"wind_{k}" for k in kind if k in present and f"wind_{k}" not in cols]
    cols += ["seed", "swarm", "swarm_n_drones", "swarm_speed_mps", "swarm_payload_kg", "swarm_battery_level_min",
             "swarm_reserve_max", "mode", "objective", "wind_scaling"]
    if grid.routing:
        cols += ["route_objective", "route_method", "route_stations"]
    return cols


def write_table(df: Any, out: str | os.PathLike[str]) -> Path:
    """Writes a DataFrame to ``.parquet`` or ``.csv`` atomically (a temporary file beside it,
    then ``os.replace``)."""
    p = Path(out)
    suffix = p.suffix.lower()
    if suffix not in (".parquet", ".csv"):
        raise InputError(f"out: expected a .parquet or .csv path, got {p.name!r}", arg="out")
    with atomic_path(p) as tmp:
        if suffix == ".parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
    return p


def sweep(
    skyway: Skyway,
    *,
    seeds: Sequence[int] = (0,),
    swarms: Sequence[Any] = (None,),
    modes: Sequence[str] = ("adaptive",),
    objectives: Sequence[str] = ("energy",),
    wind: Sequence[Any] = ({"kind": "paper"},),
    wind_scalings: Sequence[str] = ("paper",),
    table: FormationTable | None = None,
    requests: Any = None,
    requests_seed: int = 0,
    stations: Any = None,
    route_objective: str = "time",
    route_method: str = "exact",
    max_labels: int = DEFAULT_MAX_LABELS,
    client: Any = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    retries: int = DEFAULT_RETRIES,
    out: str | os.PathLike[str] | None = None,
    progress: bool | Callable[[int], None] = False,
) -> Any:
    """A grid of scenarios, one row per scenario, as a pandas DataFrame.

    The grid is the cartesian product of ``wind`` x ``seeds`` x ``swarms`` x ``modes`` x
    ``objectives`` x ``wind_scalings`` (in that order, the last varying fastest; the forms of
    each axis are in :mod:`sdaas_fast.scenarios.grid`): for example
    ``wind=[{"kind": "paper"}, {"kind": "field", "speed_mps": 8, "from_bearing_deg": 270}]``,
    ``swarms=[sf.Swarm(), {"name": "loaded", "payload_kg": 0.5}]``. With ``requests`` (an
    integer N of seeded random pairs, or node-id pairs) it is a routing sweep: each scenario
    also routes the requests with its wind, swarm, mode and formation objective, over
    ``stations``, for ``route_objective`` with ``route_method``.

    Each row holds the scenario's parameters (``scenario``, ``network``, ``wind_kind``,
    ``wind_<param>``, ``seed``, ``swarm`` and its ``swarm_*`` numbers, ``mode``, ``objective``,
    ``wind_scaling``), counts by reason (``services``, ``selected``, ``battery``,
    ``unsafe_wind``) and by formation of the selected services (``formation_<name>``), energy
    (``energy_total_j`` over the selected services, ``energy_mean_j``, ``worst_fraction_max``,
    ``min_reserve_min_j``), the mean ambient wind (``wind_mean_mps``), Fixed's choice
    (``fixed_formation``, ``fixed_wind_speed_mps``, ``fixed_wind_dir``; empty for Adaptive) and,
    for a routing sweep, ``route_requests``, ``route_served``, ``route_served_share``,
    ``route_time_mean_s`` / ``_median_s`` / ``_p90_s`` (over the served requests),
    ``route_stops_mean``, ``route_energy_mean_j``, ``route_optimal`` (proven optimal),
    ``route_labels`` and counts by status (``route_unreachable``, ``route_battery``,
    ``route_label_limit``).

    Everything is seeded: the rows are the same whatever the executor. The whole grid is
    checked first: a bad scenario (an unknown mode, a negative wind speed, a swarm of the wrong
    size) is an :class:`~sdaas_fast.InputError` naming it (``.index`` is its index), raised
    before any work.

    Args:
        skyway: the network; its own wind is used by the ``{"kind": "skyway"}`` wind spec only.
        table: the formation table of every scenario (default: the paper's).
        client: a ``distributed.Client``: the scenarios run on the Dask cluster in chunks of
            ``chunk_size`` (default about 4 chunks per worker thread), the skyway sent once to
            every worker. A chunk that raises is re-run up to ``retries`` times; one on a worker
            that dies goes to another worker. Without a client the chunks run on ``workers``
            local threads (default: the cores), chunk size 1.
        out: also write the rows to this ``.parquet`` or ``.csv`` path, atomically.
        progress: show a progress bar (tqdm, on stderr), or call ``progress(k)`` as k more
            scenarios finish.
    """
    pd = pandas()
    grid = build_grid(skyway, seeds=seeds, swarms=swarms, modes=modes, objectives=objectives, wind=wind,
                      wind_scalings=wind_scalings, table=table, requests=requests, requests_seed=requests_seed,
                      stations=stations, route_objective=route_objective, route_method=route_method,
                      max_labels=max_labels)
    size = check_chunk_size(chunk_size)
    if workers is not None:
        if client is not None:
            raise InputError("workers: give either client= (a Dask cluster) or workers= (local threads), not both",
                             arg="workers")
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise InputError(f"workers: expected an integer >= 1 or None, got {workers!r}", arg="workers")
    if out is not None and Path(out).suffix.lower() not in (".parquet", ".csv"):
        raise InputError(f"out: expected a .parquet or .csv path, got {Path(out).name!r}", arg="out")
    n = len(grid.scenarios)
    bar = None
    tick: Callable[[int], None] | None
    if progress is True:
        import sys

        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

        bar = tqdm(total=n, desc="sweep", unit="scenario", file=sys.stderr, leave=False)
        tick = bar.update
    elif callable(progress):
        tick = progress
    else:
        tick = None
    try:
        if client is not None:
            check_client(client)
            size = size or auto_chunk_size(n, client)
            parts = chunks(n, size)
            by_host = host_threads(client)
            items = [(grid.scenarios[c], None, by_host) for c in parts]
            done = map_ordered(client, _task, grid.context(), items, retries=retries, label="sdaas-sweep",
                               progress=None if tick is None else (lambda k: tick(len(items[k][0]))))
        else:
            done = _run_local(grid, size or 1, workers, tick)
    finally:
        if bar is not None:
            bar.close()
    results = [r for part in done for r in part]
    stations_label = None if grid.stations is None else f"{grid.stations.n_stations} stations"
    records = []
    for sc, res in zip(grid.scenarios, results, strict=True):
        rec = sc.params()
        rec["network"] = grid.skyway.name
        if grid.routing:
            rec.update(route_objective=grid.route_objective, route_method=grid.route_method,
                       route_stations=stations_label)
        records.append((rec, res))
    pcols = _param_columns(grid)
    rcols: list[str] = []
    for _, res in records:
        rcols += [k for k in res if k not in rcols]
    df = pd.DataFrame([{**rec, **res} for rec, res in records], columns=pcols + rcols)
    if out is not None:
        write_table(df, out)
    return df


def _run_local(grid: Grid, size: int, workers: int | None, tick: Callable[[int], None] | None) -> list[list[dict[str, Any]]]:
    parts = chunks(len(grid.scenarios), size)
    n_workers = max(1, min(workers or (os.cpu_count() or 1), len(parts)))
    # the Rust calls of all threads share the core's one global pool (all cores): a pool of
    # cores // workers threads each would be one shared pool too (the core caches pools by size)
    threads = None
    ctx = grid.context()
    if n_workers == 1:
        out = []
        for c in parts:
            out.append(run_chunk(ctx, grid.scenarios[c], threads))
            if tick is not None:
                tick(c.stop - c.start)
        return out
    with ThreadPoolExecutor(max_workers=n_workers, thread_name_prefix="sdaas-sweep") as pool:
        futures = {pool.submit(run_chunk, ctx, grid.scenarios[c], threads): k for k, c in enumerate(parts)}
        results: list[Any] = [None] * len(parts)
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_EXCEPTION)
                for f in finished:
                    k = futures[f]
                    results[k] = f.result()  # the first error ends the sweep
                    if tick is not None:
                        tick(parts[k].stop - parts[k].start)
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        return results
