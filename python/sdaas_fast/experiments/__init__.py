"""Experiments: the paper's evaluation regenerated (:mod:`~sdaas_fast.experiments.reproduce`),
exact composition against the Dijkstra baselines (:mod:`~sdaas_fast.experiments.baselines`),
and their plotting helpers (:mod:`~sdaas_fast.experiments.plotting`). Imported on demand."""

from __future__ import annotations

__all__: list[str] = []
