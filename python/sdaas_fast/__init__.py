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

Data flows one way: :mod:`~sdaas_fast.datasets` and :mod:`~sdaas_fast.io` give an immutable
:class:`Skyway`; the :mod:`~sdaas_fast.wind` functions give a :class:`ServiceWind`
(``sky.with_wind(w)``); :func:`select` and :mod:`~sdaas_fast.routing` give results; the
writers in :mod:`~sdaas_fast.io` take the skyway, the wind and the result.
"""

from __future__ import annotations

from . import _moved

_moved.install()

from . import datasets, energy, errors, io, plot, reference, routing, scenarios, selection, skyway, wind  # noqa: E402
from ._version import __version__  # noqa: E402
from .energy import (  # noqa: E402
    DEFAULT_PARALLEL_THRESHOLD,
    MAX_DRONES,
    PHANTOM3,
    EnergyModel,
    FormationTable,
    Swarm,
    energy_model,
)
from .errors import InputError, SkywayWarning  # noqa: E402
from .io import read_wind  # noqa: E402
from .routing import Route, Stations, compose, compose_many  # noqa: E402
from .scenarios import sweep  # noqa: E402
from .selection import Reason, SelectionResult, select  # noqa: E402
from .skyway import Skyway  # noqa: E402
from .wind import (  # noqa: E402
    BEAUFORT_LOWER_MPS,
    UNSAFE_WIND_MPS,
    ServiceWind,
    WindField,
    beaufort,
    field_wind,
    measured_wind,
    paper_wind,
    wind_factor,
)

__all__ = [
    "BEAUFORT_LOWER_MPS",
    "DEFAULT_PARALLEL_THRESHOLD",
    "EnergyModel",
    "FormationTable",
    "InputError",
    "MAX_DRONES",
    "PHANTOM3",
    "Reason",
    "Route",
    "SelectionResult",
    "ServiceWind",
    "Skyway",
    "SkywayWarning",
    "Stations",
    "Swarm",
    "UNSAFE_WIND_MPS",
    "WindField",
    "__version__",
    "beaufort",
    "compose",
    "compose_many",
    "datasets",
    "energy",
    "energy_model",
    "errors",
    "field_wind",
    "io",
    "measured_wind",
    "paper_wind",
    "plot",
    "read_wind",
    "reference",
    "routing",
    "scenarios",
    "select",
    "selection",
    "skyway",
    "sweep",
    "wind",
    "wind_factor",
]
