"""The energy model: formation tables as data (:mod:`~sdaas_fast.energy.formation`), the swarm
(:mod:`~sdaas_fast.energy.swarm`), and the one compiled model built from them
(:class:`EnergyModel`, :mod:`~sdaas_fast.energy.model`)."""

from __future__ import annotations

from .formation import MAX_DRONES, FormationTable
from .model import DEFAULT_PARALLEL_THRESHOLD, MODES, OBJECTIVES, EnergyModel, Mode, Objective, energy_model
from .swarm import PHANTOM3, Swarm

__all__ = ["DEFAULT_PARALLEL_THRESHOLD", "MAX_DRONES", "MODES", "OBJECTIVES", "PHANTOM3", "EnergyModel", "FormationTable",
           "Mode", "Objective", "Swarm", "energy_model"]
