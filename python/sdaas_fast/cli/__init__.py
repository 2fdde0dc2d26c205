"""The ``sdaas`` command line: :func:`main` (the console script), one module per command
(select, route, formations, info, datasets, reproduce), the parser and dispatch
(:mod:`~sdaas_fast.cli.parser`) and shared helpers (:mod:`~sdaas_fast.cli.common`).

The commands are imported when :func:`main` runs, so ``python -m sdaas_fast.cli.route`` runs its
module once."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sdaas`` command; returns the exit status."""
    from .parser import main as run

    return run(argv)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sdaas`` command."""
    from .parser import build_parser as build

    return build()
