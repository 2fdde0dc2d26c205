"""``sdaas formations``: mean and worst-drone aerodynamic power per formation and relative wind
direction (W), and the best formation per direction for both objectives."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from ..energy.formation import FormationTable
from .common import UserError, _number

__all__ = ["add_parser", "run"]



def add_parser(sub: Any) -> None:
    """Adds the ``formations`` command."""
    p = sub.add_parser("formations", help="show the formation tables and the best formation per direction",
                       description="Mean and worst-drone aerodynamic power per formation and relative wind direction, "
                                   "and the best formation per direction for both objectives.")
    p.add_argument("--table", metavar="FILE", help="formation table (JSON or TOML; default: the paper's)")
    p.add_argument("--wind-speed", type=_number, metavar="M/S", help="wind speed (m/s; default: the table's reference, 9.35)")
    p.add_argument("--wind-scaling", choices=("paper", "quadratic"), default="paper", help="wind scaling (default paper)")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Runs ``sdaas formations``; returns the exit status."""
    table = FormationTable.load(a.table) if a.table else FormationTable.paper()
    ws = a.wind_speed if a.wind_speed is not None else table.reference_wind_speed_mps
    if not (ws >= 0 and np.isfinite(ws)):
        raise UserError(f"--wind-speed: must be a finite number >= 0 (m/s), got {ws}", arg="--wind-speed")
    mean = table.power_table(ws, scaling=a.wind_scaling)
    worst = np.array([[float(np.max(table.drone_power(f, d, ws, scaling=a.wind_scaling))) for d in table.directions]
                      for f in table.formations])
    best = {obj: {d: table.best_formation(d, objective=obj) for d in table.directions} for obj in ("energy", "reserve")}
    if a.json:
        sys.stdout.write(json.dumps({
            "source": table.source, "wind_speed_mps": ws, "wind_scaling": a.wind_scaling,
            "directions": list(table.directions), "formations": list(table.formations),
            "mean_drone_power_w": {f: dict(zip(table.directions, mean[i].tolist(), strict=True)) for i, f in enumerate(table.formations)},
            "worst_drone_power_w": {f: dict(zip(table.directions, worst[i].tolist(), strict=True)) for i, f in enumerate(table.formations)},
            "best": best,
        }, indent=2) + "\n")
        return 0
    out = sys.stdout
    out.write(f"formation table: {table.source or 'user table'}; {table.n_drones} drones; "
              f"wind {ws:g} m/s ({a.wind_scaling} scaling); aerodynamic power (drag + upwash/downwash), W\n")
    for title, arr in (("mean per-drone power (W) [the paper's Table 4 at 9.35 m/s]", mean),
                       ("worst-drone power (W)", worst)):
        out.write(f"\n{title}\n")
        head = "formation".ljust(10) + "".join(d.rjust(11) for d in table.directions)
        out.write(head + "\n")
        for i, f in enumerate(table.formations):
            out.write(f.ljust(10) + "".join(f"{x:11.2f}" for x in arr[i]) + "\n")
    out.write("\nbest formation per relative wind direction\n")
    out.write("objective".ljust(10) + "".join(d.rjust(11) for d in table.directions) + "\n")
    for obj in ("energy", "reserve"):
        out.write(obj.ljust(10) + "".join(best[obj][d].rjust(11) for d in table.directions) + "\n")
    out.write("(energy: least mean power, the paper's criterion; reserve: least worst-drone power)\n")
    return 0

