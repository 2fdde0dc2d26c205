"""Selection of the services a swarm can fly, and the formation for each (:func:`select`), its
result (:class:`SelectionResult`, or :class:`PartialSelection` for some outputs only), and the
aggregate-only path over many wind scenarios (:func:`aggregate`, :class:`SelectionAggregate`)."""

from __future__ import annotations

from .result import OUTPUTS, REASON_LABELS, PartialSelection, Reason, SelectionResult
from .scenarios import AGGREGATE_CHUNK, SelectionAggregate, aggregate, ordered_energy_sum
from .selector import DEFAULT_PARALLEL_THRESHOLD, MODES, OBJECTIVES, Mode, Objective, prepare, select

__all__ = ["AGGREGATE_CHUNK", "DEFAULT_PARALLEL_THRESHOLD", "MODES", "OBJECTIVES", "OUTPUTS", "REASON_LABELS", "Mode",
           "Objective", "PartialSelection", "Reason", "SelectionAggregate", "SelectionResult", "aggregate",
           "ordered_energy_sum", "prepare", "select"]
