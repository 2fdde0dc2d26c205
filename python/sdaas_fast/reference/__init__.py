"""Oracles the fast paths are tested against: the literal pure-Python selection
(:func:`select`, :mod:`~sdaas_fast.reference.selection`), its numpy version
(:mod:`~sdaas_fast.reference.vectorized`) and the composition brute force
(:mod:`~sdaas_fast.reference.routing`). Slow on purpose."""

from __future__ import annotations

from . import vectorized
from .selection import select

__all__ = ["select", "vectorized"]
