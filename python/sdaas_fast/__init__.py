"""sdaas_fast: formation-aware selection of swarm-based drone delivery services (SDaaS).

After Alkouz & Bouguettaya, *Formation-based Selection of Drone Swarm Services*, MobiQuitous
2020. A Rust core evaluates the per-drone energy of each directed skyway service under wind, in
each swarm formation, and runs the paper's Fixed and Adaptive selection over numpy arrays.

Quick start::

    import numpy as np, sdaas_fast
    table = sdaas_fast.FormationTable.paper()
    table.swarm_power("vee", "front", 9.35)          # 1337.7 W, the paper's Table 4
    r = sdaas_fast.select([120.0, 800.0], [9.35, 12.5], [0, 1])
    r.selected, r.formation_names, r.energy_j
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from . import datasets, reference, vectorized
from ._core import InputError
from .compose import Route, compose, compose_many
from .formation import MAX_DRONES, FormationTable
from .select import DEFAULT_PARALLEL_THRESHOLD, Reason, SelectionResult, energy_model, select
from .swarm import PHANTOM3, Swarm
from .skyway import Skyway, SkywayWarning
from .wind import BEAUFORT_LOWER_MPS, UNSAFE_WIND_MPS, beaufort, wind_factor
from .wind_synth import ServiceWind, WindField, field_wind, measured_wind, paper_wind

try:
    __version__ = version("sdaas-fast")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

__all__ = [
    "BEAUFORT_LOWER_MPS",
    "DEFAULT_PARALLEL_THRESHOLD",
    "FormationTable",
    "InputError",
    "MAX_DRONES",
    "PHANTOM3",
    "Reason",
    "SelectionResult",
    "Route",
    "ServiceWind",
    "Skyway",
    "SkywayWarning",
    "Swarm",
    "UNSAFE_WIND_MPS",
    "WindField",
    "beaufort",
    "compose",
    "compose_many",
    "datasets",
    "energy_model",
    "field_wind",
    "measured_wind",
    "paper_wind",
    "reference",
    "select",
    "vectorized",
    "wind_factor",
]
