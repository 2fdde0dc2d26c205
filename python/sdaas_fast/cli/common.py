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
from ..energy.formation import FormationTable
from ..energy.swarm import Swarm
from ..errors import InputError
from ..io.wind import read_wind_csv
from ..skyway import Skyway

__all__ = ["DEFAULT_NETWORK", "EXIT_USAGE", "PROG", "UserError", "apply_wind", "build_model", "load_network",
           "model_args", "network_args", "one_line", "read_wind_csv", "show_warning", "swarm_args", "wind_args"]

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



# ----------------------------------------------------------------------------- shared option groups
def wind_args(p: argparse.ArgumentParser, *, calm: bool = False) -> None:
    """The wind options of ``select`` and ``route`` (``calm``: also ``--wind calm`` and ``--calm``)."""
    g = p.add_argument_group("wind")
    choices = ("paper", "field", "measured", "calm") if calm else ("paper", "field", "measured")
    g.add_argument("--wind", choices=choices, default=None,
                   help="paper: Beaufort class per service uniform 0..6, direction uniform (default); field: a "
                        "prevailing wind varying smoothly in space; measured: from --wind-file"
                        + ("; calm: no wind" if calm else ""))
    if calm:
        g.add_argument("--calm", action="store_true", help="no wind (the same as --wind calm)")
    g.add_argument("--seed", *(("--wind-seed",) if calm else ()), dest="seed", type=int, default=0,
                   help="seed of the synthesized wind (default 0)")
    g.add_argument("--beaufort-weights", type=_floats_list, metavar="W0,...,W6",
                   help="paper wind: weights of Beaufort classes 0..6 (default uniform)")
    g.add_argument("--direction-weights", type=_floats_list, metavar="F,R,L",
                   help="paper wind: weights of front, right, left (default uniform)")
    g.add_argument("--wind-speed", type=_number, default=8.0, metavar="M/S", help="field wind: prevailing speed (m/s, default 8)")
    g.add_argument("--wind-from", type=_number, default=270.0, metavar="DEG",
                   help="field wind: prevailing meteorological from-bearing (degrees, 270 = westerly; default 270)")
    g.add_argument("--speed-variation", type=_number, default=0.2, metavar="F",
                   help="field wind: relative amplitude of the speed variation, in [0, 1) (default 0.2)")
    g.add_argument("--direction-variation", type=_number, default=30.0, metavar="DEG",
                   help="field wind: amplitude of the direction variation (degrees, default 30)")
    g.add_argument("--length-scale", type=_number, default=2000.0, metavar="M",
                   help="field wind: shortest wavelength of the variation (m, default 2000)")
    g.add_argument("--wind-file", metavar="CSV",
                   help="measured wind (sdaas_fast.read_wind): CSV with speed_mps and direction (front/right/left or "
                        "0..2) or from_bearing_deg, keyed by u,v node ids (one row per service, or with bearings one "
                        "row per road in either direction), by a road column, or one row per service in order")


def apply_wind(sky: Skyway, a: argparse.Namespace) -> Skyway:
    """The skyway with the wind the options ask for (``--wind`` unset: measured with a
    ``--wind-file``, else paper)."""
    from ..io.wind import read_wind
    from ..wind.synth import field_wind, paper_wind

    kind = a.wind
    if getattr(a, "calm", False):
        if kind not in (None, "calm"):
            raise UserError(f"--calm and --wind {kind} contradict each other", arg="--calm")
        kind = "calm"
    if a.wind_file and kind not in (None, "measured"):
        raise UserError("--wind-file gives measured wind; use it with --wind measured (or leave --wind out)", arg="--wind-file")
    if kind is None:
        kind = "measured" if a.wind_file else "paper"
    if kind == "calm":
        return sky.with_wind(None)
    if kind == "paper":
        return sky.with_wind(paper_wind(sky, seed=a.seed, weights=a.beaufort_weights, direction_weights=a.direction_weights))
    if kind == "field":
        return sky.with_wind(field_wind(sky, speed_mps=a.wind_speed, from_bearing_deg=a.wind_from, seed=a.seed,
                                        speed_variation=a.speed_variation, direction_variation_deg=a.direction_variation,
                                        length_scale_m=a.length_scale))
    if not a.wind_file:
        raise UserError("--wind measured needs --wind-file FILE (CSV with speed_mps and direction or from_bearing_deg)",
                        arg="--wind")
    return sky.with_wind(read_wind(sky, a.wind_file))


def assignment_args(g: argparse._ArgumentGroup) -> None:
    """``--assignment``, ``--rotation-max-labels`` and ``--rotation-s`` of the routing commands (``route``,
    ``route-batch``)."""
    from ..routing import DEFAULT_ROTATION_MAX_LABELS

    g.add_argument("--assignment", choices=("fixed", "best"), default="fixed",
                   help="who flies which formation position (Table 3: the drag differs by position). fixed: drone i "
                        "flies position i (default, the paper); best: rotation in flight, the swarm may reassign "
                        "positions before every service (never slower than fixed)")
    g.add_argument("--rotation-max-labels", type=int, default=DEFAULT_ROTATION_MAX_LABELS, metavar="N",
                   help="--assignment best: label budget of the search over every assignment that proves the "
                        f"route optimal (default {DEFAULT_ROTATION_MAX_LABELS:,}; 0 skips it)")
    g.add_argument("--rotation-s", type=float, default=0.0, metavar="S",
                   help="--assignment best: time a reassignment in flight costs (s, default 0: free), added whenever "
                        "the assignment changes between two services flown without landing (a charging stop lands "
                        "the swarm: it takes off again in any assignment at no cost)")


def model_args(g: argparse._ArgumentGroup) -> None:
    """``--wind-scaling`` and ``--table``."""
    g.add_argument("--wind-scaling", choices=("paper", "quadratic"), default="paper",
                   help="paper: drag doubles per Beaufort number (default); quadratic: (w / 9.35)^2")
    g.add_argument("--table", metavar="FILE", help="formation table (JSON or TOML; default: the paper's Tables 3-4)")


def swarm_args(p: argparse.ArgumentParser) -> None:
    """The swarm options of ``select`` and ``route``."""
    g = p.add_argument_group("swarm (default: five DJI Phantom 3, full batteries, no payload)")
    g.add_argument("--payload", type=_floats_list, metavar="KG[,KG...]", help="payload per drone (kg): one value or one per drone")
    g.add_argument("--battery-level", type=_floats_list, metavar="F[,F...]", help="battery level per drone, fraction in (0, 1]")
    g.add_argument("--reserve", type=_floats_list, metavar="F[,F...]", help="energy reserve per drone, fraction of capacity")
    g.add_argument("--speed", type=_number, metavar="M/S", help="swarm air speed (m/s, default 15.6)")
    g.add_argument("--battery-mah", type=_number, metavar="MAH", help="battery capacity (mAh, default 4480)")
    g.add_argument("--voltage", type=_number, metavar="V", help="battery voltage (V, default 15.2)")
    g.add_argument("--drone-mass", type=_number, metavar="KG", help="drone mass without payload (kg, default 1.28)")
    g.add_argument("--base-power", type=_number, metavar="W", help="base flight power of an unloaded drone (W, default 177.6)")


def build_model(a: argparse.Namespace) -> tuple[FormationTable, Swarm]:
    """The formation table (``--table``) and the swarm of the swarm options."""
    table = FormationTable.load(a.table) if a.table else FormationTable.paper()
    swarm_kw: dict[str, Any] = {"n_drones": table.n_drones}
    for opt, key in (("speed", "speed_mps"), ("battery_mah", "battery_mah"), ("voltage", "voltage_v"),
                     ("drone_mass", "drone_mass_kg"), ("base_power", "base_power_w")):
        val = getattr(a, opt)
        if val is not None:
            swarm_kw[key] = val
    for opt, key in (("payload", "payload_kg"), ("battery_level", "battery_level"), ("reserve", "reserve")):
        val = _one_or_list(getattr(a, opt))
        if val is not None:
            swarm_kw[key] = val
    return table, Swarm(**swarm_kw)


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

