"""``sdaas datasets``: the shipped networks, their files and attribution."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .. import datasets

__all__ = ["add_parser", "run"]



def add_parser(sub: Any) -> None:
    """Adds the ``datasets`` command."""
    p = sub.add_parser("datasets", help="list the shipped networks", description="List the shipped networks and their attribution.")
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    """Runs ``sdaas datasets``; returns the exit status."""
    for name in datasets.available():
        nodes, edges = datasets.files(name)
        sys.stdout.write(f"{name}  ({edges.name}, {nodes.name})\n")
    sys.stdout.write(datasets.ATTRIBUTION + "\n")
    return 0
