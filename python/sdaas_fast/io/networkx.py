"""networkx and osmnx graphs: a skyway from any networkx graph (:func:`from_networkx`), and the
services with their wind and results as a DiGraph (:func:`to_networkx`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..skyway import Skyway
from ..skyway.build import PADS_KEYS, POWER_KEYS, build, floats, ids_array, node_id, stations_arrays
from .csv import Progress
from .table import result_table

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    from ..selection.result import SelectionResult
    from ..wind.service import ServiceWind

__all__ = ["from_networkx", "to_networkx"]


def from_networkx(G: nx.Graph[Any], *, length: str = "length", name: str | None = None) -> Skyway:
    """A skyway from a networkx Graph, DiGraph, MultiGraph or MultiDiGraph (e.g. from osmnx).

    Node coordinates from ``x``/``y`` (osmnx) or ``lon``/``lat`` (degrees, WGS84); edge length
    from the ``length`` attribute (m), or haversine where it is missing. Charging stations from
    node attributes ``pads`` (or ``charging_pads``, ``n_pads``) and ``charge_power_w``
    (or ``charging_power_w``). Numeric strings (as in GraphML files) are accepted.
    """
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    if not isinstance(G, nx.Graph):
        raise TypeError(f"G: expected a networkx graph, got {type(G).__name__}")
    crs = G.graph.get("crs")
    if crs is not None and str(crs).strip().lower() not in ("epsg:4326", "wgs84", "wgs 84", "+proj=longlat"):
        if "4326" not in str(crs):
            raise InputError(f"G: coordinates are projected (crs={crs!s}); skyways need WGS84 degrees, e.g. "
                             "osmnx.project_graph(G, to_latlong=True)", arg="G")
    nodes = list(G.nodes)
    nid = ids_array(nodes, "G")
    n = len(nodes)
    data = G.nodes
    xs: list[Any] = []
    ys: list[Any] = []
    pads: list[Any] = []
    power: list[Any] = []
    any_pads = any_power = False
    for node in nodes:
        a = data[node]
        if "x" in a or "y" in a:
            xs.append(a.get("x"))
            ys.append(a.get("y"))
        else:
            xs.append(a.get("lon"))
            ys.append(a.get("lat"))
        p = next((a[k] for k in PADS_KEYS if k in a), None)
        w = next((a[k] for k in POWER_KEYS if k in a), None)
        any_pads |= p is not None
        any_power |= w is not None
        pads.append(p)
        power.append(w)

    def node_label(i: int) -> str:
        return f"node {nodes[i]!r}"

    lon = floats("x/lon", xs, node_label) if n else np.zeros(0)
    lat = floats("y/lat", ys, node_label) if n else np.zeros(0)
    index = {node: i for i, node in enumerate(nodes)}
    if G.is_multigraph():
        edges = list(G.edges(keys=True, data=length, default=None))
        ekeys = [e[2] for e in edges]
        vals = [e[3] for e in edges]
    else:
        edges = list(G.edges(data=length, default=None))
        ekeys = [None] * len(edges)
        vals = [e[2] for e in edges]
    us = [e[0] for e in edges]
    vs = [e[1] for e in edges]
    src = np.fromiter((index[x] for x in us), dtype=np.int64, count=len(us))
    dst = np.fromiter((index[x] for x in vs), dtype=np.int64, count=len(vs))

    def edge_label(i: int) -> str:
        k = "" if ekeys[i] is None else f", key {ekeys[i]!r}"
        return f"edge ({us[i]!r}, {vs[i]!r}{k})"

    for i, val in enumerate(vals):
        if isinstance(val, bool):
            raise InputError(f"length: {edge_label(i)} has a non-numeric length {val!r}", arg="length")
    ln = floats("length", vals, edge_label) if edges else np.zeros(0)
    highway = None
    if edges and any("highway" in dd for *_, dd in G.edges(data=True)):
        hv = [dd.get("highway") for *_, dd in G.edges(data=True)]
        highway = np.empty(len(hv), dtype=object)
        highway[:] = ["" if h is None else (",".join(map(str, h)) if isinstance(h, (list, tuple)) else str(h)) for h in hv]
    pd_arr, pw_arr = stations_arrays(
        n, floats("pads", pads, node_label) if any_pads else None,
        floats("charge_power_w", power, node_label) if any_power else None, nid)
    nm = name if name is not None else str(G.graph.get("name", "") or "networkx graph")
    return Skyway._from_roads(build(nid, lat, lon, src, dst, ln, directed=G.is_directed(), pads=pd_arr, power=pw_arr,
                      highway=highway, name=nm, edge_label=edge_label))


def to_networkx(sky: Skyway, result: SelectionResult | None = None, *, wind: ServiceWind | None = None,
                progress: Progress | None = None, multigraph: bool = False) -> nx.DiGraph[Any]:
    """A networkx graph with one edge per directed service, osmnx-style: nodes carry ``x``
    (lon), ``y`` (lat), and ``pads``/``charge_power_w`` for stations; edges carry
    ``length`` (m) and every column of :func:`result_table` (the selection results when there
    is a result). ``G.graph['crs']`` is ``'EPSG:4326'`` when there are coordinates.

    ``multigraph=True`` gives an osmnx graph: a MultiDiGraph with edge keys (0: a skyway has
    one service per direction of a road), ``crs``, node ``x``/``y`` and ``street_count``, and edge
    ``length``, ``osmid`` (the road) and ``oneway`` (False), so that ``ox.plot_graph``,
    ``ox.graph_to_gdfs`` and ``ox.routing.shortest_path`` work on it. The default, a DiGraph,
    is the 0.2 form. ``progress`` is called with the number of edges added, chunk by chunk."""
    import networkx as nx  # type: ignore[import-untyped, unused-ignore]

    if not isinstance(sky, Skyway):
        raise TypeError(f"sky: expected a Skyway, got {type(sky).__name__}")
    if not isinstance(multigraph, bool):
        raise TypeError(f"multigraph: expected True or False, got {multigraph!r}")
    G: nx.DiGraph[Any] = nx.MultiDiGraph(name=sky.name) if multigraph else nx.DiGraph(name=sky.name)
    if sky.has_coordinates:
        G.graph["crs"] = "EPSG:4326"
    if multigraph:
        G.graph["simplified"] = True
    ids = np.asarray(sky.node_ids).tolist()
    node_attrs: dict[str, list[Any]] = {"component": sky.component.tolist()}
    if sky.has_coordinates:
        node_attrs["x"] = sky.lon.tolist()
        node_attrs["y"] = sky.lat.tolist()
    station = sky.pads > 0
    if np.any(station):
        node_attrs["pads"] = sky.pads.tolist()
    if np.any(~np.isnan(sky.charge_power_w)):
        node_attrs["charge_power_w"] = sky.charge_power_w.tolist()
    if multigraph:
        node_attrs["street_count"] = np.bincount(np.concatenate([sky.road_u, sky.road_v]),
                                                 minlength=sky.n_nodes).tolist()
    keys = list(node_attrs)
    G.add_nodes_from(
        (i, {k: v for k, v in zip(keys, vals, strict=True) if not (k == "charge_power_w" and v != v)})
        for i, *vals in zip(ids, *node_attrs.values(), strict=True))
    cols = result_table(sky, result, wind, coordinates=False)
    cols = {("length" if k == "length_m" else k): v for k, v in cols.items() if k not in ("u", "v")}
    if multigraph:
        cols["osmid"] = sky.road
        cols["oneway"] = np.zeros(sky.n_services, dtype=bool)
    us = sky.node_ids[sky.u].tolist()
    vs = sky.node_ids[sky.v].tolist()
    names = list(cols)
    lists = [np.asarray(c).tolist() for c in cols.values()]
    chunk = 20_000
    for start in range(0, sky.n_services, chunk):
        stop = min(start + chunk, sky.n_services)
        if multigraph:
            G.add_edges_from(
                (us[i], vs[i], 0, {nm: lst[i] for nm, lst in zip(names, lists, strict=True)}) for i in range(start, stop))
        else:
            G.add_edges_from(
                (us[i], vs[i], {nm: lst[i] for nm, lst in zip(names, lists, strict=True)}) for i in range(start, stop))
        if progress is not None:
            progress(stop - start)
    return G
