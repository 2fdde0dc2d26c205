"""Selection of the services a swarm can fly, and the formation for each (:func:`select`), and
its result (:class:`SelectionResult`)."""

from __future__ import annotations

from .result import REASON_LABELS, Reason, SelectionResult
from .selector import DEFAULT_PARALLEL_THRESHOLD, MODES, OBJECTIVES, Mode, Objective, prepare, select

__all__ = ["DEFAULT_PARALLEL_THRESHOLD", "MODES", "OBJECTIVES", "REASON_LABELS", "Mode", "Objective", "Reason",
           "SelectionResult", "prepare", "select"]
