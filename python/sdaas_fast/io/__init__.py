"""Reading and writing skyways: CSV (:mod:`~sdaas_fast.io.csv`), GraphML
(:mod:`~sdaas_fast.io.graphml`), OSM XML (:mod:`~sdaas_fast.io.osm`), networkx/osmnx graphs
(:mod:`~sdaas_fast.io.networkx`), Parquet output, the service table
(:func:`result_table`) and the one writer :func:`write` (skyway, wind and result to a file)."""

from __future__ import annotations

from .csv import read_csv, write_csv
from .geo import routes_geojson, services_geojson, to_geodataframe, write_geojson, write_geoparquet
from .graphml import read_graphml, write_graphml
from .networkx import from_networkx, to_networkx
from .osm import OSM_SUFFIXES, read_osm
from .parquet import write_parquet
from .stations import read_stations
from .table import result_table
from .wind import read_wind, read_wind_csv
from .writer import FORMATS, Format, format_from_name, write

__all__ = ["FORMATS", "Format", "OSM_SUFFIXES", "format_from_name", "from_networkx", "read_csv", "read_graphml", "read_osm", "read_stations",
           "read_wind", "read_wind_csv", "result_table", "routes_geojson", "services_geojson", "to_geodataframe", "to_networkx", "write", "write_csv", "write_geojson", "write_geoparquet",
           "write_graphml", "write_parquet"]
