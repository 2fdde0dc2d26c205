"""Ctrl-C stops long Rust calls: a subprocess runs a long call, gets SIGINT, and must raise
KeyboardInterrupt long before the call would have finished, and leave nothing half-done (the
planner still answers; an interrupted station graph is simply built again on next use).

The core checks a cancel flag between chunks (select, aggregate), between requests and every 1,024 search
steps (routing) and per station (the station graph), and the calling thread polls for signals
every 50 ms. The design latency is well under a second (measured 10-110 ms); the assertion below
only separates "cancelled" from "waited for the batch" (each call runs for tens of seconds
uninterrupted), so that a loaded machine cannot make it flaky.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

if sys.platform == "win32":  # pragma: no cover
    pytest.skip("SIGINT to a child process is POSIX-only here", allow_module_level=True)

CHILD = r'''
import sys, time, warnings
import numpy as np
import sdaas_fast as sf
from sdaas_fast.routing import Planner, Stations

scenario = sys.argv[1]
warnings.simplefilter("ignore")
sky = sf.datasets.resolve("copenhagen-2732").paper_wind(seed=0)
share = 0.75 if scenario == "station_graph" else 0.1   # many stations: a build of seconds
planner = Planner(sky, stations=Stations.random(sky, share=share, seed=0))
rng = np.random.default_rng(1)
pairs = rng.integers(0, sky.n_nodes, (20_000, 2))
if scenario == "select":
    n = 40_000_000   # one thread: seconds on any machine we run on (0.9 s for 20M on 2 threads in CI)
    L, W, D = np.full(n, 1000.0), np.full(n, 9.35), np.zeros(n, dtype=np.int64)
if scenario == "aggregate":  # 120 formations, reserve objective, no class table: seconds per scenario
    nf, s, n = 120, 40, 1_000_000
    table = sf.FormationTable(formations=tuple(f"f{i}" for i in range(nf)), directions=("front", "right", "left"),
                              drag_n=np.linspace(1.0, 2.0, nf * 15).reshape(nf, 3, 5), upwash_w=np.zeros((nf, 5)),
                              reference_wind_speed_mps=9.35, drone_speed_mps=15.6)
    L = np.full(n, 1000.0)
    W, D = np.full((s, n), 9.35), np.zeros((s, n), dtype=np.int64)
print("READY", flush=True)
t0 = time.perf_counter()
try:
    if scenario == "route_many":
        planner.route_many(pairs, by_index=True, full=False)
    elif scenario == "station_graph":
        planner.prepare()
    elif scenario == "aggregate":
        sf.selection.aggregate(L, (W, D), table=table, objective="reserve", wind_scaling="quadratic")
    else:
        sf.select(L, W, D, return_drone_energy=True, threads=1)
    print("FINISHED", time.perf_counter() - t0, flush=True)
except KeyboardInterrupt:
    print("INTERRUPTED", time.time(), flush=True)
    batch = planner.route_many(pairs[:20], by_index=True, full=False)
    legs = planner.prepare() if scenario == "station_graph" else -1
    print("USABLE", len(batch.status), legs, flush=True)
'''


@pytest.mark.parametrize("scenario", ["route_many", "station_graph", "select", "aggregate"])
def test_sigint_stops_a_long_call(scenario: str) -> None:
    # the child starts with SIGINT at its default, as a terminal's process does: a parent started
    # in the background by a shell without job control ignores SIGINT, and an ignored SIGINT is
    # inherited, so Python would install no KeyboardInterrupt handler
    p = subprocess.Popen([sys.executable, "-c", CHILD, scenario], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout is not None
    try:
        line = p.stdout.readline()
        assert line.strip() == "READY", line + (p.stderr.read() if p.stderr else "")
        time.sleep(0.3)  # READY is printed just before the call: it is running by now
        sent = time.time()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert "FINISHED" not in out, f"{scenario} ran to the end: {out}"
    stopped = [x for x in out.splitlines() if x.startswith("INTERRUPTED")]
    assert stopped, out + err
    latency = float(stopped[0].split()[1]) - sent
    assert latency < 5.0, f"{scenario}: KeyboardInterrupt {latency:.2f} s after SIGINT"
    usable = [x for x in out.splitlines() if x.startswith("USABLE")]
    assert usable and usable[0].split()[1] == "20", out + err
    if scenario == "station_graph":
        assert int(usable[0].split()[2]) > 0  # built again, whole, after the interrupted build
    print(f"{scenario}: KeyboardInterrupt {latency * 1000:.0f} ms after SIGINT")
