"""The skyway network: an immutable value of directed services (:class:`Skyway`), and the
cleaning that builds it (:mod:`sdaas_fast.skyway.build`)."""

from __future__ import annotations

from .._geo import EARTH_RADIUS_M, bearing_deg, haversine_m
from ..errors import SkywayWarning
from .network import Skyway

__all__ = ["EARTH_RADIUS_M", "Skyway", "SkywayWarning", "bearing_deg", "haversine_m"]
