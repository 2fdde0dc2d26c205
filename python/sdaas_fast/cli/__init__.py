"""The ``sdaas`` command line: :func:`main` (the console script), one module per command
(select, route, formations, info, datasets, reproduce) and shared helpers
(:mod:`~sdaas_fast.cli.common`)."""

from __future__ import annotations

from .parser import build_parser, main

__all__ = ["build_parser", "main"]
