"""Shared helpers of the ``sdaas`` commands: one-line errors, progress indicators, number
options, the network option (every network through :func:`sdaas_fast.datasets.resolve`) and
output formatting."""

from __future__ import annotations

import argparse
import os
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, NoReturn, TextIO

import numpy as np

from ..datasets import resolve
from ..errors import InputError
from ..io.csv import read_wind_csv
from ..skyway import Skyway

__all__ = ["DEFAULT_NETWORK", "EXIT_USAGE", "PROG", "UserError", "load_network", "network_args", "one_line",
           "read_wind_csv", "show_warning"]

PROG = "sdaas"
DEFAULT_NETWORK = "copenhagen-2732"
EXIT_USAGE = 2


class UserError(InputError):
    """An error in what the user asked for; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())  # one line, whatever the arguments contain
        sys.stderr.write(f"{PROG}: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(EXIT_USAGE)


# ----------------------------------------------------------------------------- progress
class _Stage:
    """Shows an elapsed-time indicator on stderr for a step that lasts more than ``delay`` s."""

    def __init__(self, label: str, enabled: bool, delay: float = 1.0) -> None:
        self.label = label
        self.enabled = enabled
        self.delay = delay
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def _run(self) -> None:
        if self._done.wait(self.delay):
            return
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

        with tqdm(desc=self.label, total=None, bar_format="{desc}: {elapsed}", file=sys.stderr, leave=False) as bar:
            while not self._done.wait(0.25):
                bar.refresh()

    def __enter__(self) -> _Stage:
        if self.enabled:
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join()


def _counter(label: str, total: int, enabled: bool) -> tuple[Callable[[int], None], Callable[[], None]]:
    """A tqdm bar (shown after 1 s) and its update and close functions."""
    if not enabled:
        return (lambda k: None), (lambda: None)
    from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

    bar = tqdm(desc=label, total=total, unit="service", unit_scale=True, delay=1.0, file=sys.stderr, leave=False)
    return bar.update, bar.close


def _progress_enabled(a: argparse.Namespace) -> bool:
    """Progress bars go to stderr when it is a terminal, unless --no-progress."""
    return not a.no_progress and sys.stderr.isatty()


# ----------------------------------------------------------------------------- inputs
def _floats_list(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    return vals


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _one_or_list(vals: list[float] | None) -> float | list[float] | None:
    if vals is None:
        return None
    return vals[0] if len(vals) == 1 else vals


def load_network(spec: str | None, nodes: str | None = None, *, progress: bool = False) -> Skyway:
    """A :class:`~sdaas_fast.Skyway` from a network name or file (:func:`sdaas_fast.datasets.resolve`),
    with an elapsed-time indicator when reading takes long."""
    name = spec or DEFAULT_NETWORK
    with _Stage(f"loading {Path(name).name}", progress):
        return resolve(name, nodes=nodes)


# ----------------------------------------------------------------------------- output
def _fmt_int(x: int) -> str:
    return f"{x:,}"


def _print_kv(out: TextIO, rows: Sequence[tuple[str, Any]]) -> None:
    w = max((len(k) for k, _ in rows), default=0)
    for k, v in rows:
        out.write(f"{k.ljust(w)}  {v}\n")


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and x != x:
        return None
    return x



def network_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("network", nargs="?", default=None,
                   help=f"a network name (copenhagen, copenhagen-2732, copenhagen-full; default {DEFAULT_NETWORK}; "
                        "porto, found through SDAAS_NETWORKS), a CSV "
                        "edges file (nodes file found beside it: *_edges.csv.gz -> *_nodes.csv.gz), a CSV stem "
                        "(data/porto_drive), a .graphml file, or an OSM XML file (.osm, .osm.bz2, .osm.gz; needs osmnx)")
    p.add_argument("--nodes", metavar="FILE", help="the nodes CSV (id,lat,lon), when not beside the edges file")
    p.add_argument("--no-progress", action="store_true", help="never show progress bars")



def one_line(e: BaseException) -> str:
    msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        msg = f"{e.filename}: {e.strerror}"
    return " ".join(str(msg).split()) or type(e).__name__


def show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    sys.stderr.write(f"{PROG}: warning: {' '.join(str(message).split())}\n")

