"""Geographic output: services (with their wind and selection result) and routes as GeoJSON,
as a GeoDataFrame, and as GeoParquet (both need geopandas: ``pip install 'sdaas-fast[geo]'``).
Coordinates are WGS84 degrees (EPSG:4326), GeoJSON order (lon, lat)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_path, write_text
from ..errors import InputError, warn
from ..routing.route import Route, RouteBatch
from ..skyway import Skyway
from .table import result_table

if TYPE_CHECKING:  # pragma: no cover
    from ..selection.result import SelectionResult
    from ..wind.service import ServiceWind

__all__ = ["is_routes", "routes_geojson", "services_geojson", "to_geodataframe", "write_geojson", "write_geoparquet"]


def _py(x: Any) -> Any:
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def is_routes(x: Any) -> bool:
    """``x`` is a :class:`Route`, a :class:`RouteBatch` or a sequence of routes."""
    return isinstance(x, (Route, RouteBatch)) or (
        isinstance(x, Sequence) and not isinstance(x, str) and len(x) > 0 and all(isinstance(r, Route) for r in x))


def _routes(x: Any) -> list[Route]:
    if isinstance(x, Route):
        return [x]
    return list(x)


def services_geojson(sky: Skyway, result: SelectionResult | None = None, *, wind: ServiceWind | None = None) -> dict[str, Any]:
    """A FeatureCollection with a LineString per service (u to v) and the columns of
    :func:`result_table` as properties. On a network without coordinates the geometries are
    null, with a warning."""
    if not isinstance(sky, Skyway):
        raise TypeError(f"sky: expected a Skyway, got {type(sky).__name__}")
    cols = result_table(sky, result, wind, coordinates=False)
    names = list(cols)
    lists = [np.asarray(c).tolist() for c in cols.values()]
    if not sky.has_coordinates and sky.n_services:
        warn(f"{sky.name or 'skyway'}: the network has no node coordinates; the GeoJSON features have no geometry")
    lat, lon = sky.lat.tolist(), sky.lon.tolist()
    u, v = sky.u.tolist(), sky.v.tolist()
    feats = []
    for i in range(sky.n_services):
        geom = ({"type": "LineString", "coordinates": [[lon[u[i]], lat[u[i]]], [lon[v[i]], lat[v[i]]]]}
                if sky.has_coordinates else None)
        feats.append({"type": "Feature", "geometry": geom,
                      "properties": {nm: _py(lst[i]) for nm, lst in zip(names, lists, strict=True)}})
    return {"type": "FeatureCollection", "name": sky.name, "features": feats}


def routes_geojson(routes: Route | RouteBatch | Sequence[Route]) -> dict[str, Any]:
    """A FeatureCollection of routes: per feasible route a LineString and a Point per stop
    (:meth:`Route.geojson`), each feature carrying ``route`` (its index). Warns when routes are
    feasible but have no coordinates (the collection is then empty of them)."""
    rs = _routes(routes)
    feats: list[dict[str, Any]] = []
    no_coords = 0
    for k, r in enumerate(rs):
        if not isinstance(r, Route):
            raise TypeError(f"routes[{k}]: expected a Route, got {type(r).__name__}")
        g = r.geojson()
        if r.feasible and not g["features"]:
            no_coords += 1
        for f in g["features"]:
            f["properties"] = {"route": k, **f["properties"]}
            feats.append(f)
    if no_coords:
        warn(f"{no_coords} feasible route{'s' if no_coords != 1 else ''} on a network without node coordinates: "
             "no geometry to write")
    return {"type": "FeatureCollection", "features": feats}


def write_geojson(path: str | os.PathLike[str], sky: Skyway, result: Any = None, *,
                  wind: ServiceWind | None = None) -> Path:
    """Writes the services (with ``result``, a selection) or the routes (``result`` a Route,
    RouteBatch or list of routes) as GeoJSON, atomically."""
    gj = routes_geojson(result) if is_routes(result) else services_geojson(sky, result, wind=wind)
    return write_text(path, json.dumps(gj, allow_nan=False))


def _geopandas() -> Any:
    try:
        import geopandas  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        raise InputError("GeoDataFrame and GeoParquet output need geopandas, which is not installed: "
                         "pip install 'sdaas-fast[geo]' (or pip install geopandas); or write .geojson", arg="format") from None
    return geopandas


def to_geodataframe(sky: Skyway, result: Any = None, *, wind: ServiceWind | None = None) -> Any:
    """A geopandas GeoDataFrame (EPSG:4326): one row per service (a LineString, the columns of
    :func:`result_table`), or with ``result`` a Route, RouteBatch or list of routes, the routes'
    paths and stops as in :func:`routes_geojson`. Needs geopandas."""
    gpd = _geopandas()
    gj = routes_geojson(result) if is_routes(result) else services_geojson(sky, result, wind=wind)
    if not gj["features"]:
        return gpd.GeoDataFrame({"geometry": []}, geometry="geometry", crs="EPSG:4326")
    if any(f["geometry"] is None for f in gj["features"]):
        raise InputError(f"{sky.name or 'skyway'}: a GeoDataFrame needs node coordinates, and this network has none",
                         arg="sky")
    feats = gj["features"]
    for f in feats:  # list-valued properties (route nodes, formations) as text columns
        f["properties"] = {k: (json.dumps(v) if isinstance(v, (list, dict)) else v) for k, v in f["properties"].items()}
    return gpd.GeoDataFrame.from_features(feats, crs="EPSG:4326")


def write_geoparquet(path: str | os.PathLike[str], sky: Skyway, result: Any = None, *,
                     wind: ServiceWind | None = None) -> Path:
    """:func:`to_geodataframe` written as GeoParquet (needs geopandas and pyarrow), atomically."""
    gdf = to_geodataframe(sky, result, wind=wind)
    with atomic_path(path) as tmp:
        gdf.to_parquet(str(tmp))
    return Path(path)
