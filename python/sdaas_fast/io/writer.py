"""Writing a skyway's services with their wind and selection result to one file: CSV (also
``.csv.gz``), Parquet, GraphML, GeoJSON or GeoParquet (routes too, as GeoJSON or GeoParquet). Atomic: a temporary file beside the target, then ``os.replace``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from .._input import check_choice
from ..errors import InputError
from ..skyway import Skyway
from .csv import Progress, write_csv
from .geo import is_routes, write_geojson, write_geoparquet
from .graphml import write_graphml
from .parquet import write_parquet
from .table import result_table

if TYPE_CHECKING:  # pragma: no cover
    from ..selection.result import SelectionResult
    from ..wind.service import ServiceWind

__all__ = ["FORMATS", "Format", "format_from_name", "write"]

Format = Literal["csv", "parquet", "graphml", "geojson", "geoparquet"]
"""Output formats."""
FORMATS: tuple[Format, ...] = ("csv", "parquet", "graphml", "geojson", "geoparquet")


def format_from_name(name: str) -> Format:
    """The output format of a file name (``.csv``, ``.csv.gz``, ``.parquet``, ``.pq``,
    ``.graphml``, ``.graphml.gz``, ``.geojson``, ``.geoparquet``)."""
    low = name.lower()
    for ext, fmt in ((".csv", "csv"), (".csv.gz", "csv"), (".geoparquet", "geoparquet"), (".parquet", "parquet"),
                     (".pq", "parquet"), (".graphml", "graphml"), (".graphml.gz", "graphml"), (".geojson", "geojson")):
        if low.endswith(ext):
            return fmt  # type: ignore[return-value]
    raise InputError(f"output {name!r}: unknown format; use a .csv, .csv.gz, .parquet, .graphml, .geojson or .geoparquet "
                     "name, or give format=",
                     arg="path")


def write(path: str | os.PathLike[str], sky: Skyway, result: SelectionResult | Any = None, *,
          wind: ServiceWind | None = None, format: Format | None = None, progress: Progress | None = None) -> Path:
    """Writes one row (edge) per service of ``sky``, with the wind (default: the skyway's) and the
    selection ``result`` when given.

    ``format``: ``"csv"`` (gzipped when the name ends in .gz), ``"parquet"`` (needs pyarrow) or
    ``"graphml"``, ``"geojson"`` (a LineString per service), ``"geoparquet"`` (needs geopandas);
    by default from the file name. ``result`` may also be a :class:`~sdaas_fast.Route`, a
    :class:`~sdaas_fast.routing.RouteBatch` or a list of routes, for ``geojson`` and
    ``geoparquet``: the routes' paths and stops. ``progress`` is called with services written.
    The file appears whole or not at all. Returns the path written.
    """
    if not isinstance(sky, Skyway):
        raise TypeError(f"sky: expected a Skyway, got {type(sky).__name__}")
    p = Path(path)
    fmt = format if format is not None else format_from_name(p.name)
    check_choice("format", fmt, FORMATS)
    if fmt in ("geojson", "geoparquet"):
        (write_geojson if fmt == "geojson" else write_geoparquet)(p, sky, result, wind=wind)
        if progress is not None:
            progress(sky.n_services)
        return p
    if is_routes(result):
        raise InputError(f"result: routes are written as .geojson or .geoparquet, not {fmt}", arg="result")
    table = result_table(sky, result, wind) if fmt != "graphml" else None
    gz = p.name.lower().endswith(".gz")
    # each writer is atomic itself (sdaas_fast._atomic: a temporary file beside p, then os.replace)
    if fmt == "csv":
        assert table is not None
        write_csv(p, table, progress=progress, gzipped=gz)
    elif fmt == "parquet":
        assert table is not None
        write_parquet(p, table)
        if progress is not None:
            progress(sky.n_services)
    else:
        write_graphml(p, sky, result, wind=wind, progress=progress, gzipped=gz)
    return p
