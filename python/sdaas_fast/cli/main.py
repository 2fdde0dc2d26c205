"""The ``sdaas`` command: select services on a skyway network, show formation tables, describe
networks.

    sdaas select                       # the shipped Copenhagen 2,732-node network, paper wind, seed 0
    sdaas select porto_drive_edges.csv.gz --wind field --wind-speed 9 --wind-from 250 -o out.parquet
    sdaas formations
    sdaas info copenhagen-full

A user error (missing file, bad column, bad option value) prints one line
``sdaas: error: ...`` on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import os
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, NoReturn, TextIO

import numpy as np

__all__ = ["main", "load_network", "read_wind_csv"]

PROG = "sdaas"
DEFAULT_NETWORK = "copenhagen-2732"
EXIT_USAGE = 2


class UserError(Exception):
    """An error in what the user asked for; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{PROG}: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(EXIT_USAGE)


# ----------------------------------------------------------------------------- progress
class _Stage:
    """Shows an elapsed-time indicator on stderr for a step that lasts more than ``delay`` s."""

    def __init__(self, label: str, enabled: bool, delay: float = 1.0) -> None:
        self.label = label
        self.enabled = enabled
        self.delay = delay
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def _run(self) -> None:
        if self._done.wait(self.delay):
            return
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

        with tqdm(desc=self.label, total=None, bar_format="{desc}: {elapsed}", file=sys.stderr, leave=False) as bar:
            while not self._done.wait(0.25):
                bar.refresh()

    def __enter__(self) -> _Stage:
        if self.enabled:
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join()


def _counter(label: str, total: int, enabled: bool) -> tuple[Callable[[int], None], Callable[[], None]]:
    """A tqdm bar (shown after 1 s) and its update and close functions."""
    if not enabled:
        return (lambda k: None), (lambda: None)
    from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

    bar = tqdm(desc=label, total=total, unit="service", unit_scale=True, delay=1.0, file=sys.stderr, leave=False)
    return bar.update, bar.close


def _progress_enabled(a: argparse.Namespace) -> bool:
    """Progress bars go to stderr when it is a terminal, unless --no-progress."""
    return not a.no_progress and sys.stderr.isatty()


# ----------------------------------------------------------------------------- inputs
def _floats_list(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    return vals


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _one_or_list(vals: list[float] | None) -> float | list[float] | None:
    if vals is None:
        return None
    return vals[0] if len(vals) == 1 else vals


def load_network(spec: str | None, nodes: str | None = None, *, progress: bool = False) -> Any:
    """A :class:`~sdaas_fast.Skyway` from a shipped network name, a CSV pair, a GraphML file or
    an OSM XML file (through osmnx)."""
    from . import datasets
    from .skyway import Skyway

    name = spec or DEFAULT_NETWORK
    if name in datasets.NETWORKS and nodes is None and not Path(name).exists():
        with _Stage(f"loading {name}", progress):
            return datasets.load(name)
    p = Path(name)
    low = p.name.lower()
    if low.endswith((".graphml", ".graphml.gz", ".graphml.bz2")):
        with _Stage(f"reading {p.name}", progress):
            return Skyway.read_graphml(p)
    if low.endswith((".osm", ".osm.bz2", ".osm.xml", ".osm.gz")):
        if not p.exists():
            raise FileNotFoundError(f"{p}: no such file")
        try:
            import osmnx as ox  # type: ignore[import-untyped, unused-ignore]
        except ImportError:
            raise UserError(f"{p}: reading OSM XML needs osmnx: pip install 'sdaas-fast[osm]'") from None
        with _Stage(f"building the graph of {p.name} with osmnx", progress):
            G = _osm_graph(ox, p)
            return Skyway.from_networkx(G, name=p.name.split(".")[0])
    if low.endswith((".csv", ".csv.gz")):
        edges = p
        if "_nodes." in low and nodes is None:  # given the nodes file: find the edges beside it
            edges = p.with_name(p.name.replace("_nodes.", "_edges."))
            nodes = str(p)
        elif nodes is None and "_edges." in low:
            cand = p.with_name(p.name.replace("_edges.", "_nodes."))
            nodes = str(cand) if cand.exists() else None
        if not edges.exists():
            raise FileNotFoundError(f"{edges}: no such file")
        with _Stage(f"reading {edges.name}", progress):
            return Skyway.from_csv(nodes, edges)
    for suffix in ("_edges.csv.gz", "_edges.csv"):  # a stem such as data/porto_drive
        e = p.with_name(p.name + suffix)
        if e.exists():
            nd = nodes or str(e.with_name(e.name.replace("_edges.", "_nodes.")))
            with _Stage(f"reading {e.name}", progress):
                return Skyway.from_csv(nd if Path(nd).exists() else None, e)
    if p.exists():
        raise UserError(f"{p}: unknown network format; use a CSV pair (*_nodes.csv[.gz], *_edges.csv[.gz]), "
                        ".graphml or .osm[.bz2]")
    raise FileNotFoundError(f"{name}: no such file, and not a shipped network ({', '.join(datasets.available())})")


def _osm_graph(ox: Any, path: Path) -> Any:
    """osmnx.graph_from_xml; when osmnx refuses ways whose nodes were clipped off the extract
    (osmnx >= 2), drops those node references with a warning (how many) and tries again."""
    try:
        return ox.graph_from_xml(path)
    except ValueError as err:
        if "missing nodes" not in str(err):
            raise ValueError(f"{path}: osmnx: {err}") from None
    import bz2
    import gzip
    import tempfile
    import xml.etree.ElementTree as ET

    raw = path.read_bytes()
    if raw[:3] == b"BZh":
        raw = bz2.decompress(raw)
    elif raw[:2] == b"\x1f\x8b":
        raw = gzip.decompress(raw)
    root = ET.fromstring(raw)
    ids = {nd.get("id") for nd in root.iter("node")}
    dropped = 0
    ways = set()
    for way in root.iter("way"):
        for nd in list(way.findall("nd")):
            if nd.get("ref") not in ids:
                way.remove(nd)
                dropped += 1
                ways.add(way.get("id"))
    warnings.warn(f"{path.name}: {dropped} node references of {len(ways)} ways point outside the extract "
                  "(clipped); dropped them so that osmnx can build the graph", UserWarning, stacklevel=2)
    with tempfile.TemporaryDirectory() as d:
        clean = Path(d) / "clean.osm"
        ET.ElementTree(root).write(clean, encoding="utf-8", xml_declaration=True)
        return ox.graph_from_xml(clean)


def read_wind_csv(sky: Any, path: str) -> Any:
    """Measured wind from a CSV: ``speed_mps`` and either ``direction`` (front/right/left or code
    0..2) or ``from_bearing_deg``; keyed by ``u,v`` node-id columns, or one row per service in
    the skyway's order when there are none."""
    from .skyway import Skyway, _parse_float_column, _parse_ids, _read_csv_columns
    from .wind_synth import measured_wind

    cols = _read_csv_columns(path, "wind", {"speed": ("speed_mps", "wind_speed_mps", "speed")},
                             {"direction": ("direction", "wind_dir"), "from": ("from_bearing_deg", "wind_from_deg"),
                              "u": ("u",), "v": ("v",)})
    if ("direction" in cols) == ("from" in cols):
        raise UserError(f"wind file {path}: needs exactly one of the columns 'direction' or 'from_bearing_deg'")
    speed = _parse_float_column(cols["speed"], "wind", path, "speed_mps")
    n = sky.n_services
    if "u" in cols and "v" in cols:
        ids = sky.node_ids
        (eu, ev) = _parse_ids(cols["u"], cols["v"])
        if ids.dtype == object:
            eu = np.array([str(x) for x in cols["u"].tolist()], dtype=object)
            ev = np.array([str(x) for x in cols["v"].tolist()], dtype=object)
        iu = Skyway._lookup(ids, eu, "wind file u")
        iv = Skyway._lookup(ids, ev, "wind file v")
        key = sky.u * max(sky.n_nodes, 1) + sky.v
        order = np.argsort(key)
        q = iu * max(sky.n_nodes, 1) + iv
        pos = np.minimum(np.searchsorted(key[order], q), max(n - 1, 0))
        found = key[order][pos] == q if n else np.zeros(q.size, bool)
        if not np.all(found):
            i = int(np.argmax(~found))
            raise UserError(f"wind file {path}: row {i + 1} ({cols['u'][i]}, {cols['v'][i]}) is not a service of the network")
        svc = order[pos]
        counts = np.bincount(svc, minlength=n)
        if np.any(counts > 1):
            s = int(np.argmax(counts > 1))
            raise UserError(f"wind file {path}: service {s} ({ids[sky.u[s]]}, {ids[sky.v[s]]}) has {counts[s]} rows")
        if np.any(counts == 0):
            miss = np.flatnonzero(counts == 0)
            raise UserError(f"wind file {path}: no wind for {miss.size} of {n} services, e.g. "
                            f"({ids[sky.u[miss[0]]]}, {ids[sky.v[miss[0]]]})")
        inv = np.empty(n, dtype=np.int64)
        inv[svc] = np.arange(n)
    else:
        if speed.size != n:
            raise UserError(f"wind file {path}: has {speed.size} rows but the network has {n} services "
                            "(add u,v columns to key rows by node ids)")
        inv = np.arange(n)
    if "direction" in cols:
        d = cols["direction"][inv]
        dirs: Any = d.astype(np.int64) if np.all(np.char.isdigit(d)) else np.array(d.tolist(), dtype=object)
        return measured_wind(sky, speed[inv], direction=dirs)
    bearing = _parse_float_column(cols["from"], "wind", path, "from_bearing_deg")
    return measured_wind(sky, speed[inv], from_bearing_deg=bearing[inv])


# ----------------------------------------------------------------------------- output
def _fmt_int(x: int) -> str:
    return f"{x:,}"


def _print_kv(out: TextIO, rows: Sequence[tuple[str, Any]]) -> None:
    w = max((len(k) for k, _ in rows), default=0)
    for k, v in rows:
        out.write(f"{k.ljust(w)}  {v}\n")


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and x != x:
        return None
    return x


# ----------------------------------------------------------------------------- commands
def _cmd_select(a: argparse.Namespace) -> int:
    from .formation import FormationTable
    from .swarm import Swarm
    from .wind_synth import field_wind, paper_wind

    progress = _progress_enabled(a)
    sky = load_network(a.network, a.nodes, progress=progress)
    if a.largest_component:
        sky = sky.largest_component()
    table = FormationTable.load(a.table) if a.table else FormationTable.paper()
    swarm_kw: dict[str, Any] = {"n_drones": table.n_drones}
    for opt, key in (("speed", "speed_mps"), ("battery_mah", "battery_mah"), ("voltage", "voltage_v"),
                     ("drone_mass", "drone_mass_kg"), ("base_power", "base_power_w")):
        val = getattr(a, opt)
        if val is not None:
            swarm_kw[key] = val
    for opt, key in (("payload", "payload_kg"), ("battery_level", "battery_level"), ("reserve", "reserve")):
        val = _one_or_list(getattr(a, opt))
        if val is not None:
            swarm_kw[key] = val
    swarm = Swarm(**swarm_kw)
    if a.wind_file and a.wind != "measured":
        if a.wind_explicit:
            raise UserError("--wind-file gives measured wind; use it with --wind measured (or leave --wind out)")
        a.wind = "measured"
    if a.wind == "paper":
        sky.wind = paper_wind(sky, seed=a.seed, weights=a.beaufort_weights, direction_weights=a.direction_weights)
    elif a.wind == "field":
        sky.wind = field_wind(sky, speed_mps=a.wind_speed, from_bearing_deg=a.wind_from, seed=a.seed,
                              speed_variation=a.speed_variation, direction_variation_deg=a.direction_variation,
                              length_scale_m=a.length_scale)
    else:
        if not a.wind_file:
            raise UserError("--wind measured needs --wind-file FILE (CSV with speed_mps and direction or from_bearing_deg)")
        sky.wind = read_wind_csv(sky, a.wind_file)
    with _Stage("selecting", progress):
        res = sky.select(mode=a.mode, objective=a.objective, swarm=swarm, table=table, wind_scaling=a.wind_scaling)
    to_stdout = a.output == "-"
    info = sys.stderr if to_stdout else sys.stdout
    summary = _select_summary(sky, res, a)
    if a.output:
        fmt = a.format
        if to_stdout:
            if fmt not in (None, "csv"):
                raise UserError("--output -: only CSV can be written to standard output")
            from .skyway import write_csv

            update, close = _counter("writing CSV", sky.n_services, progress)
            try:
                write_csv(sys.stdout, sky.result_table(res), progress=update)  # type: ignore[arg-type]
            finally:
                close()
        else:
            out = Path(a.output)
            if not out.parent.exists():
                raise FileNotFoundError(f"{out.parent}: output folder does not exist")
            update, close = _counter(f"writing {out.name}", sky.n_services, progress)
            try:
                sky.write(out, res, format=fmt, progress=update)
            finally:
                close()
            summary["output"] = str(out)
    if a.json:
        info.write(json.dumps(_jsonable(summary), indent=2) + "\n")
    else:
        _print_select(info, summary)
    return 0


def _select_summary(sky: Any, res: Any, a: argparse.Namespace) -> dict[str, Any]:
    w = sky.wind
    forms, counts = np.unique(res.formation_names[res.selected], return_counts=True)
    s: dict[str, Any] = {
        "network": {"name": sky.name, "nodes": sky.n_nodes, "roads": sky.n_roads, "services": sky.n_services},
        "wind": {**w.summary(), **{k: v for k, v in w.params.items() if k in ("seed", "speed_mps", "from_bearing_deg")}},
        "mode": res.mode,
        "objective": res.objective,
        "wind_scaling": res.wind_scaling,
        "counts": res.counts(),
        "total_energy_j": res.total_energy_j(),
        "formations": {str(f): int(c) for f, c in zip(forms, counts, strict=True)},
    }
    if res.mode == "fixed":
        s["fixed_formation"] = res.fixed_formation_name
        s["fixed_wind_speed_mps"] = res.fixed_wind_speed
    if sky.n_services:
        s["median_worst_fraction"] = float(np.nanmedian(res.worst_fraction)) if np.any(np.isfinite(res.worst_fraction)) else None
    return s


def _print_select(out: TextIO, s: dict[str, Any]) -> None:
    n = s["network"]
    w = s["wind"]
    c = s["counts"]
    wind = f"{w['model']}"
    if w.get("seed") is not None:
        wind += f", seed {w['seed']}"
    if w["services"]:
        wind += f"; speed mean {w['speed_mean_mps']:.2f} m/s (min {w['speed_min_mps']:.2f}, max {w['speed_max_mps']:.2f})"
    wind += f"; front {_fmt_int(w['front'])}, right {_fmt_int(w['right'])}, left {_fmt_int(w['left'])}"
    wind += f", unsafe {_fmt_int(w['unsafe'])}"
    if w["tail"]:
        wind += f" ({_fmt_int(w['tail'])} with a tail component)"
    rows = [
        ("network", f"{n['name']}: {_fmt_int(n['nodes'])} nodes, {_fmt_int(n['roads'])} roads, {_fmt_int(n['services'])} services"),
        ("wind", wind),
        ("selection", f"{s['mode']}, objective {s['objective']}, wind scaling {s['wind_scaling']}"
                      + (f", fixed formation {s['fixed_formation']}" if s.get("fixed_formation") else "")),
        ("selected", f"{_fmt_int(c['selected'])} of {_fmt_int(c['total'])} services "
                     f"(left out: battery {_fmt_int(c['battery'])}, unsafe wind {_fmt_int(c['unsafe wind'])})"),
        ("energy", f"{s['total_energy_j'] / 1e6:.3f} MJ over the selected services"),
        ("formations", ", ".join(f"{k} {_fmt_int(v)}" for k, v in s["formations"].items()) or "-"),
    ]
    if "output" in s:
        rows.append(("output", s["output"]))
    _print_kv(out, rows)


def _cmd_formations(a: argparse.Namespace) -> int:
    from .formation import FormationTable

    table = FormationTable.load(a.table) if a.table else FormationTable.paper()
    ws = a.wind_speed if a.wind_speed is not None else table.reference_wind_speed_mps
    if not (ws >= 0 and np.isfinite(ws)):
        raise UserError(f"--wind-speed: must be a finite number >= 0 (m/s), got {ws}")
    mean = table.power_table(ws, scaling=a.wind_scaling)
    worst = np.array([[float(np.max(table.drone_power(f, d, ws, scaling=a.wind_scaling))) for d in table.directions]
                      for f in table.formations])
    best = {obj: {d: table.best_formation(d, objective=obj) for d in table.directions} for obj in ("energy", "reserve")}
    if a.json:
        sys.stdout.write(json.dumps({
            "source": table.source, "wind_speed_mps": ws, "wind_scaling": a.wind_scaling,
            "directions": list(table.directions), "formations": list(table.formations),
            "mean_drone_power_w": {f: dict(zip(table.directions, mean[i].tolist(), strict=True)) for i, f in enumerate(table.formations)},
            "worst_drone_power_w": {f: dict(zip(table.directions, worst[i].tolist(), strict=True)) for i, f in enumerate(table.formations)},
            "best": best,
        }, indent=2) + "\n")
        return 0
    out = sys.stdout
    out.write(f"formation table: {table.source or 'user table'}; {table.n_drones} drones; "
              f"wind {ws:g} m/s ({a.wind_scaling} scaling); aerodynamic power (drag + upwash/downwash), W\n")
    for title, arr in (("mean per-drone power (W) [the paper's Table 4 at 9.35 m/s]", mean),
                       ("worst-drone power (W)", worst)):
        out.write(f"\n{title}\n")
        head = "formation".ljust(10) + "".join(d.rjust(11) for d in table.directions)
        out.write(head + "\n")
        for i, f in enumerate(table.formations):
            out.write(f.ljust(10) + "".join(f"{x:11.2f}" for x in arr[i]) + "\n")
    out.write("\nbest formation per relative wind direction\n")
    out.write("objective".ljust(10) + "".join(d.rjust(11) for d in table.directions) + "\n")
    for obj in ("energy", "reserve"):
        out.write(obj.ljust(10) + "".join(best[obj][d].rjust(11) for d in table.directions) + "\n")
    out.write("(energy: least mean power, the paper's criterion; reserve: least worst-drone power)\n")
    return 0


def _cmd_info(a: argparse.Namespace) -> int:
    sky = load_network(a.network, a.nodes, progress=_progress_enabled(a))
    s = sky.summary()
    if a.json:
        sys.stdout.write(json.dumps(_jsonable(s), indent=2) + "\n")
        return 0
    rows: list[tuple[str, Any]] = [
        ("network", s["name"]),
        ("nodes", _fmt_int(s["nodes"])),
        ("roads", f"{_fmt_int(s['roads'])} ({_fmt_int(s['services'])} directed services)"),
    ]
    if s["roads"]:
        rows += [
            ("length (m)", f"min {s['length_min_m']:.1f}, median {s['length_median_m']:.1f}, mean {s['length_mean_m']:.1f}, "
                           f"p95 {s['length_p95_m']:.1f}, max {s['length_max_m']:.1f}"),
            ("total length", f"{s['length_total_km']:.1f} km"),
            ("degree", f"mean {s['degree_mean']:.2f}, max {s['degree_max']}"),
        ]
    conn = "connected" if s["components"] == 1 else f"{s['components']} components (largest {_fmt_int(s['largest_component_nodes'])} nodes)"
    rows.append(("connectivity", conn + (f", {s['isolated_nodes']} isolated nodes" if s["isolated_nodes"] else "")))
    rows.append(("coordinates", "yes" if s["has_coordinates"] else "no"))
    if "bbox" in s:
        b = s["bbox"]
        rows.append(("bbox", f"lat {b[0]:.5f}..{b[2]:.5f}, lon {b[1]:.5f}..{b[3]:.5f}"))
    rows.append(("stations", _fmt_int(s["stations"])))
    if s["zero_length_roads"]:
        rows.append(("zero-length", _fmt_int(s["zero_length_roads"])))
    for k, v in s.items():
        if k.startswith("dropped_"):
            rows.append((k.replace("_", " "), _fmt_int(v)))
    if s["name"] in ("copenhagen-2732", "copenhagen-full"):
        from .datasets import ATTRIBUTION

        rows.append(("data", ATTRIBUTION))
    _print_kv(sys.stdout, rows)
    return 0


def _cmd_datasets(a: argparse.Namespace) -> int:
    from . import datasets

    for name in datasets.available():
        nodes, edges = datasets.files(name)
        sys.stdout.write(f"{name}  ({edges.name}, {nodes.name})\n")
    sys.stdout.write(datasets.ATTRIBUTION + "\n")
    return 0


# ----------------------------------------------------------------------------- parser
def _network_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("network", nargs="?", default=None,
                   help=f"a shipped network (copenhagen-2732, copenhagen-full; default {DEFAULT_NETWORK}), a CSV "
                        "edges file (nodes file found beside it: *_edges.csv.gz -> *_nodes.csv.gz), a CSV stem "
                        "(data/porto_drive), a .graphml file, or an OSM XML file (.osm, .osm.bz2; needs osmnx)")
    p.add_argument("--nodes", metavar="FILE", help="the nodes CSV (id,lat,lon), when not beside the edges file")
    p.add_argument("--no-progress", action="store_true", help="never show progress bars")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sdaas`` command."""
    from . import __version__

    parser = _Parser(prog=PROG, description="Formation-aware selection of swarm-based drone delivery services (SDaaS) "
                                            "on skyway networks.",
                     epilog="Run 'sdaas COMMAND --help' for a command's options. Shipped map data "
                            "(c) OpenStreetMap contributors, ODbL 1.0.")
    parser.add_argument("--version", action="version", version=f"sdaas_fast {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("select", help="select the services a swarm can fly, and their formations",
                       description="Select directed services (two per road) and the formation for each; print a "
                                   "summary and optionally write one row per service.")
    _network_args(p)
    g = p.add_argument_group("wind")
    g.add_argument("--wind", choices=("paper", "field", "measured"), default=None,
                   help="paper: Beaufort class per service uniform 0..6, direction uniform (default); field: a "
                        "prevailing wind varying smoothly in space; measured: from --wind-file")
    g.add_argument("--seed", type=int, default=0, help="seed of the synthesized wind (default 0)")
    g.add_argument("--beaufort-weights", type=_floats_list, metavar="W0,...,W6",
                   help="paper wind: weights of Beaufort classes 0..6 (default uniform)")
    g.add_argument("--direction-weights", type=_floats_list, metavar="F,R,L",
                   help="paper wind: weights of front, right, left (default uniform)")
    g.add_argument("--wind-speed", type=_number, default=8.0, metavar="M/S", help="field wind: prevailing speed (m/s, default 8)")
    g.add_argument("--wind-from", type=_number, default=270.0, metavar="DEG",
                   help="field wind: prevailing meteorological from-bearing (degrees, 270 = westerly; default 270)")
    g.add_argument("--speed-variation", type=_number, default=0.2, metavar="F",
                   help="field wind: relative amplitude of the speed variation, in [0, 1) (default 0.2)")
    g.add_argument("--direction-variation", type=_number, default=30.0, metavar="DEG",
                   help="field wind: amplitude of the direction variation (degrees, default 30)")
    g.add_argument("--length-scale", type=_number, default=2000.0, metavar="M",
                   help="field wind: shortest wavelength of the variation (m, default 2000)")
    g.add_argument("--wind-file", metavar="CSV",
                   help="measured wind: CSV with speed_mps and direction (front/right/left) or from_bearing_deg, keyed "
                        "by u,v node ids (or one row per service in order)")
    g = p.add_argument_group("selection")
    g.add_argument("--mode", choices=("adaptive", "fixed"), default="adaptive",
                   help="adaptive: best formation per service (the paper's Algorithm 2, default); fixed: one formation "
                        "from the averaged wind (Algorithm 1)")
    g.add_argument("--objective", choices=("energy", "reserve"), default="energy",
                   help="energy: least swarm energy (the paper's, default); reserve: largest worst-drone reserve")
    g.add_argument("--wind-scaling", choices=("paper", "quadratic"), default="paper",
                   help="paper: drag doubles per Beaufort number (default); quadratic: (w / 9.35)^2")
    g.add_argument("--table", metavar="FILE", help="formation table (JSON or TOML; default: the paper's Tables 3-4)")
    g.add_argument("--largest-component", action="store_true", help="keep only the largest connected component")
    g = p.add_argument_group("swarm (default: five DJI Phantom 3, full batteries, no payload)")
    g.add_argument("--payload", type=_floats_list, metavar="KG[,KG...]", help="payload per drone (kg): one value or one per drone")
    g.add_argument("--battery-level", type=_floats_list, metavar="F[,F...]", help="battery level per drone, fraction in (0, 1]")
    g.add_argument("--reserve", type=_floats_list, metavar="F[,F...]", help="energy reserve per drone, fraction of capacity")
    g.add_argument("--speed", type=_number, metavar="M/S", help="swarm air speed (m/s, default 15.6)")
    g.add_argument("--battery-mah", type=_number, metavar="MAH", help="battery capacity (mAh, default 4480)")
    g.add_argument("--voltage", type=_number, metavar="V", help="battery voltage (V, default 15.2)")
    g.add_argument("--drone-mass", type=_number, metavar="KG", help="drone mass without payload (kg, default 1.28)")
    g.add_argument("--base-power", type=_number, metavar="W", help="base flight power of an unloaded drone (W, default 177.6)")
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="PATH",
                   help="write one row per service: .csv, .csv.gz, .parquet (needs pyarrow) or .graphml; '-' for CSV "
                        "on standard output")
    g.add_argument("--format", choices=("csv", "parquet", "graphml"), help="output format (default: from the extension)")
    g.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_select)

    p = sub.add_parser("formations", help="show the formation tables and the best formation per direction",
                       description="Mean and worst-drone aerodynamic power per formation and relative wind direction, "
                                   "and the best formation per direction for both objectives.")
    p.add_argument("--table", metavar="FILE", help="formation table (JSON or TOML; default: the paper's)")
    p.add_argument("--wind-speed", type=_number, metavar="M/S", help="wind speed (m/s; default: the table's reference, 9.35)")
    p.add_argument("--wind-scaling", choices=("paper", "quadratic"), default="paper", help="wind scaling (default paper)")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=_cmd_formations)

    p = sub.add_parser("info", help="describe a network: sizes, lengths, connectivity",
                       description="Sizes, segment length statistics, connectivity, stations and dropped items of a network.")
    _network_args(p)
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("datasets", help="list the shipped networks", description="List the shipped networks and their attribution.")
    p.set_defaults(func=_cmd_datasets)

    from . import cli_route

    cli_route.add_parser(sub)

    p = sub.add_parser("reproduce", help="regenerate the paper's evaluation: figures, CSVs and report.md",
                       description="Regenerate the paper's Section 5 on the shipped 2,732-node Copenhagen network: Tables "
                                   "3 and 4 beside the printed values, drag across Beaufort numbers, energy of Fixed vs "
                                   "Adaptive by distance and by wind speed, execution time against network size (up to "
                                   "10,000,000 services, and Porto when ../shared has it), and a map. Seeded and "
                                   "deterministic except for the timings. Needs matplotlib (the 'plot' extra).")
    p.add_argument("--out", required=True, metavar="DIR", help="folder to write the figures, CSVs and report.md into")
    p.add_argument("--seed", type=int, default=2020, help="seed of the synthesized wind (default 2020)")
    p.add_argument("--quick", action="store_true", help="small sizes only (seconds, for testing)")
    p.add_argument("--porto", metavar="EDGES_CSV",
                   help="the Porto edges file (default: ../shared/data/networks/porto_drive_edges.csv.gz when found; "
                        "'none' to leave it out)")
    p.add_argument("--max-services", type=int, default=10_000_000, metavar="N",
                   help="largest synthetic service array to time (default 10,000,000)")
    p.add_argument("--no-progress", action="store_true", help="never show the progress bar")
    p.set_defaults(func=_cmd_reproduce)
    return parser


def _cmd_reproduce(a: argparse.Namespace) -> int:
    from .reproduce import Settings, find_porto, reproduce

    if a.porto is None:
        porto = find_porto()
    elif a.porto.lower() == "none":
        porto = None
    else:
        porto = Path(a.porto)
        if not porto.is_file():
            raise UserError(f"--porto: {porto}: no such file")
    if a.max_services < 1:
        raise UserError("--max-services must be >= 1")
    base = Settings.quick() if a.quick else Settings()
    sizes = tuple(n for n in base.synthetic_sizes if n <= a.max_services)
    st = Settings(**{**base.__dict__, "seed": a.seed, "porto": None if a.quick else porto,
                     "synthetic_sizes": sizes, "progress": _progress_enabled(a)})
    report = reproduce(a.out, st)
    files = sorted(p.name for p in report.parent.iterdir() if p.suffix in (".png", ".csv", ".md"))
    print(f"wrote {len(files)} files to {report.parent}: {', '.join(files)}")
    print(f"report: {report}")
    return 0


def _one_line(e: BaseException) -> str:
    msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        msg = f"{e.filename}: {e.strerror}"
    return " ".join(str(msg).split()) or type(e).__name__


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    sys.stderr.write(f"{PROG}: warning: {' '.join(str(message).split())}\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sdaas`` command; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    a = parser.parse_args(args)
    a.wind_explicit = getattr(a, "wind", None) is not None
    if getattr(a, "command", None) == "select" and a.wind is None:
        a.wind = "paper"
    old = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = _show_warning
            rc: int = a.func(a)
            return rc
    except BrokenPipeError:  # the reader of our output went away (e.g. piped into head)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (UserError, ValueError, TypeError, FileNotFoundError, KeyError, OSError, ImportError) as e:
        sys.stderr.write(f"{PROG}: error: {_one_line(e)}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: interrupted\n")
        return 130
    finally:
        warnings.showwarning = old


if __name__ == "__main__":
    sys.exit(main())
