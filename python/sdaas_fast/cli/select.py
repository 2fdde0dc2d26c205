"""``sdaas select``: select the services a swarm can fly, and their formations; print a summary
and optionally write one row per service."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..io.csv import write_csv
from ..io.table import result_table
from ..io.writer import write
from ..selection import SelectionResult, select
from ..skyway import Skyway
from .common import (
    UserError,
    _counter,
    _floats_list,
    _fmt_int,
    _jsonable,
    _number,
    _one_or_list,
    _print_kv,
    _progress_enabled,
    _Stage,
    apply_wind,
    build_model,
    load_network,
    model_args,
    network_args,
    swarm_args,
    wind_args,
)

__all__ = ["add_parser", "run"]



def add_parser(sub: Any) -> None:
    """Adds the ``select`` command."""
    p = sub.add_parser("select", help="select the services a swarm can fly, and their formations",
                       description="Select directed services (two per road) and the formation for each; print a "
                                   "summary and optionally write one row per service.")
    network_args(p)
    wind_args(p)
    g = p.add_argument_group("selection")
    g.add_argument("--mode", choices=("adaptive", "fixed"), default="adaptive",
                   help="adaptive: best formation per service (the paper's Algorithm 2, default); fixed: one formation "
                        "from the averaged wind (Algorithm 1)")
    g.add_argument("--objective", choices=("energy", "reserve"), default="energy",
                   help="energy: least swarm energy (the paper's, default); reserve: largest worst-drone reserve")
    model_args(g)
    g.add_argument("--assignment", choices=("fixed", "best"), default="fixed",
                   help="who flies where: fixed: drone i flies position i of the formation (the paper, default); "
                        "best: per service, the assignment of drones to positions with the largest worst-drone "
                        "reserve, so a drone low on charge or heavily loaded does not take the position with the "
                        "most drag (Table 3); keeps every service fixed keeps")
    g.add_argument("--largest-component", action="store_true", help="keep only the largest connected component")
    swarm_args(p)
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="PATH",
                   help="write one row per service: .csv, .csv.gz, .parquet (needs pyarrow), .graphml, .geojson or "
                        ".geoparquet (needs geopandas); '-' for CSV "
                        "on standard output")
    g.add_argument("--format", choices=("csv", "parquet", "graphml", "geojson", "geoparquet"),
                   help="output format (default: from the extension)")
    g.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Runs ``sdaas select``; returns the exit status."""
    progress = _progress_enabled(a)
    sky = load_network(a.network, a.nodes, progress=progress)
    if a.largest_component:
        sky = sky.largest_component()
    table, swarm = build_model(a)
    sky = apply_wind(sky, a)
    with _Stage("selecting", progress):
        res = select(sky, mode=a.mode, objective=a.objective, swarm=swarm, table=table, wind_scaling=a.wind_scaling,
                     assignment=a.assignment)
    to_stdout = a.output == "-"
    info = sys.stderr if to_stdout else sys.stdout
    summary = _select_summary(sky, res, a)
    if a.output:
        fmt = a.format
        if to_stdout:
            if fmt not in (None, "csv"):
                raise UserError("--output -: only CSV can be written to standard output", arg="--output")
            update, close = _counter("writing CSV", sky.n_services, progress)
            try:
                write_csv(sys.stdout, result_table(sky, res), progress=update)  # type: ignore[arg-type]
            finally:
                close()
        else:
            out = Path(a.output)
            if not out.parent.exists():
                raise FileNotFoundError(f"{out.parent}: output folder does not exist")
            update, close = _counter(f"writing {out.name}", sky.n_services, progress)
            try:
                write(out, sky, res, format=fmt, progress=update)
            finally:
                close()
            summary["output"] = str(out)
    if a.json:
        info.write(json.dumps(_jsonable(summary), indent=2) + "\n")
    else:
        _print_select(info, summary)
    return 0


def _select_summary(sky: Skyway, res: SelectionResult, a: argparse.Namespace) -> dict[str, Any]:
    w = sky.wind
    assert w is not None
    forms, counts = np.unique(res.formation_names[res.selected], return_counts=True)
    s: dict[str, Any] = {
        "network": {"name": sky.name, "nodes": sky.n_nodes, "roads": sky.n_roads, "services": sky.n_services},
        "wind": {**w.summary(), **{k: v for k, v in w.params.items() if k in ("seed", "speed_mps", "from_bearing_deg")}},
        "mode": res.mode,
        "objective": res.objective,
        "wind_scaling": res.wind_scaling,
        "counts": res.counts(),
        "total_energy_j": res.total_energy_j(),
        "formations": {str(f): int(c) for f, c in zip(forms, counts, strict=True)},
    }
    if res.assignment is not None:
        s["assignment"] = res.assignment_rule
        safe = res.formation >= 0
        ident = np.arange(res.assignment.shape[1], dtype=res.assignment.dtype)
        s["reassigned"] = int(np.count_nonzero(np.any(res.assignment[safe] != ident, axis=1)))
    if res.mode == "fixed":
        s["fixed_formation"] = res.fixed_formation_name
        s["fixed_wind_speed_mps"] = res.fixed_wind_speed
    if sky.n_services:
        s["median_worst_fraction"] = float(np.nanmedian(res.worst_fraction)) if np.any(np.isfinite(res.worst_fraction)) else None
    return s


def _print_select(out: TextIO, s: dict[str, Any]) -> None:
    n = s["network"]
    w = s["wind"]
    c = s["counts"]
    wind = f"{w['model']}"
    if w.get("seed") is not None:
        wind += f", seed {w['seed']}"
    if w["services"]:
        wind += f"; speed mean {w['speed_mean_mps']:.2f} m/s (min {w['speed_min_mps']:.2f}, max {w['speed_max_mps']:.2f})"
    wind += f"; front {_fmt_int(w['front'])}, right {_fmt_int(w['right'])}, left {_fmt_int(w['left'])}"
    wind += f", unsafe {_fmt_int(w['unsafe'])}"
    if w["tail"]:
        wind += f" ({_fmt_int(w['tail'])} with a tail component)"
    rows = [
        ("network", f"{n['name']}: {_fmt_int(n['nodes'])} nodes, {_fmt_int(n['roads'])} roads, {_fmt_int(n['services'])} services"),
        ("wind", wind),
        ("selection", f"{s['mode']}, objective {s['objective']}, wind scaling {s['wind_scaling']}"
                      + (f", fixed formation {s['fixed_formation']}" if s.get("fixed_formation") else "")
                      + (f", assignment best ({_fmt_int(s['reassigned'])} services with drones moved)"
                         if "assignment" in s else "")),
        ("selected", f"{_fmt_int(c['selected'])} of {_fmt_int(c['total'])} services "
                     f"(left out: battery {_fmt_int(c['battery'])}, unsafe wind {_fmt_int(c['unsafe wind'])})"),
        ("energy", f"{s['total_energy_j'] / 1e6:.3f} MJ over the selected services"),
        ("formations", ", ".join(f"{k} {_fmt_int(v)}" for k, v in s["formations"].items()) or "-"),
    ]
    if "output" in s:
        rows.append(("output", s["output"]))
    _print_kv(out, rows)

