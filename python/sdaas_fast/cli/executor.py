"""The executor options of ``sdaas sweep`` and ``sdaas route-batch``: local threads (default),
``--workers N`` (a Dask LocalCluster of N one-thread worker processes on this machine) or
``--scheduler ADDRESS`` (an existing Dask cluster)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

from .._executor import require_distributed
from .common import UserError

__all__ = ["EXECUTOR_HELP", "executor", "executor_args", "progress_bar"]

EXECUTOR_HELP = ("Without --scheduler or --workers the work runs on local threads and needs no Dask. "
                 "--workers N starts a Dask LocalCluster of N worker processes (one thread each) on this machine; "
                 "--scheduler ADDRESS (tcp://host:8786) uses a running Dask cluster, e.g. one started by "
                 "dask-jobqueue on Slurm/PBS or by the Dask Kubernetes operator. Both need the 'distributed' extra: "
                 "pip install 'sdaas-fast[distributed]'.")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def executor_args(p: argparse.ArgumentParser, *, chunk_help: str) -> None:
    g = p.add_argument_group("executor")
    ex = g.add_mutually_exclusive_group()
    ex.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler (tcp://host:8786)")
    ex.add_argument("--workers", metavar="N", type=_positive_int,
                    help="start a local Dask cluster of N worker processes (1 thread each)")
    g.add_argument("--chunk-size", metavar="K", type=_positive_int, default=None, help=chunk_help)
    g.add_argument("--no-progress", action="store_true", help="never show the progress bar")


@contextlib.contextmanager
def executor(args: argparse.Namespace) -> Iterator[Any]:
    """Yields a ``distributed.Client`` for --scheduler / --workers, else None (local threads)."""
    if args.scheduler is None and args.workers is None:
        yield None
        return
    distributed = require_distributed()
    if args.scheduler is not None:
        try:
            client = distributed.Client(args.scheduler, timeout="20s")
        except OSError as e:
            raise UserError(f"--scheduler {args.scheduler}: cannot connect ({e})", arg="scheduler") from None
        with client:
            yield client
        return
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        yield client


@contextlib.contextmanager
def progress_bar(args: argparse.Namespace, total: int, unit: str, desc: str) -> Iterator[Callable[[int], None] | None]:
    """A tqdm bar on stderr (a terminal, and no --no-progress), as an ``update(k)`` function."""
    if args.no_progress or not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

    with tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False) as bar:
        yield bar.update
