"""The ``sdaas`` command: the parser and the dispatch to one module per command.

    sdaas select                       # the shipped Copenhagen 2,732-node network, paper wind, seed 0
    sdaas select porto_drive_edges.csv.gz --wind field --wind-speed 9 --wind-from 250 -o out.parquet
    sdaas route 0 1500
    sdaas route-batch requests.csv -o routes.csv --workers 2
    sdaas sweep docs/sweep_grid.toml --out sweep_out
    sdaas formations
    sdaas info copenhagen-full

A user error (missing file, bad column, bad option value) prints one line
``sdaas: error: ...`` on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence

from .._version import __version__
from ..errors import InputError
from . import datasets, formations, info, reproduce, route, route_batch, select, sweep
from .common import EXIT_USAGE, PROG, UserError, _Parser, one_line, show_warning

__all__ = ["build_parser", "main"]



def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sdaas`` command."""
    parser = _Parser(prog=PROG, description="Formation-aware selection of swarm-based drone delivery services (SDaaS) "
                                            "on skyway networks.",
                     epilog="Run 'sdaas COMMAND --help' for a command's options. Shipped map data "
                            "(c) OpenStreetMap contributors, ODbL 1.0.")
    parser.add_argument("--version", action="version", version=f"sdaas_fast {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    select.add_parser(sub)
    formations.add_parser(sub)
    info.add_parser(sub)
    datasets.add_parser(sub)
    route.add_parser(sub)
    route_batch.add_parser(sub)
    sweep.add_parser(sub)
    reproduce.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sdaas`` command; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    command = next((w for w in args if not w.startswith("-")), None)
    if command == "route":  # places such as -37.8,122.3 are values, not options
        args = route.protect_points(args)
    parser = build_parser()
    a = parser.parse_args(args)
    old = warnings.showwarning
    warnings.showwarning = show_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = show_warning
            rc: int = a.func(a)
            return rc
    except BrokenPipeError:  # the reader of our output went away (e.g. piped into head)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (UserError, InputError, ValueError, TypeError, FileNotFoundError, KeyError, OSError, ImportError) as e:
        sys.stderr.write(f"{PROG}: error: {one_line(e)}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: interrupted\n")
        return 130
    finally:
        warnings.showwarning = old

