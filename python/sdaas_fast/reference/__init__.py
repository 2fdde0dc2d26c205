"""Oracles the fast paths are tested against: the literal pure-Python selection
(:func:`select`, :mod:`~sdaas_fast.reference.selection`), its numpy version
(:mod:`~sdaas_fast.reference.vectorized`), the aggregate over wind scenarios by its definition
(:func:`aggregate`, :mod:`~sdaas_fast.reference.scenarios`) and the composition brute force
(:mod:`~sdaas_fast.reference.routing`). Slow on purpose."""

from __future__ import annotations

from . import vectorized
from .scenarios import aggregate
from .selection import select

__all__ = ["aggregate", "select", "vectorized"]
