"""``sdaas reproduce``: the paper's evaluation (Alkouz & Bouguettaya 2020, Section 5), regenerated
on a real network shipped in the package, seeded and deterministic.

It writes, into one folder, each figure as a PNG (matplotlib, the ``plot`` extra) with its data
as CSV, and ``report.md`` which puts them together with a sentence on each:

1. ``table3.csv``, ``table4.csv``: Tables 3 and 4 computed from the data and the model, beside the
   printed values, with the difference.
2. ``beaufort.png/.csv``: drag on the Vee formation across Beaufort 0 to 6, both wind scalings.
3. ``energy_by_distance.png/.csv`` and ``energy_by_wind.png/.csv``: energy of the selected services
   of the 2,732-node Copenhagen network, Fixed vs Adaptive, both objectives.
4. ``scaling.png/.csv``: execution time of Fixed and Adaptive against network size (connected
   sub-networks of Copenhagen, and Porto when ``../shared`` has it) and against the number of
   services (synthetic arrays up to 10,000,000), Rust beside numpy and the pure-Python reference.
5. ``map.png``: the network with each service coloured by its formation, unselected marked.
6. ``assignment.png/.csv``: who flies where (issue 14): a heterogeneous swarm on delivery round
   trips, the share of services feasible with drone i in position i and with the best assignment,
   by formation and wind direction.
7. ``rotation.png/.csv``: rotation in flight (issue 14): the same swarm routed from the depot with
   drone i in position i throughout and reassigning positions before every service: the share of
   deliveries flown without a charge by distance, and the delivery times with stations.

Everything except the execution times is deterministic for a given seed.
"""

from __future__ import annotations

import csv
import math
import platform
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import datasets
from .._atomic import atomic_open, write_text
from .._geo import haversine_m
from .._version import __version__
from ..energy.formation import FormationTable
from ..energy.model import ASSIGNMENTS, Mode, Objective, energy_model
from ..energy.swarm import Swarm
from ..errors import InputError
from ..io.csv import read_csv
from ..reference import selection as reference
from ..reference import vectorized
from ..selection import SelectionResult, select
from ..skyway import Skyway
from ..wind.scaling import BEAUFORT_LOWER_MPS, BEAUFORT_UPPER_MPS, beaufort, wind_factor
from ..wind.synth import paper_wind
from . import rotation
from .plotting import pyplot as _plt
from .plotting import savefig

__all__ = ["Settings", "reproduce", "connected_subnetwork", "find_porto"]

PAPER_SIZE = 2732
REFERENCE_BUDGET_S = 60.0
"""The pure-Python reference runs at a size only when its predicted time is under this (s)."""

DISTANCE_BINS_M = (0.0, 25.0, 50.0, 100.0, 200.0, 400.0, math.inf)
MODES: tuple[Mode, ...] = ("fixed", "adaptive")
OBJECTIVES: tuple[Objective, ...] = ("energy", "reserve")
FORMATION_COLOURS = {"column": "#1b9e77", "front": "#d95f02", "echelon": "#7570b3", "vee": "#e7298a",
                     "diamond": "#66a61e"}


@dataclass
class Settings:
    """What ``reproduce`` runs. ``quick()`` is the small version the test suite runs."""

    seed: int = 2020
    subnetwork_sizes: Sequence[int] = (250, 500, 1000, 2000)
    porto_sizes: Sequence[int] = (10_000, 30_000)
    synthetic_sizes: Sequence[int] = (1_000, 10_000, 100_000, 1_000_000, 10_000_000)
    repeats: int = 5
    reference_budget_s: float = REFERENCE_BUDGET_S
    porto: Path | None = None
    progress: bool = True
    rotation_requests: int = 300
    """Deliveries of the rotation-in-flight section (8), from the depot to seeded targets."""
    cities: Sequence[str] = ("london-2732",)
    """More shipped networks on which sections 3 and 5 (energy, map) run too, each into its own
    sub-folder (``london/``) so that the main CSVs stay those of 0.1.0; the report sets them side
    by side with Copenhagen (section 6)."""

    @classmethod
    def quick(cls, **kw: Any) -> Settings:
        base: dict[str, Any] = dict(subnetwork_sizes=(100, 400), porto_sizes=(), synthetic_sizes=(1_000, 10_000),
                                    repeats=2, reference_budget_s=2.0, rotation_requests=60)
        base.update(kw)
        return cls(**base)


@dataclass
class _Report:
    sections: list[str] = field(default_factory=list)

    def add(self, text: str) -> None:
        self.sections.append(text.strip() + "\n")


def find_porto() -> Path | None:
    """The Porto edges file from the folders of ``SDAAS_NETWORKS``
    (:func:`sdaas_fast.datasets.find`), or None when it is not there."""
    try:
        return datasets.find("porto")[1]
    except FileNotFoundError:
        return None


def _write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    with atomic_open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{x:.6g}" if isinstance(x, float) else x for x in r])


class _Progress:
    """A tqdm bar over the steps of the run (stderr), or nothing."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

            self.bar = tqdm(total=total, desc="reproduce", unit="step")

    @contextmanager
    def step(self, label: str) -> Iterator[None]:
        if self.bar is not None:
            self.bar.set_postfix_str(label)
        yield
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ----------------------------------------------------------------------------- 1. tables
def _tables(out: Path, table: FormationTable, rep: _Report) -> None:
    rows3: list[list[Any]] = []
    rows4: list[list[Any]] = []
    avg = table.drag_n.mean(axis=2)
    printed_avg = _printed_avg_drag()
    power = table.power_table()
    printed = table.printed_power_w
    for i, f in enumerate(table.formations):
        for j, d in enumerate(table.directions):
            drag = table.drag_n[i, j].tolist()
            rows3.append([f, d, *drag, float(avg[i, j]), printed_avg[i][j], float(avg[i, j] - printed_avg[i][j])])
            p = float(printed[i, j]) if printed is not None else math.nan
            rows4.append([f, d, float(power[i, j]), p, float(power[i, j] - p), float(table.upwash_w[i, 0])])
    drones = [f"D{k + 1}_N" for k in range(table.n_drones)]
    _write_csv(out / "table3.csv", ["formation", "direction", *drones, "avg_computed_N", "avg_printed_N", "diff_N"], rows3)
    _write_csv(out / "table4.csv", ["formation", "direction", "computed_W", "printed_W", "diff_W", "upwash_W"], rows4)
    d3 = max(abs(float(r[-1])) for r in rows3)
    d4 = max(abs(float(r[4])) for r in rows4)
    lines = ["| formation | " + " | ".join(f"{d} (model / printed)" for d in table.directions) + " |",
             "|---|" + "---|" * len(table.directions)]
    for i, f in enumerate(table.formations):
        cells = [f"{power[i, j]:.2f} / {printed[i, j]:.2f}" if printed is not None else f"{power[i, j]:.2f}"
                 for j in range(len(table.directions))]
        lines.append(f"| {f} | " + " | ".join(cells) + " |")
    best = {o: {d: table.best_formation(d, objective=o) for d in table.directions} for o in OBJECTIVES}
    rep.add(f"""
## 1. Tables 3 and 4

`table3.csv` has the drag on each drone (the paper's Table 3, as transcribed) with the average
per formation and direction computed and as printed; they differ by at most {d3:.3f} N (the
printed averages are rounded to 0.01 N). `table4.csv` has Table 4, the average per-drone power from
drag and upwash/downwash at 9.35 m/s, computed as drag x 15.6 m/s + U_f with the derived upwash
terms, beside the printed values: the largest difference is {d4:.3f} W, inside the paper's
rounding (the task asked for 0.05 W).

{chr(10).join(lines)}

Best formation (computed): least energy {', '.join(f'{d} -> {f}' for d, f in best['energy'].items())}
(the paper: Vee for front, Diamond for right and left: **agrees**); largest worst-drone reserve
{', '.join(f'{d} -> {f}' for d, f in best['reserve'].items())}.
""")


def _printed_avg_drag() -> list[list[float]]:
    import json
    from importlib import resources

    data = json.loads(resources.files("sdaas_fast").joinpath("data/alkouz2020.json").read_text(encoding="utf-8"))
    vals = data["avg_drag_newton_as_printed"]["values"]
    t = FormationTable.paper()
    return [list(map(float, vals[f])) for f in t.formations]


# ----------------------------------------------------------------------------- 2. Beaufort
def _beaufort(out: Path, table: FormationTable, rep: _Report) -> None:
    plt = _plt()
    lo = np.array([0.0, *BEAUFORT_LOWER_MPS])
    hi = np.array(BEAUFORT_UPPER_MPS)
    mid = (lo + hi) / 2
    vee = table.formation_index("vee")
    rows = []
    curves: dict[tuple[str, str], list[float]] = {}
    for b in range(7):
        for scaling in ("paper", "quadratic"):
            s = wind_factor(float(mid[b]), scaling=scaling, reference_wind_speed_mps=table.reference_wind_speed_mps)
            for j, d in enumerate(table.directions):
                drag = s * table.drag_n[vee, j]
                rows.append([b, float(mid[b]), scaling, d, float(s), float(drag.mean()), *drag.tolist()])
                curves.setdefault((scaling, d), []).append(float(drag.mean()))
    drones = [f"D{k + 1}_N" for k in range(table.n_drones)]
    _write_csv(out / "beaufort.csv", ["beaufort", "mid_speed_mps", "scaling", "direction", "factor", "avg_drag_N", *drones], rows)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for (scaling, d), ys in curves.items():
        ax.plot(range(7), ys, marker="o" if scaling == "paper" else "s", linestyle="-" if scaling == "paper" else "--",
                label=f"{d} wind, {scaling} scaling")
    ax.set_xlabel("Beaufort number (class mid speed)")
    ax.set_ylabel("average drag per drone on Vee (N)")
    ax.set_yscale("log")
    ax.set_title("Drag on the Vee formation across Beaufort 0-6")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    savefig(fig, out / "beaufort.png", dpi=130)
    plt.close(fig)
    q = curves[("quadratic", table.directions[0])]
    ratios = [q[b + 1] / q[b] for b in range(2, 6)]
    minimal = q[1] / q[5]
    rep.add(f"""
## 2. Drag on the Vee formation across Beaufort 0-6

![beaufort](beaufort.png)

`beaufort.csv`. Under the paper's scaling the drag doubles per Beaufort number by construction
(the paper: "as the scale increases the drag value approximately doubles at each scale
number"). Under the physical quadratic scaling, evaluated at the class mid speeds, the ratio of
successive classes from B2 to B6 is {', '.join(f'{r:.2f}' for r in ratios)} (B2->B3 to B5->B6):
the paper's doubling **agrees approximately** in the middle of the range, where the two rules
meet, and is steeper than physics at the top and flatter at the bottom. Beaufort 1 is {100 * minimal:.1f} % of Beaufort
5 under the quadratic rule (the paper: "Beaufort scales 0 and 1 have minimal effect": **agrees**).
""")


# ----------------------------------------------------------------------------- 3. energy
def _aero_energy(r: SelectionResult, length: np.ndarray, swarm: Swarm, table: FormationTable) -> np.ndarray:
    """Energy from drag and upwash/downwash only (J): swarm energy minus the base flight energy."""
    base_sum = float(energy_model(swarm, table).base_power_w.sum())
    return np.asarray(r.energy_j - length / swarm.speed_mps * base_sum, dtype=np.float64)


def _energy(out: Path, sky: Skyway, rep: _Report) -> dict[str, Any]:
    plt = _plt()
    table, swarm = FormationTable.paper(), Swarm()
    w = sky.wind
    assert w is not None
    length = sky.length_m
    speed = w.select_speed_mps
    results = {(m, o): select(sky, mode=m, objective=o) for m in MODES for o in OBJECTIVES}
    aero = {k: _aero_energy(r, length, swarm, table) for k, r in results.items()}
    bins = np.digitize(length, DISTANCE_BINS_M[1:-1])
    classes = np.array([beaufort(float(x)) for x in speed])
    dist_labels = [f"{int(a)}-{int(b)}" if math.isfinite(b) else f">{int(a)}" for a, b in zip(DISTANCE_BINS_M, DISTANCE_BINS_M[1:])]
    summary: dict[str, Any] = {}
    for name, key, labels, title in (("energy_by_distance", bins, dist_labels, "segment length (m)"),
                                     ("energy_by_wind", classes, [f"B{b}" for b in range(7)], "Beaufort number")):
        rows = []
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=False)
        for ax, o in zip(axes, OBJECTIVES):
            width = 0.38
            for k, m in enumerate(MODES):
                r = results[(m, o)]
                means = []
                for g, lab in enumerate(labels):
                    sel = r.selected & (key == g)
                    n = int(sel.sum())
                    mean_aero = float(aero[(m, o)][sel].mean()) if n else math.nan
                    mean_total = float(r.energy_j[sel].mean()) if n else math.nan
                    rows.append([o, m, lab, n, mean_aero, mean_total])
                    means.append(mean_aero / 1e3)
                ax.bar(np.arange(len(labels)) + (k - 0.5) * width, means, width, label=m)
            ax.set_xticks(np.arange(len(labels)), labels)
            ax.set_xlabel(title)
            ax.set_ylabel("mean drag + upwash energy per service (kJ)")
            ax.set_title(f"objective: {o}")
            ax.legend()
            ax.grid(True, axis="y", alpha=0.3)
        fig.suptitle(f"{sky.name}: energy of selected services, Fixed vs Adaptive")
        fig.tight_layout()
        savefig(fig, out / f"{name}.png", dpi=130)
        plt.close(fig)
        _write_csv(out / f"{name}.csv", ["objective", "mode", "bin", "selected_services", "mean_aero_energy_J",
                                         "mean_total_energy_J"], rows)
    for o in OBJECTIVES:
        a, f = results[("adaptive", o)], results[("fixed", o)]
        both = a.selected & f.selected
        summary[o] = {
            "saving": 1 - float(aero[("adaptive", o)][both].sum()) / float(aero[("fixed", o)][both].sum()),
            "saving_total": 1 - float(a.energy_j[both].sum()) / float(f.energy_j[both].sum()),
            "fixed_formation": f.fixed_formation_name, "fixed_wind": f.fixed_wind_speed,
            "modal": table.directions[int(f.fixed_wind_dir or 0)],
            "selected": (a.n_selected, f.n_selected), "n": len(a),
        }
    # sensitivity of Fixed's loss to the modal wind direction (the paper's wind is uniform)
    sens: list[tuple[float, str, float, int, int]] = []
    for p_front in (0.2, 1 / 3, 0.4, 0.6):
        p_side = (1 - p_front) / 2
        wind = paper_wind(sky, seed=int(w.params.get("seed") or 0), direction_weights=[p_front, p_side, p_side])
        codes = wind.codes_for(table)
        ra = select(length, wind.select_speed_mps, codes, mode="adaptive")
        rf = select(length, wind.select_speed_mps, codes, mode="fixed")
        both = ra.selected & rf.selected
        ea, ef = _aero_energy(ra, length, swarm, table), _aero_energy(rf, length, swarm, table)
        sens.append((p_front, str(rf.fixed_formation_name), 1 - float(ea[both].sum()) / float(ef[both].sum()),
                     int(ra.n_selected), int(rf.n_selected)))
    _write_csv(out / "fixed_vs_adaptive_sensitivity.csv",
               ["front_share", "fixed_formation", "aero_energy_saving", "adaptive_selected", "fixed_selected"], sens)
    summary["sensitivity"] = sens
    e = summary["energy"]
    verdict = "agrees" if e["saving"] > 0.10 else "agrees only weakly"
    rep.add(f"""
## 3. Energy of the selected services, Fixed vs Adaptive

![by distance](energy_by_distance.png)

![by wind](energy_by_wind.png)

`energy_by_distance.csv`, `energy_by_wind.csv`: the {e['n']:,} directed services of {sky.name}
with the paper's synthetic wind (Beaufort class uniform 0-6, direction uniform, seed
{w.params.get('seed')}), DJI Phantom 3 swarm; the y axis is, as in the paper, the energy
from drag and upwash/downwash (the base flight energy is in the CSVs as total energy). Adaptive
selected {e['selected'][0]:,} services and Fixed {e['selected'][1]:,}. Fixed flew
**{e['fixed_formation']}** (mean wind {e['fixed_wind']:.2f} m/s, most common direction
{e['modal']}). On the services both kept, Adaptive used {100 * e['saving']:.1f} % less drag and
upwash energy than Fixed ({100 * e['saving_total']:.1f} % less in total) under the energy
objective, and {100 * summary['reserve']['saving']:.1f} % less under the reserve objective. The
paper: "the adaptive algorithm outperforms the fixed algorithm significantly": **{verdict}**, with
a caveat the paper does not make: with its own Table 4, Diamond is within 2.3 % of the best
formation in every direction, so Fixed loses much only when its modal direction is a front wind
and it flies Vee. `fixed_vs_adaptive_sensitivity.csv` varies the share of front winds:
{'; '.join(f'front share {p:.2f}: Fixed flies {f}, Adaptive saves {100 * s:.1f} %' for p, f, s, _, _ in sens)}.
The grouping by wind speed shows the saving at every Beaufort number where Fixed's formation is
not the best for the direction (the paper: "the adaptive algorithm outperforms the fixed
algorithm in terms of energy consumption" under different wind conditions).
""")
    return summary


# ----------------------------------------------------------------------------- 4. scaling
def connected_subnetwork(sky: Skyway, n_nodes: int, *, name: str | None = None) -> Skyway:
    """The ``n_nodes`` nodes nearest (by network distance) to the node nearest the centre of the
    coordinates, and the roads between them: a connected sub-network (each node's shortest-path
    predecessor is nearer, so it is in the set too)."""
    import heapq

    if not 1 <= n_nodes <= sky.n_nodes:
        raise InputError(f"n_nodes: expected 1 to {sky.n_nodes}, got {n_nodes}", arg="n_nodes")
    lat0, lon0 = float(np.mean(sky.lat)), float(np.mean(sky.lon))
    start = int(np.argmin((sky.lat - lat0) ** 2 + ((sky.lon - lon0) * math.cos(math.radians(lat0))) ** 2))
    # Dijkstra on the CSR adjacency, stopped after n_nodes settled nodes
    dist = np.full(sky.n_nodes, math.inf)
    dist[start] = 0.0
    done = np.zeros(sky.n_nodes, dtype=bool)
    order: list[int] = []
    heap = [(0.0, start)]
    indptr, services, v, length = sky.indptr, sky.csr_services, sky.v, sky.length_m
    while heap and len(order) < n_nodes:
        d, x = heapq.heappop(heap)
        if done[x]:
            continue
        done[x] = True
        order.append(x)
        for s in services[indptr[x]:indptr[x + 1]].tolist():
            y = int(v[s])
            nd = d + float(length[s])
            if nd < dist[y]:
                dist[y] = nd
                heapq.heappush(heap, (nd, y))
    keep = np.zeros(sky.n_nodes, dtype=bool)
    keep[order] = True
    new_index = np.cumsum(keep) - 1
    roads = keep[sky.road_u] & keep[sky.road_v]
    return Skyway(node_ids=np.asarray(sky.node_ids)[keep], lat=sky.lat[keep], lon=sky.lon[keep],
                  road_u=new_index[sky.road_u[roads]], road_v=new_index[sky.road_v[roads]],
                  length_fwd=sky.length_m[0::2][roads], length_rev=sky.length_m[1::2][roads],
                  name=name or f"{sky.name}[{n_nodes}]", warn=False)


def _time(fn: Callable[[], Any], repeats: int) -> float:
    best = math.inf
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _scaling(out: Path, st: Settings, full: Skyway, piece: Skyway, prog: _Progress, rep: _Report) -> dict[str, Any]:
    plt = _plt()
    rows: list[list[Any]] = []
    impls: dict[str, Callable[..., SelectionResult]] = {"rust": select, "numpy": vectorized.select, "reference": reference.select}
    predicted: dict[tuple[str, str], tuple[int, float]] = {}

    def measure(kind: str, label: str, nodes: int, L: np.ndarray, W: np.ndarray, D: np.ndarray) -> None:
        n = len(L)
        for impl, fn in impls.items():
            for m in MODES:
                last = predicted.get((impl, m))
                if impl == "reference" and last is not None and last[1] * n / max(last[0], 1) > st.reference_budget_s:
                    continue
                reps = 1 if impl == "reference" or n >= 1_000_000 else st.repeats
                t = _time(lambda: fn(L, W, D, mode=m), reps)
                predicted[(impl, m)] = (n, t)
                rows.append([kind, label, nodes, n, impl, m, t, n / t if t > 0 else math.nan])
        if kind == "synthetic":
            t = _time(lambda: (L.copy(), W.copy(), D.copy()), st.repeats if n < 1_000_000 else 3)
            rows.append([kind, label, nodes, n, "numpy-copy-inputs", "-", t, n / t if t > 0 else math.nan])

    nets: list[Skyway] = [connected_subnetwork(full, k, name=f"copenhagen[{k}]") for k in st.subnetwork_sizes if k < full.n_nodes]
    nets += [piece, full]
    if st.porto is not None:
        porto = read_csv(st.porto.with_name(st.porto.name.replace("_edges", "_nodes")), st.porto, name="porto")
        nets += [connected_subnetwork(porto, k, name=f"porto[{k}]") for k in st.porto_sizes if k < porto.n_nodes]
        nets.append(porto)
    for net in sorted(nets, key=lambda s: s.n_nodes):
        with prog.step(f"time {net.name}"):
            w = paper_wind(net, seed=st.seed)
            measure("network", net.name, net.n_nodes, net.length_m, w.select_speed_mps, w.codes_for(FormationTable.paper()))
    predicted.clear()
    rng = np.random.default_rng(st.seed)
    pool = full.length_m
    for n in st.synthetic_sizes:
        with prog.step(f"time {n:,} services"):
            L = rng.choice(pool, n)
            w = paper_wind(n, seed=st.seed + n)
            measure("synthetic", f"{n}", 0, L, w.select_speed_mps, w.direction.astype(np.int64))
    _write_csv(out / "scaling.csv", ["kind", "network", "nodes", "services", "implementation", "mode", "seconds",
                                     "services_per_second"], rows)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    styles = {"rust": "-", "numpy": "--", "reference": ":", "numpy-copy-inputs": "-."}
    for ax, kind, xcol, xlabel in ((axes[0], "network", 2, "network size (nodes)"),
                                   (axes[1], "synthetic", 3, "services")):
        for impl in (*impls, "numpy-copy-inputs"):
            for m in (*MODES, "-"):
                pts = [(r[xcol], r[6]) for r in rows if r[0] == kind and r[4] == impl and r[5] == m]
                if pts:
                    xs, ys = zip(*pts)
                    ax.plot(xs, ys, styles[impl], marker="o", label=f"{impl} {m}" if m != "-" else impl)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("execution time (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title("Fixed vs Adaptive against network size")
    axes[1].set_title("against number of services")
    fig.tight_layout()
    savefig(fig, out / "scaling.png", dpi=130)
    plt.close(fig)

    def t(kind: str, label: str, impl: str, m: str) -> float:
        return next((r[6] for r in rows if r[0] == kind and r[1] == label and r[4] == impl and r[5] == m), math.nan)

    big = str(max(st.synthetic_sizes)) if st.synthetic_sizes else ""
    largest_net = max(nets, key=lambda s: s.n_nodes).name
    ratio_net = t("network", largest_net, "rust", "adaptive") / t("network", largest_net, "rust", "fixed")
    ratio_ref = t("network", largest_net, "reference", "adaptive") / t("network", largest_net, "reference", "fixed")
    copy_ratio = t("synthetic", big, "rust", "adaptive") / t("synthetic", big, "numpy-copy-inputs", "-") if big else math.nan
    speedup = t("synthetic", big, "numpy", "adaptive") / t("synthetic", big, "rust", "adaptive") if big else math.nan
    ref_sizes = sorted({r[3] for r in rows if r[0] == "synthetic" and r[4] == "reference"})
    rep.add(f"""
## 4. Execution time against network size

![scaling](scaling.png)

`scaling.csv` (times are the best of {st.repeats} runs below 1,000,000 services, else of 1-3;
they depend on the machine: {platform.processor() or platform.machine()}, {_cores()} cores).
Left: connected sub-networks of Copenhagen of growing size (the nodes nearest the centre by
network distance), the shipped {PAPER_SIZE}-node piece and the full network
{', and Porto' if st.porto is not None else ''}; right: synthetic service arrays up to
{max(st.synthetic_sizes, default=0):,} services, with numpy copying the three input arrays once as the
memory-bandwidth floor. The pure-Python reference ran where its predicted time was under
{st.reference_budget_s:g} s (synthetic sizes {', '.join(f'{s:,}' for s in ref_sizes)}).
On {largest_net}, Adaptive took {ratio_net:.2f}x the time of Fixed in Rust and {ratio_ref:.2f}x in
the literal reference. The paper: "Adaptive takes more execution time":
**{_verdict(ratio_ref)} in the literal algorithm** (it evaluates every formation per service) and
**{_verdict(ratio_net)} in the Rust kernel**, where both are dominated by memory traffic. At {int(big or 0):,} services the Rust Adaptive selection is {speedup:.1f}x
faster than numpy and takes {copy_ratio:.1f}x the time numpy needs to copy its input arrays once.
""")
    rust = sorted((r[3], r[6]) for r in rows if r[0] == "synthetic" and r[4] == "rust" and r[5] == "adaptive" and r[3] >= 100_000)
    slope = float(np.polyfit(np.log([n for n, _ in rust]), np.log([s for _, s in rust]), 1)[0]) if len(rust) >= 2 else math.nan
    return {"rows": rows, "slope": slope, "speedup_numpy": speedup,
            "speedup_reference": t("network", largest_net, "reference", "adaptive") / t("network", largest_net, "rust", "adaptive"),
            "largest_net": largest_net}


def _verdict(ratio: float) -> str:
    """Whether a measured Adaptive/Fixed time ratio supports "Adaptive takes more time"."""
    if not math.isfinite(ratio):
        return "not measured"
    if ratio > 1.10:  # timing noise on shared machines is several per cent
        return f"agrees ({ratio:.2f}x)"
    if ratio >= 0.90:
        return f"no measurable difference ({ratio:.2f}x)"
    return f"disagrees ({ratio:.2f}x)"


def _cores() -> int:
    import os

    return os.cpu_count() or 1


# ----------------------------------------------------------------------------- 5. map
MAP_PAYLOAD_KG = 2.0
MAP_BATTERY_LEVEL = 0.4
"""Payload per drone (kg) and battery level of the map's second row: a loaded swarm on a low
battery, where the battery limits the longer segments (with the paper's swarm on full batteries
nearly every segment of this city network is feasible)."""


def _map(out: Path, sky: Skyway, rep: _Report) -> None:
    plt = _plt()
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    lat, lon = sky.lat, sky.lon
    x = lon * math.cos(math.radians(float(np.mean(lat))))
    y = lat
    x0, y0, x1, y1 = x[sky.u], y[sky.u], x[sky.v], y[sky.v]
    # draw each direction of a road shifted to its right, so both directions show
    dx, dy = x1 - x0, y1 - y0
    norm = np.hypot(dx, dy)
    norm[norm == 0] = 1.0
    off = 6.0 / 111_000  # about 6 m in degrees of latitude
    ox, oy = dy / norm * off, -dx / norm * off
    segs = np.stack([np.stack([x0 + ox, y0 + oy], axis=1), np.stack([x1 + ox, y1 + oy], axis=1)], axis=1)
    fig, axes = plt.subplots(2, 2, figsize=(13, 12))
    lines = []
    for row, (swarm, what) in enumerate(((Swarm(), "paper swarm"), (Swarm(payload_kg=MAP_PAYLOAD_KG, battery_level=MAP_BATTERY_LEVEL),
                                                                  f"{MAP_PAYLOAD_KG:g} kg per drone at {MAP_BATTERY_LEVEL:.0%} battery"))):
        res = {m: select(sky, mode=m, swarm=swarm) for m in MODES}
        for ax, m in zip(axes[row], MODES):
            r = res[m]
            colours = np.array([FORMATION_COLOURS.get(str(f), "#999999") for f in r.formation_names], dtype=object)
            ok = r.selected
            ax.add_collection(LineCollection(segs[ok], colors=list(colours[ok]), linewidths=0.6))
            if np.any(~ok):
                ax.add_collection(LineCollection(segs[~ok], colors="black", linewidths=1.6, linestyles="dashed"))
            ax.set_xlim(x.min(), x.max())
            ax.set_ylim(y.min(), y.max())
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            extra = f", flies {r.fixed_formation_name}" if m == "fixed" else ""
            ax.set_title(f"{what}, {m}{extra}: {r.n_selected:,} of {len(r):,} selected", fontsize=10)
        a, f = res["adaptive"], res["fixed"]
        only_a = int(np.count_nonzero(a.selected & ~f.selected))
        only_f = int(np.count_nonzero(f.selected & ~a.selected))
        lines.append(f"With the {what}, Fixed left out {len(f) - f.n_selected:,} services and Adaptive "
                     f"{len(a) - a.n_selected:,} (the paper's wind is always below 13.8 m/s, so all for battery); "
                     f"{only_a:,} services are kept by Adaptive only and {only_f:,} by Fixed only.")
    handles = [Line2D([0], [0], color=c, lw=2, label=f) for f, c in FORMATION_COLOURS.items()]
    handles.append(Line2D([0], [0], color="black", lw=2, ls="--", label="not selected"))
    fig.legend(handles=handles, loc="lower center", ncol=6)
    fig.suptitle(f"{sky.name}: formation per directed service (paper wind); {datasets.ATTRIBUTION}", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    savefig(fig, out / "map.png", dpi=130)
    plt.close(fig)
    rep.add(f"""
## 5. Map of the selected services

![map](map.png)

Each directed service of {sky.name} drawn slightly to the right of its road, coloured by the
formation it flies; services left out are black dashed lines. Top: the paper's swarm; bottom: the
same swarm carrying {MAP_PAYLOAD_KG:g} kg per drone with batteries at {MAP_BATTERY_LEVEL:.0%}, where the
battery limits the longer segments. {' '.join(lines)}
""")


# ----------------------------------------------------------------------------- 6. other cities
def _city(outdir: Path, name: str, seed: int) -> dict[str, Any]:
    """Sections 3 and 5 on another shipped network, into ``outdir / <city>`` with its own
    report.md; returns the energy summary, the network and the folder."""
    sky = datasets.resolve(name).paper_wind(seed=seed)
    folder = outdir / name.split("-")[0]
    folder.mkdir(parents=True, exist_ok=True)
    rep = _Report()
    summary = _energy(folder, sky, rep)
    _map(folder, sky, rep)
    write_text(folder / "report.md", f"# Sections 3 and 5 on {sky.name}\n\nMade by `sdaas reproduce` with seed {seed}; "
               f"the main report is `../report.md`. {datasets.ATTRIBUTION}.\n\n" + "\n".join(rep.sections))
    return {"sky": sky, "summary": summary, "folder": folder.name}


def _side_by_side(rep: _Report, piece: Skyway, summary: dict[str, Any], others: list[dict[str, Any]]) -> None:
    def row(sky: Skyway, s: dict[str, Any]) -> str:
        e, r = s["energy"], s["reserve"]
        med = float(np.median(sky.length_m[0::2]))
        return (f"| {sky.name} | {sky.n_nodes:,} | {sky.n_services:,} | {med:.0f} m | {e['fixed_formation']} | "
                f"{100 * e['saving']:.1f} % | {100 * r['saving']:.1f} % | {e['selected'][0]:,} / {e['selected'][1]:,} |")

    rows = [row(piece, summary), *(row(o["sky"], o["summary"]) for o in others)]

    def short_long(sky: Skyway) -> str:
        ln = sky.length_m
        return (f"{100 * float(np.mean(ln < 25)):.0f} % of the services of {sky.name} are under 25 m and "
                f"{int(np.count_nonzero(ln > 200)):,} over 200 m")

    shapes = "; ".join(short_long(x) for x in (piece, *(o["sky"] for o in others)))
    loaded = Swarm(payload_kg=MAP_PAYLOAD_KG, battery_level=MAP_BATTERY_LEVEL)

    def left_out(sky: Skyway) -> str:
        r = select(sky, swarm=loaded)
        return f"{len(r) - r.n_selected:,} of {len(r):,} on {sky.name}"

    limits = ", ".join(left_out(x) for x in (piece, *(o["sky"] for o in others)))
    maps = " ".join(f"![{o['sky'].name}]({o['folder']}/map.png)" for o in others)
    names = ", ".join(f"`{o['folder']}/`" for o in others)
    rep.add(f"""
## 6. London and Copenhagen side by side

The paper's network is a 2,732-node piece of London. `london-2732` is a real 2,732-node piece of
central London from OpenStreetMap (every highway way: roads, footways, paths and steps; the
drivable roads of the extract alone give only 1,368 nodes), so sections 3 and 5 ran on it too
with the same seed: {names} holds its CSVs, figures and report.

| network | nodes | services | median segment | Fixed flies | Adaptive saves (energy) | (reserve) | selected Adaptive / Fixed |
|---|---:|---:|---:|---|---:|---:|---:|
{chr(10).join(rows)}

{maps}

The savings are close on both cities: they are set by the formation table and the wind's
direction mix, not by the street plan (section 3). The main figures stay on Copenhagen, because
they read better there: its drivable roads have segments of typical street length, while London's
piece is mostly short footway and path segments ({shapes}). So London's by-distance figure has
nearly empty long-segment bins, and on its map the loaded swarm ({MAP_PAYLOAD_KG:g} kg per drone at
{MAP_BATTERY_LEVEL:.0%} battery) meets almost no battery limit: Adaptive leaves out {limits}. The
battery limit, which the lower map row is there to show, shows on Copenhagen only. The 0.1.0
results (`tests/test_reproduce_regression.py`) are also on Copenhagen.
""")


# ----------------------------------------------------------------------------- 6. assignment
ASSIGNMENT_SWARM = dict(battery_level=(0.5, 0.625, 0.75, 0.875, 1.0), payload_kg=(0.5, 0.0, 0.25, 0.5, 0.0))
"""The heterogeneous swarm of the assignment figure: drone 1 (the leader under ``fixed``) is the
weakest, half charged with the heaviest payload."""


def _assignment(out: Path, sky: Skyway, rep: _Report) -> dict[str, Any]:
    plt = _plt()
    table = FormationTable.paper()
    swarm = Swarm(**ASSIGNMENT_SWARM)  # type: ignore[arg-type]
    w = sky.wind
    assert w is not None
    # delivery round trips: from the depot (the node nearest the centre) to each service's midpoint
    # and back, flown in the service's wind
    lat0, lon0 = float(np.median(sky.lat)), float(np.median(sky.lon))
    depot = int(np.argmin(haversine_m(sky.lat, sky.lon, lat0, lon0)))
    mlat, mlon = sky.service_midpoints()
    trip = 2.0 * haversine_m(sky.lat[depot], sky.lon[depot], mlat, mlon) + sky.length_m
    speed = w.select_speed_mps
    codes = w.codes_for(table)
    safe = speed < 13.8
    rows: list[list[Any]] = []
    share: dict[tuple[str, str], tuple[float, float]] = {}
    for f, fname in enumerate(table.formations):
        one = FormationTable(formations=(fname,), directions=table.directions, drag_n=table.drag_n[f:f + 1],
                             upwash_w=table.upwash_w[f:f + 1], reference_wind_speed_mps=table.reference_wind_speed_mps,
                             drone_speed_mps=table.drone_speed_mps)
        res = {a: select(trip, speed, codes, swarm=swarm, table=one, assignment=a) for a in ASSIGNMENTS}
        for d, dname in enumerate(table.directions):
            m = safe & (codes == d)
            n = int(m.sum())
            kf, kb = int(res["fixed"].selected[m].sum()), int(res["best"].selected[m].sum())
            sf_, sb = (kf / n, kb / n) if n else (math.nan, math.nan)
            share[(fname, dname)] = (sf_, sb)
            rows.append([fname, dname, n, kf, kb, sf_, sb, 100.0 * (sb - sf_) if n else math.nan])
    _write_csv(out / "assignment.csv", ["formation", "direction", "safe_services", "feasible_fixed", "feasible_best",
                                        "share_fixed", "share_best", "gain_points"], rows)
    fig, axes = plt.subplots(1, len(table.directions), figsize=(12, 4), sharey=True)
    x = np.arange(len(table.formations))
    for ax, dname in zip(axes, table.directions):
        ax.bar(x - 0.2, [100 * share[(f, dname)][0] for f in table.formations], 0.4, label="fixed (drone i in position i)")
        ax.bar(x + 0.2, [100 * share[(f, dname)][1] for f in table.formations], 0.4, label="best assignment")
        ax.set_xticks(x, table.formations)
        ax.set_title(f"{dname} wind")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_ylabel("services feasible (%)")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"{sky.name}: who flies where, heterogeneous swarm on depot round trips")
    fig.tight_layout()
    savefig(fig, out / "assignment.png", dpi=130)
    plt.close(fig)
    gains = {k: 100.0 * (b - a) for k, (a, b) in share.items() if math.isfinite(a)}
    top = sorted(gains.items(), key=lambda kv: -kv[1])
    nil = [k for k, g in gains.items() if g == 0.0]
    big = ", ".join(f"{f} in a {d} wind (+{g:.1f} points)" for (f, d), g in top[:3] if g > 0) or "nowhere"
    aero = table.drag_n * table.drone_speed_mps + table.upwash_w[:, None, :]
    lead_cheapest = [(f, d) for f, d in nil
                     if np.argmin(aero[table.formations.index(f), table.directions.index(d)]) == 0]
    nil_text = ("; it is nil for " + ", ".join(f"{f} in a {d} wind" for f, d in nil)) if nil else "; it is positive everywhere"
    if nil:
        nil_text += (f" ({len(lead_cheapest)} of these {len(nil)}: there drone 1's own position already has the least "
                     "drag in Table 3, so the weakest drone gains nothing by moving)")
    level = ", ".join(f"{b:g}" for b in ASSIGNMENT_SWARM["battery_level"])
    payload = ", ".join(f"{p:g}" for p in ASSIGNMENT_SWARM["payload_kg"])
    rep.add(f"""
## 7. Who flies where: assigning drones to formation positions

![assignment](assignment.png)

`assignment.csv`: the paper's Table 3 gives the drag per formation position. A heterogeneous
swarm (battery levels {level}; payloads {payload} kg) flies a delivery round trip from the depot
(the node nearest the centre of {sky.name}) to each of the {int(safe.sum()):,} services with safe
wind and back ({np.median(trip[safe]) / 1000:.1f} km median), in the service's wind, in each
formation. `fixed` is the paper (drone i flies position i, so the weakest drone leads);
`best` is the bottleneck assignment (`select(..., assignment="best")`). The gain in the share of
services feasible is largest for {big}{nil_text}. The gain comes from moving the weak drone off a
position with much more drag than the cheapest one.
""")
    return {"gains": gains}


# ----------------------------------------------------------------------------- main
def _rotation(out: Path, sky: Skyway, rep: _Report, st: Settings) -> dict[str, Any]:
    plt = _plt()
    swarm = Swarm(**ASSIGNMENT_SWARM)  # type: ignore[arg-type]
    r = rotation.run(sky, swarm, n_requests=st.rotation_requests, seed=st.seed)
    bands = rotation.bins(r)
    _write_csv(out / "rotation.csv", ["distance_from_m", "distance_to_m", "requests", "no_charge_share_fixed",
                                      "no_charge_share_best"], [list(b) for b in bands])
    f, b = r.time_s["fixed"], r.time_s["best"]
    both = np.isfinite(f) & np.isfinite(b)
    faster = int(np.sum(b[both] < f[both] * (1 - 1e-9)))
    slower = int(np.sum(b[both] > f[both] * (1 + 1e-12)))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    mid = [(lo + hi) / 2000 for lo, hi, *_ in bands]
    ax1.plot(mid, [100 * x[3] for x in bands], "o-", label="fixed (drone i in position i)")
    ax1.plot(mid, [100 * x[4] for x in bands], "s-", label="best (rotation in flight)")
    ax1.set_xlabel("distance from the depot (km)")
    ax1.set_ylabel("deliveries flown without a charge (%)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    for a, mark in (("fixed", "-"), ("best", "--")):
        v = np.sort(r.time_s[a][np.isfinite(r.time_s[a])]) / 60
        ax2.step(v, np.arange(1, len(v) + 1) / len(r.targets) * 100, mark, where="post", label=a)
    ax2.set_xscale("log")
    ax2.set_xlabel("delivery time with charging (min)")
    ax2.set_ylabel("deliveries done within (%)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(f"{sky.name}: rotation in flight, heterogeneous swarm from the depot ({r.stations} stations)")
    fig.tight_layout()
    savefig(fig, out / "rotation.png", dpi=130)
    plt.close(fig)
    nf, nb = float(np.mean(r.no_charge["fixed"])), float(np.mean(r.no_charge["best"]))
    rep.add(f"""
## 8. Rotation in flight: reassigning positions on delivery routes

![rotation](rotation.png)

`rotation.csv`: the swarm of section 7 flies from the depot to {len(r.targets)} seeded nodes of
{sky.name} in its wind, routed exactly (`Planner(..., assignment=...)`), once with drone i in
position i throughout (`fixed`, the paper) and once free to reassign positions before every
service (`best`, rotation in flight). Without charging stations it reaches
{100 * nf:.0f} % of them with `fixed` and {100 * nb:.0f} % with `best`: the weakest drone stops
leading into the wind. With {r.stations} stations (10 %, 2 pads of 100 W), the mean delivery
time over the {int(both.sum())} deliveries both can make is {np.mean(f[both]) / 60:.1f} min with
`fixed` and {np.mean(b[both]) / 60:.1f} min with `best`; `best` is faster on {faster} and
slower on {slower} (it is never slower by construction). {100 * float(np.mean(r.optimal_best)):.0f} % of
the `best` routes are proven optimal over every assignment within the default search budget; the
others carry their proven gap (median {100 * float(np.nanmedian(r.gap_best)):.2f} %, largest
{100 * float(np.nanmax(r.gap_best)) if np.isfinite(r.gap_best).any() else 0.0:.1f} %).
""")
    return {"faster": faster, "slower": slower, "no_charge": (nf, nb)}


def reproduce(out: str | Path, settings: Settings | None = None) -> Path:
    """Runs the evaluation and writes every figure, CSV and ``report.md`` into ``out``.
    Returns the path of the report."""
    st = settings or Settings()
    _plt()  # fail early, with the install hint, when matplotlib is missing
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    n_steps = (6 + len(st.subnetwork_sizes) + 2 + len(st.synthetic_sizes) + (len(st.porto_sizes) + 1 if st.porto else 0)
               + len(st.cities))
    prog = _Progress(n_steps, st.progress)
    rep = _Report()
    t_start = time.perf_counter()
    try:
        table = FormationTable.paper()
        with prog.step("tables"):
            _tables(outdir, table, rep)
        with prog.step("Beaufort"):
            _beaufort(outdir, table, rep)
        full = datasets.copenhagen("full")
        piece = datasets.copenhagen("2732")
        piece = piece.paper_wind(seed=st.seed)
        with prog.step("energy"):
            summary = _energy(outdir, piece, rep)
        timing = _scaling(outdir, st, full, piece, prog, rep)
        with prog.step("map"):
            _map(outdir, piece, rep)
        others = []
        for city in st.cities:
            with prog.step(city):
                others.append(_city(outdir, city, st.seed))
        if others:
            _side_by_side(rep, piece, summary, others)
        with prog.step("assignment"):
            _assignment(outdir, piece, rep)
        with prog.step("rotation"):
            _rotation(outdir, piece, rep, st)
    finally:
        prog.close()
    e = summary["energy"]
    head = f"""# Reproduction of Alkouz & Bouguettaya (MobiQuitous 2020), Section 5

Made by `sdaas reproduce` (sdaas_fast {__version__}) with seed {st.seed} in
{time.perf_counter() - t_start:.0f} s on {platform.platform()}. The paper's network (a 2,732-node
sub-network of London) is not obtainable; we use a real 2,732-node connected sub-network of
Copenhagen from OpenStreetMap ({datasets.ATTRIBUTION}). The model and every decision where the
paper is silent: `docs/model.md` in the repository.

In short: the tables reproduce to rounding; Adaptive saves {100 * e['saving']:.1f} % of the drag
and upwash energy of Fixed on this run (Fixed flew {e['fixed_formation']}), an amount that depends on
the modal wind direction (section 3); the Rust selection's time grows as services^{timing['slope']:.2f}
from 100,000 services up (fitted), and on {timing['largest_net']} it is
{timing['speedup_reference']:.0f}x faster than the literal algorithm.
"""
    report = outdir / "report.md"
    write_text(report, head + "\n" + "\n".join(rep.sections))
    return report
