"""``sdaas reproduce``: the paper's evaluation regenerated (figures, CSVs and ``report.md``;
:mod:`sdaas_fast.experiments.reproduce`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import UserError, _progress_enabled

__all__ = ["add_parser", "run"]



def add_parser(sub: Any) -> None:
    """Adds the ``reproduce`` command."""

    p = sub.add_parser("reproduce", help="regenerate the paper's evaluation: figures, CSVs and report.md",
                       description="Regenerate the paper's Section 5 on the shipped 2,732-node Copenhagen network: Tables "
                                   "3 and 4 beside the printed values, drag across Beaufort numbers, energy of Fixed vs "
                                   "Adaptive by distance and by wind speed, execution time against network size (up to "
                                   "10,000,000 services, and Porto when SDAAS_NETWORKS finds it), and a map. Seeded and "
                                   "deterministic except for the timings. Needs matplotlib (the 'plot' extra).")
    p.add_argument("--out", required=True, metavar="DIR", help="folder to write the figures, CSVs and report.md into")
    p.add_argument("--seed", type=int, default=2020, help="seed of the synthesized wind (default 2020)")
    p.add_argument("--quick", action="store_true", help="small sizes only (seconds, for testing)")
    p.add_argument("--porto", metavar="EDGES_CSV",
                   help="the Porto edges file (default: porto_drive_edges.csv.gz in the folders of SDAAS_NETWORKS, "
                        "when found; 'none' to leave it out)")
    p.add_argument("--max-services", type=int, default=10_000_000, metavar="N",
                   help="largest synthetic service array to time (default 10,000,000)")
    p.add_argument("--city", action="append", metavar="NAME",
                   help="another shipped network on which the energy and map sections run too, into a sub-folder "
                        "(default: london-2732; may be repeated; 'none' for Copenhagen only)")
    p.add_argument("--no-progress", action="store_true", help="never show the progress bar")
    p.set_defaults(func=run)

def run(a: argparse.Namespace) -> int:
    """Runs ``sdaas reproduce``; returns the exit status."""
    from ..experiments.reproduce import Settings, find_porto, reproduce  # matplotlib only when asked

    if a.porto is None:
        porto = find_porto()
    elif a.porto.lower() == "none":
        porto = None
    else:
        porto = Path(a.porto)
        if not porto.is_file():
            raise UserError(f"--porto: {porto}: no such file", arg="--porto")
    if a.max_services < 1:
        raise UserError("--max-services must be >= 1", arg="--max-services")
    cities = tuple(c for c in (a.city or ["london-2732"]) if c.lower() != "none")
    from ..datasets import NETWORKS

    for c in cities:
        if c not in NETWORKS:
            raise UserError(f"--city: {c!r} is not a shipped network ({', '.join(NETWORKS)})", arg="--city")
    base = Settings.quick() if a.quick else Settings()
    sizes = tuple(n for n in base.synthetic_sizes if n <= a.max_services)
    st = Settings(**{**base.__dict__, "seed": a.seed, "porto": None if a.quick else porto,
                     "synthetic_sizes": sizes, "progress": _progress_enabled(a),
                     "cities": cities})
    report = reproduce(a.out, st)
    files = sorted(p.name for p in report.parent.iterdir() if p.suffix in (".png", ".csv", ".md"))
    print(f"wrote {len(files)} files to {report.parent}: {', '.join(files)}")
    print(f"report: {report}")
    return 0
