"""``sdaas info``: sizes, segment lengths (m), connectivity, stations and dropped items of a network."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..datasets import ATTRIBUTION
from .common import _fmt_int, _jsonable, _print_kv, _progress_enabled, load_network, network_args

__all__ = ["add_parser", "run"]



def add_parser(sub: Any) -> None:
    """Adds the ``info`` command."""
    p = sub.add_parser("info", help="describe a network: sizes, lengths, connectivity",
                       description="Sizes, segment length statistics, connectivity, stations and dropped items of a network.")
    network_args(p)
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Runs ``sdaas info``; returns the exit status."""
    sky = load_network(a.network, a.nodes, progress=_progress_enabled(a))
    s = sky.summary()
    if a.json:
        sys.stdout.write(json.dumps(_jsonable(s), indent=2) + "\n")
        return 0
    rows: list[tuple[str, Any]] = [
        ("network", s["name"]),
        ("nodes", _fmt_int(s["nodes"])),
        ("roads", f"{_fmt_int(s['roads'])} ({_fmt_int(s['services'])} directed services)"),
    ]
    if s["roads"]:
        rows += [
            ("length (m)", f"min {s['length_min_m']:.1f}, median {s['length_median_m']:.1f}, mean {s['length_mean_m']:.1f}, "
                           f"p95 {s['length_p95_m']:.1f}, max {s['length_max_m']:.1f}"),
            ("total length", f"{s['length_total_km']:.1f} km"),
            ("degree", f"mean {s['degree_mean']:.2f}, max {s['degree_max']}"),
        ]
    conn = "connected" if s["components"] == 1 else f"{s['components']} components (largest {_fmt_int(s['largest_component_nodes'])} nodes)"
    rows.append(("connectivity", conn + (f", {s['isolated_nodes']} isolated nodes" if s["isolated_nodes"] else "")))
    rows.append(("coordinates", "yes" if s["has_coordinates"] else "no"))
    if "bbox" in s:
        b = s["bbox"]
        rows.append(("bbox", f"lat {b[0]:.5f}..{b[2]:.5f}, lon {b[1]:.5f}..{b[3]:.5f}"))
    rows.append(("stations", _fmt_int(s["stations"])))
    if s["zero_length_roads"]:
        rows.append(("zero-length", _fmt_int(s["zero_length_roads"])))
    for k, v in s.items():
        if k.startswith("dropped_"):
            rows.append((k.replace("_", " "), _fmt_int(v)))
    if s["name"] in ("copenhagen-2732", "copenhagen-full"):
        rows.append(("data", ATTRIBUTION))
    _print_kv(sys.stdout, rows)
    return 0

