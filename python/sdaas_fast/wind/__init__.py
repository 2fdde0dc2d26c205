"""Wind per directed service: Beaufort classes and the wind factor ``s(w)``
(:mod:`~sdaas_fast.wind.scaling`), the per-service wind :class:`ServiceWind`
(:mod:`~sdaas_fast.wind.service`), the seeded synthesis (:mod:`~sdaas_fast.wind.synth`) and
measured wind (:mod:`~sdaas_fast.wind.measured`).

Three sources, one result type, :class:`ServiceWind`:

* :func:`paper_wind` -- the paper's synthesis: a Beaufort class per service (uniform over 0..6
  by default, or user weights), the speed uniform inside the class, the relative direction
  uniform over front, right and left.
* :func:`field_wind` -- a prevailing wind (speed m/s, meteorological *from* bearing, degrees)
  that varies smoothly over the node coordinates (:class:`WindField`), projected on each
  service's heading.
* :func:`measured_wind` -- arrays the user measured: per-service speed with a relative direction,
  or speed with an absolute from-bearing (then projected like the field).

Geometry (see ``docs/skyway.md``). For a service with heading ``theta`` (degrees clockwise from
north) and wind coming *from* bearing ``phi``, the relative angle is
``alpha = wrap(phi - theta)`` in (-180, 180]: 0 is a wind from straight ahead, +90 from the right,
-90 from the left, 180 from behind. Head component ``h = w cos(alpha)`` (m/s, > 0 opposes the
motion, < 0 is tail wind); cross component ``c = w sin(alpha)`` (m/s, > 0 from the right).

Paper-mode direction: the nearest of front (0), right (+90), left (-90):
front for ``|alpha| <= 45``, right for ``45 < alpha <= 180``, left for ``-180 < alpha < -45``.

Tail-wind rule: the head part of a tail wind contributes no drag (the paper: "it helps"; we take
no credit for it). The wind speed that drives the aerodynamic term is
``drag_speed = hypot(max(h, 0), c)``, so a service with wind mostly from behind is classed by its
cross component (right/left) and flown at ``|c|``. Safety is about the ambient wind: a service
whose ambient speed is >= 13.8 m/s stays unsafe whatever its direction
(:meth:`ServiceWind.select_speed_mps`).
"""

from __future__ import annotations

from .scaling import (
    BEAUFORT_LOWER_MPS,
    BEAUFORT_UPPER_MPS,
    SCALINGS,
    UNSAFE_WIND_MPS,
    Scaling,
    WindScaling,
    beaufort,
    wind_factor,
)
from .measured import measured_wind
from .service import DIRECTIONS, ServiceWind
from .synth import Seed, WindField, field_wind, paper_wind, relative_wind

__all__ = [
    "BEAUFORT_LOWER_MPS",
    "BEAUFORT_UPPER_MPS",
    "DIRECTIONS",
    "SCALINGS",
    "Scaling",
    "Seed",
    "ServiceWind",
    "UNSAFE_WIND_MPS",
    "WindField",
    "WindScaling",
    "beaufort",
    "field_wind",
    "measured_wind",
    "paper_wind",
    "relative_wind",
    "wind_factor",
]
