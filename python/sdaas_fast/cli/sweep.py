"""``sdaas sweep GRID.toml --out DIR``: a grid of scenarios, one row each, with a figure."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..scenarios import gridfile
from ..scenarios.figure import plot_sweep
from ..scenarios.grid import build_grid
from ..scenarios.runner import sweep, write_table
from .common import load_network
from .executor import EXECUTOR_HELP, executor, executor_args, progress_bar

__all__ = ["add_parser", "run"]

_DESCRIPTION = f"""\
Run a grid of scenarios (wind x seeds x swarms x modes x objectives x wind scalings, and
optionally a request set routed in each) and write one row per scenario to DIR/sweep.parquet
and DIR/sweep.csv, and box plots of the distributions to DIR/sweep.png (each written atomically).
Everything is seeded: the rows are the same on threads, a local cluster or a remote one.

GRID.toml (every key optional; docs/sweep_grid.toml is a full example):
{gridfile.__doc__.split("::", 1)[1].split("The axes' forms", 1)[0].rstrip() if gridfile.__doc__ else ""}

{EXECUTOR_HELP}
"""


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser("sweep", help="a grid of scenarios, one row each (local threads or Dask)",
                              description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("grid", metavar="GRID.toml", help="the grid file")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if missing)")
    p.add_argument("--network", default=None, help="the network, overriding the grid file's (default copenhagen-2732)")
    p.add_argument("--no-figure", action="store_true", help="do not draw sweep.png (no matplotlib needed)")
    executor_args(p, chunk_help="scenarios per Dask task (default: about 4 tasks per worker thread)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    g = gridfile.load_grid(args.grid)
    sky = load_network(args.network or g.network, None if args.network else g.nodes, progress=False)
    kw = g.sweep_kwargs(sky)
    n = len(build_grid(sky, **kw).scenarios)  # checks the whole grid before any cluster starts
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with executor(args) as client, progress_bar(args, n, "scenario", "sweep") as tick:
        df = sweep(sky, **kw, client=client, chunk_size=args.chunk_size, progress=tick or False)
    write_table(df, out / "sweep.parquet")
    write_table(df, out / "sweep.csv")
    written = ["sweep.parquet", "sweep.csv"]
    if not args.no_figure:
        plot_sweep(df, out / "sweep.png")
        written.append("sweep.png")
    where = "local threads" if client is None else ("a Dask cluster at " + args.scheduler if args.scheduler
                                                     else f"a local Dask cluster of {args.workers} workers")
    sys.stdout.write(f"{len(df)} scenarios on {sky.name or 'the network'} ({sky.n_services:,} services) on {where}\n")
    sys.stdout.write(f"wrote {', '.join(str(out / w) for w in written)}\n")
    return 0
