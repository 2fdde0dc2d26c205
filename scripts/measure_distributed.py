"""Timings of sweeps and request batches: local threads against a Dask LocalCluster of 1 and 2
workers (processes, one thread each), on this machine. Prints a Markdown table.

    python scripts/measure_distributed.py [--requests 2000] [--porto 150]

The numbers in docs/distributed.md come from this script."""

from __future__ import annotations

import argparse
import time

import numpy as np

import sdaas_fast as sf
from sdaas_fast.routing import Planner, Stations, planner_cache_info
from sdaas_fast.scenarios import load_grid, random_requests


def _t(f):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    out = f()
    return time.perf_counter() - t, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--requests", type=int, default=2000)
    ap.add_argument("--porto", type=int, default=0, help="also a batch of this many Porto requests")
    ap.add_argument("--grid", default="docs/sweep_grid.toml")
    a = ap.parse_args()
    from distributed import Client, LocalCluster

    rows: list[tuple[str, str, float]] = []
    g = load_grid(a.grid)
    sky = sf.datasets.resolve(g.network or "copenhagen")
    kw = g.sweep_kwargs(sky)
    sel_kw = {k: v for k, v in kw.items() if k not in ("requests", "requests_seed", "stations", "route_objective",
                                                       "route_method", "max_labels")}
    n_sc = len(sf.scenarios.build_grid(sky, **kw).scenarios)
    t, ref_sel = _t(lambda: sf.sweep(sky, **sel_kw))
    rows.append((f"selection sweep, {n_sc} scenarios", "local threads", t))
    t, ref_route = _t(lambda: sf.sweep(sky, **kw))
    rows.append((f"routing sweep, {n_sc} scenarios x {kw.get('requests')} requests", "local threads", t))
    wsky = sky.paper_wind(seed=0)
    st = Stations.random(wsky, seed=0)
    src, tgt = random_requests(sky.n_nodes, a.requests, 0)
    pairs = np.stack([src, tgt], axis=1)
    planner = Planner(wsky, stations=st)
    t, ref_b = _t(lambda: planner.route_many(pairs, by_index=True, full=False))
    rows.append((f"batch, {a.requests} Copenhagen requests (first call: builds the station graph)", "local threads", t))
    t, _ = _t(lambda: planner.route_many(pairs, by_index=True, full=False))
    rows.append((f"batch, {a.requests} Copenhagen requests (again)", "local threads", t))
    porto = None
    if a.porto:
        porto_sky = sf.datasets.resolve("porto").paper_wind(seed=0)
        pst = Stations.random(porto_sky, seed=0)
        psrc, ptgt = random_requests(porto_sky.n_nodes, a.porto, 0)
        ppairs = np.stack([psrc, ptgt], axis=1)
        pp = Planner(porto_sky, stations=pst)
        t, pref = _t(lambda: pp.route_many(ppairs, by_index=True, full=False))
        rows.append((f"batch, {a.porto} Porto requests (with the station graph)", "local threads", t))
        porto = (pp, ppairs, pref)
    for n in (1, 2):
        t0 = time.perf_counter()
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as c, Client(c) as cl:
            rows.append(("cluster start", f"{n} worker(s)", time.perf_counter() - t0))
            where = f"LocalCluster, {n} worker(s)"
            t, df = _t(lambda: sf.sweep(sky, **sel_kw, client=cl))
            assert df.equals(ref_sel)
            rows.append((f"selection sweep, {n_sc} scenarios", where, t))
            t, df = _t(lambda: sf.sweep(sky, **kw, client=cl))
            assert df.equals(ref_route)
            rows.append((f"routing sweep, {n_sc} scenarios x {kw.get('requests')} requests", where, t))
            t, b = _t(lambda: planner.route_many(pairs, by_index=True, full=False, client=cl))
            assert np.array_equal(b.total_time_s, ref_b.total_time_s, equal_nan=True)
            rows.append((f"batch, {a.requests} Copenhagen requests (first call: builds the station graph)", where, t))
            t, b = _t(lambda: planner.route_many(pairs, by_index=True, full=False, client=cl))
            assert np.array_equal(b.total_time_s, ref_b.total_time_s, equal_nan=True)
            rows.append((f"batch, {a.requests} Copenhagen requests (again)", where, t))
            for size in (50, 1000):
                t, b = _t(lambda: planner.route_many(pairs, by_index=True, full=False, client=cl, chunk_size=size))
                assert np.array_equal(b.total_time_s, ref_b.total_time_s, equal_nan=True)
                rows.append((f"batch, {a.requests} Copenhagen requests (again), chunk_size={size}", where, t))
            if porto is not None:
                pp, ppairs, pref = porto
                t, b = _t(lambda: pp.route_many(ppairs, by_index=True, full=False, client=cl))
                assert np.array_equal(b.total_time_s, pref.total_time_s, equal_nan=True)
                rows.append((f"batch, {a.porto} Porto requests (with the station graph)", where, t))
            print(where, cl.run(planner_cache_info), flush=True)
    print("| work | executor | wall time (s) |\n|---|---|---:|")
    for what, ex, t in rows:
        print(f"| {what} | {ex} | {t:.2f} |")


if __name__ == "__main__":
    main()
