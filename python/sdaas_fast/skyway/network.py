"""The skyway network as an immutable value: directed services in read-only arrays.

A :class:`Skyway` holds nodes (ids, WGS84 coordinates, optional charging pads) and *roads*
(undirected segments). A drone swarm can fly a road both ways, so every road gives two directed
services: service ``2k`` flies road ``k`` from ``road_u`` to ``road_v``, service ``2k + 1`` back.
Per service it stores the endpoints, length (m) and heading (initial great-circle bearing from u
to v, degrees clockwise from north), and a CSR adjacency (services grouped by their start node)
for routing. It may carry a wind per service (:class:`~sdaas_fast.wind.ServiceWind`);
:meth:`Skyway.with_wind` returns a new skyway with another wind.

Readers live in :mod:`sdaas_fast.io` and :mod:`sdaas_fast.datasets`; the cleaning policy is in
:mod:`sdaas_fast.skyway.build` and ``docs/skyway.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType
from typing import Any, NoReturn

import numpy as np

from .._executor import aligned, content_token
from .._geo import bearing_deg
from ..errors import InputError, warn
from ..wind.measured import measured_wind
from ..wind.service import ServiceWind
from ..wind.synth import field_wind, paper_wind
from .build import Roads, components, fmt_items, from_arrays, node_id
from .places import nearest

__all__ = ["REMOVED", "Skyway"]

_SHOW = 5

REMOVED: dict[str, str] = {
    "select": "sdaas_fast.select(sky, ...)",
    "write": "sdaas_fast.io.write(path, sky, result)",
    "to_networkx": "sdaas_fast.io.to_networkx(sky, result)",
    "result_table": "sdaas_fast.io.result_table(sky, result)",
    "from_networkx": "sdaas_fast.io.from_networkx(G)",
    "from_csv": "sdaas_fast.io.read_csv(nodes, edges)",
    "read_graphml": "sdaas_fast.io.read_graphml(path)",
    "result": "result = sdaas_fast.select(sky, ...) (a skyway no longer keeps the last result)",
}
"""Removed members of 0.1 -> the call that replaces them."""


def _removed(owner: str, name: str) -> NoReturn:
    raise AttributeError(f"{owner}.{name} was removed in sdaas_fast 0.2; use {REMOVED[name]}", name=name)


class _SkywayType(type):
    """Metaclass: class-level access to a removed constructor names its replacement."""

    def __getattr__(cls, name: str) -> Any:
        if name in REMOVED:
            _removed("Skyway", name)
        raise AttributeError(f"type object 'Skyway' has no attribute {name!r}", name=name)


class Skyway(metaclass=_SkywayType):
    """A skyway network as read-only arrays of directed services (an immutable value).

    Build one with :mod:`sdaas_fast.io` (``read_csv``, ``read_graphml``, ``read_osm``,
    ``from_networkx``), :mod:`sdaas_fast.datasets` or :meth:`from_arrays`. Attributes (numpy
    arrays, read-only):

    Nodes (``n_nodes``): ``node_ids`` (int64, or object for str ids), ``lat``, ``lon`` (degrees;
    NaN when the input has no coordinates), ``pads`` (charging pads, 0 = no station),
    ``charge_power_w`` (W per pad, NaN where unknown), ``component`` (0 = largest).

    Roads (``n_roads``): ``road_u``, ``road_v`` (node indices), ``highway`` (or None).

    Services (``n_services = 2 n_roads``): ``u``, ``v`` (node indices), ``length_m`` (m),
    ``heading_deg`` (degrees clockwise from north; NaN without coordinates), ``road``.

    CSR adjacency: the services leaving node ``i`` are ``csr_services[indptr[i]:indptr[i + 1]]``.

    ``wind``: the wind per service (:class:`~sdaas_fast.wind.ServiceWind`) or None (calm).
    """

    name: str
    node_ids: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    has_coordinates: bool
    pads: np.ndarray
    charge_power_w: np.ndarray
    road_u: np.ndarray
    road_v: np.ndarray
    highway: np.ndarray | None
    u: np.ndarray
    v: np.ndarray
    length_m: np.ndarray
    road: np.ndarray
    heading_deg: np.ndarray
    csr_services: np.ndarray
    indptr: np.ndarray
    component: np.ndarray
    n_components: int
    dropped: MappingProxyType[str, list[tuple[Any, ...]]]
    zero_length_roads: np.ndarray
    _wind: ServiceWind | None
    _index: dict[Any, int] | None

    def __init__(
        self,
        *,
        node_ids: np.ndarray,
        lat: np.ndarray,
        lon: np.ndarray,
        road_u: np.ndarray,
        road_v: np.ndarray,
        length_fwd: np.ndarray,
        length_rev: np.ndarray,
        pads: np.ndarray | None = None,
        charge_power_w: np.ndarray | None = None,
        highway: np.ndarray | None = None,
        dropped: dict[str, list[tuple[Any, ...]]] | None = None,
        name: str = "",
        warn: bool = True,
        wind: ServiceWind | None = None,
    ) -> None:
        """Low-level constructor from checked, deduplicated road arrays (use :meth:`from_arrays`,
        :mod:`sdaas_fast.io` or :mod:`sdaas_fast.datasets` instead)."""
        d: dict[str, Any] = {}
        n = node_ids.shape[0]
        r = road_u.shape[0]
        d["name"] = name
        d["node_ids"] = node_ids
        d["lat"] = lat = np.array(lat, dtype=np.float64)
        d["lon"] = lon = np.array(lon, dtype=np.float64)
        d["has_coordinates"] = coords = bool(n > 0 and np.all(np.isfinite(lat)) and np.all(np.isfinite(lon)))
        d["pads"] = np.zeros(n, dtype=np.int64) if pads is None else np.array(pads, dtype=np.int64)
        d["charge_power_w"] = np.full(n, np.nan) if charge_power_w is None else np.array(charge_power_w, dtype=np.float64)
        d["road_u"] = ru = np.array(road_u, dtype=np.int64)
        d["road_v"] = rv = np.array(road_v, dtype=np.int64)
        d["highway"] = highway
        # services: 2k = road k forward, 2k + 1 = backward
        u = np.empty(2 * r, dtype=np.int64)
        v = np.empty(2 * r, dtype=np.int64)
        u[0::2], u[1::2] = ru, rv
        v[0::2], v[1::2] = rv, ru
        length = np.empty(2 * r, dtype=np.float64)
        length[0::2], length[1::2] = length_fwd, length_rev
        d["u"], d["v"], d["length_m"] = u, v, length
        d["road"] = np.repeat(np.arange(r, dtype=np.int64), 2)
        if coords:
            d["heading_deg"] = bearing_deg(lat[u], lon[u], lat[v], lon[v])
        else:
            d["heading_deg"] = np.full(2 * r, np.nan)
        d["csr_services"] = np.argsort(u, kind="stable").astype(np.int64)
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
        d["indptr"] = indptr
        d["component"] = comp = components(n, ru, rv)
        d["n_components"] = ncomp = int(comp.max()) + 1 if n else 0
        d["dropped"] = MappingProxyType(dict(dropped or {}))
        zero = (length[0::2] == 0) | (length[1::2] == 0)
        d["zero_length_roads"] = np.flatnonzero(zero)
        for a in d.values():
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
        d["_wind"] = None
        d["_index"] = None
        self.__dict__.update(d)
        if wind is not None:
            self.__dict__["_wind"] = self._checked_wind(wind)
        if warn:
            z = self.zero_length_roads
            if z.size:
                items = [(node_id(node_ids, ru[k]), node_id(node_ids, rv[k])) for k in z[: _SHOW + 1].tolist()]
                _warn_here(f"{z.size} zero-length segments kept (they cost no energy): {fmt_items(items, z.size)}; "
                           "see skyway.zero_length_roads")
            if ncomp > 1:
                sizes = np.bincount(comp)
                _warn_here(f"the network is disconnected: {ncomp} components of sizes "
                           f"{fmt_items(sizes.tolist())} nodes; keeping all (skyway.component labels them; "
                           "skyway.largest_component() keeps the largest)")

    @classmethod
    def _from_roads(cls, roads: Roads, *, wind: ServiceWind | None = None) -> Skyway:
        return cls(**roads._asdict(), wind=wind)

    # ------------------------------------------------------------------ immutability
    def __setattr__(self, name: str, value: Any) -> None:
        if name == "wind":
            raise AttributeError("Skyway is immutable: use sky = sky.with_wind(w) for a skyway with another wind",
                                 name=name, obj=self)
        raise AttributeError(f"Skyway is immutable: cannot set {name!r}; build a new skyway instead "
                             "(with_wind, largest_component, from_arrays)", name=name, obj=self)

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Skyway is immutable: cannot delete {name!r}", name=name, obj=self)

    def __getattr__(self, name: str) -> Any:
        if name in REMOVED:
            _removed("sky" if name != "result" else "Skyway", name)
        raise AttributeError(f"'Skyway' object has no attribute {name!r}", name=name, obj=self)

    def __copy__(self) -> Skyway:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> Skyway:
        return self

    # ------------------------------------------------------------------ pickling
    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles as the constructor's arrays (nodes, roads, both lengths, stations, wind); the
        derived arrays (services, headings, CSR, components) are computed again on the other
        side, so a round trip gives the same skyway, read-only, with the same answers."""
        return (_restore, ({
            "node_ids": self.node_ids, "lat": self.lat, "lon": self.lon, "road_u": self.road_u,
            "road_v": self.road_v, "length_fwd": self.length_m[0::2], "length_rev": self.length_m[1::2],
            "pads": self.pads, "charge_power_w": self.charge_power_w, "highway": self.highway,
            "dropped": {k: list(v) for k, v in self.dropped.items()}, "name": self.name, "wind": self._wind},))

    def token(self) -> str:
        """A content token (hex digest) of the network and its wind: equal skyways, in any
        process, have equal tokens. Dask uses it as the key of a scattered skyway."""
        w = self._wind
        wind = None if w is None else (w.speed_mps, w.direction, w.head_mps, w.cross_mps, w.model)
        return content_token("Skyway", self.name, self.node_ids, self.lat, self.lon, self.road_u, self.road_v,
                             self.length_m, self.pads, self.charge_power_w, wind)

    def __dask_tokenize__(self) -> str:
        return self.token()

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.node_ids.shape[0])

    @property
    def n_roads(self) -> int:
        """Number of undirected roads (segments)."""
        return int(self.road_u.shape[0])

    @property
    def n_services(self) -> int:
        """Number of directed services, ``2 * n_roads``."""
        return int(self.u.shape[0])

    def __len__(self) -> int:
        return self.n_services

    def __repr__(self) -> str:
        w = None if self._wind is None else self._wind.model
        return (f"Skyway({self.name!r}, nodes={self.n_nodes}, roads={self.n_roads}, services={self.n_services}, "
                f"components={self.n_components}, wind={w!r})")

    # ------------------------------------------------------------------ constructor
    @classmethod
    def from_arrays(
        cls,
        u: Any,
        v: Any,
        length_m: Any = None,
        *,
        node_ids: Any = None,
        lat: Any = None,
        lon: Any = None,
        pads: Any = None,
        charge_power_w: Any = None,
        highway: Any = None,
        directed: bool = False,
        name: str = "",
    ) -> Skyway:
        """A skyway from edge arrays.

        Args:
            u, v: edge endpoints, node ids (values of ``node_ids``) or, without ``node_ids``,
                any ids (the nodes are then the distinct ids, sorted).
            length_m: edge lengths (m); NaN or None where missing (then haversine).
            node_ids, lat, lon: nodes and their coordinates (degrees), optional.
            pads, charge_power_w: charging pads per node and charge power per pad (W), optional.
            highway: a label per edge (kept on the roads), optional.
            directed: the edges are directed (``u->v`` and ``v->u`` are one road's two directions,
                each with its own length).
        """
        return cls._from_roads(from_arrays(u, v, length_m, node_ids=node_ids, lat=lat, lon=lon, pads=pads,
                                           charge_power_w=charge_power_w, highway=highway, directed=directed,
                                           name=name))

    # ------------------------------------------------------------------ queries
    def node_id(self, index: int) -> Any:
        """The id of the node at ``index`` (a plain Python value)."""
        return node_id(self.node_ids, index)

    @staticmethod
    def _id(node_ids: np.ndarray, i: Any) -> Any:
        return node_id(node_ids, i)

    def node_index(self, node_id: Any) -> int:
        """Index of a node given its id (KeyError if absent; TypeError for a value that cannot be
        a node id, such as a list, or a bool where the ids are integers)."""
        if self._index is None:
            self.__dict__["_index"] = {self.node_id(i): i for i in range(self.n_nodes)}
        assert self._index is not None
        if isinstance(node_id, (bool, np.bool_)) and self.node_ids.dtype != object:
            raise TypeError(f"node {node_id!r}: a bool is not a node id (the ids are integers)")
        try:
            return self._index[node_id]
        except KeyError:
            raise KeyError(f"node {node_id!r}: not in this skyway") from None
        except TypeError:  # unhashable: a list, a dict, an array
            raise TypeError(f"node {node_id!r}: a node id is one hashable value (an int or a str), "
                            f"got {type(node_id).__name__}") from None

    def nearest_node(self, lat: float, lon: float) -> tuple[Any, float]:
        """(node id, distance in m) of the node nearest to the place (lat, lon) in degrees, by
        great-circle distance. An :class:`InputError` when the network has no coordinates."""
        i, d = nearest(self, lat, lon)
        return self.node_id(i), d

    def out_services(self, node: int) -> np.ndarray:
        """Services leaving node index ``node`` (CSR slice)."""
        return self.csr_services[self.indptr[node]:self.indptr[node + 1]]

    def service_midpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """(lat, lon) of each service's midpoint, the mean of its endpoints (degrees); the same
        point for both directions of a road. Fine for segments far shorter than the Earth."""
        a, b = self.road_u, self.road_v
        lat = 0.5 * (self.lat[a] + self.lat[b])
        dlon = np.mod(self.lon[b] - self.lon[a] + 180.0, 360.0) - 180.0
        lon = np.mod(self.lon[a] + 0.5 * dlon + 180.0, 360.0) - 180.0
        return np.repeat(lat, 2), np.repeat(lon, 2)

    def summary(self) -> dict[str, Any]:
        """Sizes, length statistics (m), connectivity, stations and dropped items."""
        ln = self.length_m[0::2]
        deg = np.diff(self.indptr)
        out: dict[str, Any] = {
            "name": self.name,
            "nodes": self.n_nodes,
            "roads": self.n_roads,
            "services": self.n_services,
            "components": self.n_components,
            "largest_component_nodes": int(np.count_nonzero(self.component == 0)) if self.n_nodes else 0,
            "isolated_nodes": int(np.count_nonzero(deg == 0)),
            "has_coordinates": self.has_coordinates,
            "stations": int(np.count_nonzero(self.pads > 0)),
            "zero_length_roads": int(self.zero_length_roads.size),
        }
        if ln.size:
            out.update(
                length_total_km=float(self.length_m.sum() / 2000.0),
                length_min_m=float(ln.min()),
                length_median_m=float(np.median(ln)),
                length_mean_m=float(ln.mean()),
                length_p95_m=float(np.percentile(ln, 95)),
                length_max_m=float(ln.max()),
                degree_mean=float(deg.mean()),
                degree_max=int(deg.max()),
            )
        if self.has_coordinates:
            out["bbox"] = (float(self.lat.min()), float(self.lon.min()), float(self.lat.max()), float(self.lon.max()))
        for k, items in self.dropped.items():
            out[f"dropped_{k}"] = len(items)
        return out

    # ------------------------------------------------------------------ wind
    @property
    def wind(self) -> ServiceWind | None:
        """The wind per service (:class:`~sdaas_fast.wind.ServiceWind`), or None (calm)."""
        return self._wind

    def _checked_wind(self, w: Any) -> ServiceWind:
        if not isinstance(w, ServiceWind):
            raise TypeError(f"wind: expected a ServiceWind (from paper_wind, field_wind or measured_wind), got {type(w).__name__}")
        if len(w) != self.n_services:
            raise InputError(f"wind: has {len(w)} services but the skyway has {self.n_services}", arg="wind")
        return w

    def with_wind(self, wind: ServiceWind | None) -> Skyway:
        """A new skyway with this wind (None: calm); the arrays are shared, this one is unchanged."""
        w = None if wind is None else self._checked_wind(wind)
        new = object.__new__(Skyway)
        new.__dict__.update(self.__dict__)
        new.__dict__["_wind"] = w
        return new

    def paper_wind(self, *, seed: int, weights: Sequence[float] | None = None,
                   direction_weights: Sequence[float] | None = None) -> Skyway:
        """A new skyway with the paper's synthetic wind (:func:`~sdaas_fast.wind.paper_wind`)."""
        return self.with_wind(paper_wind(self, seed=seed, weights=weights, direction_weights=direction_weights))

    def field_wind(self, *, speed_mps: float, from_bearing_deg: float, seed: int, **kwargs: Any) -> Skyway:
        """A new skyway with a smoothly varying prevailing wind (:func:`~sdaas_fast.wind.field_wind`)."""
        return self.with_wind(field_wind(self, speed_mps=speed_mps, from_bearing_deg=from_bearing_deg, seed=seed, **kwargs))

    def measured_wind(self, speed_mps: Any, *, direction: Any = None, from_bearing_deg: Any = None) -> Skyway:
        """A new skyway with measured wind arrays (:func:`~sdaas_fast.wind.measured_wind`)."""
        return self.with_wind(measured_wind(self, speed_mps, direction=direction, from_bearing_deg=from_bearing_deg))

    # ------------------------------------------------------------------ sub-networks
    def largest_component(self) -> Skyway:
        """A new skyway with only the largest connected component (wind kept).
        The nodes left out are recorded in ``dropped['outside_largest_component']``."""
        return self._keep(self.component == 0, "outside_largest_component")

    def subnetwork(self, nodes: Any) -> Skyway:
        """A new skyway of the given nodes (node indices, or a boolean mask over the nodes) and
        the roads between them, with their wind. The nodes left out are recorded in
        ``dropped['outside_subnetwork']``. The result may have several components
        (:meth:`largest_component`)."""
        a = np.asarray(nodes)
        if a.dtype == bool:
            if a.shape != (self.n_nodes,):
                raise InputError(f"nodes: a mask needs shape ({self.n_nodes},), got {a.shape}", arg="nodes")
            mask = a
        else:
            if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
                raise InputError("nodes: expected node indices (1-d integers) or a boolean mask", arg="nodes")
            if a.size and (a.min() < 0 or a.max() >= self.n_nodes):
                k = int(np.flatnonzero((a < 0) | (a >= self.n_nodes))[0])
                raise InputError(f"nodes[{k}] = {int(a[k])}: node indices must be in 0..{self.n_nodes}", arg="nodes",
                                 index=k)
            mask = np.zeros(self.n_nodes, dtype=bool)
            mask[a] = True
        if not mask.any():
            raise InputError("nodes: no node selected", arg="nodes")
        return self._keep(mask, "outside_subnetwork")

    def _keep(self, node_keep: np.ndarray, reason: str) -> Skyway:
        road_keep = node_keep[self.road_u] & node_keep[self.road_v]
        new_index = np.cumsum(node_keep) - 1
        dropped = dict(self.dropped)
        out_nodes = np.flatnonzero(~node_keep)
        if out_nodes.size:
            dropped[reason] = [(self.node_id(i),) for i in out_nodes.tolist()]
        hw = None if self.highway is None else self.highway[road_keep]
        if hw is not None:
            hw.setflags(write=False)
        wind = None if self._wind is None else self._wind.take(np.repeat(road_keep, 2))
        return Skyway(
            node_ids=self.node_ids[node_keep], lat=self.lat[node_keep], lon=self.lon[node_keep],
            road_u=new_index[self.road_u[road_keep]], road_v=new_index[self.road_v[road_keep]],
            length_fwd=self.length_m[0::2][road_keep], length_rev=self.length_m[1::2][road_keep],
            pads=self.pads[node_keep], charge_power_w=self.charge_power_w[node_keep],
            highway=hw, dropped=dropped, name=self.name, warn=False, wind=wind)


def _warn_here(message: str) -> None:
    warn(message)


def _restore(kwargs: dict[str, Any]) -> Skyway:
    """Unpickles a :class:`Skyway` (see ``Skyway.__reduce__``)."""
    kwargs = {k: aligned(v) for k, v in kwargs.items()}  # Dask may hand over unaligned buffers
    for k in ("node_ids", "highway"):  # kept as given by the constructor
        if isinstance(kwargs[k], np.ndarray):
            kwargs[k].setflags(write=False)
    return Skyway(**kwargs, warn=False)
