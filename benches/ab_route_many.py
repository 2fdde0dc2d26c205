"""One ``Planner.route_many`` batch of the seeded requests of a network, timed ``--rounds``
times after one ``prepare()``, for an A/B of two builds on one machine. Run it under each build,
interleaved, and compare the batch times of the same run::

    for i in 1 2; do
      PYTHONPATH=/path/to/old python benches/ab_route_many.py porto --requests 2000 --tag old --json old$i.json
      python benches/ab_route_many.py porto --requests 2000 --tag new --json new$i.json
    done

It prints (and writes with ``--json``) the preparation time, each round's batch time (s), the
labels and whether every round gave the same delivery times. The requests are the first
``--requests`` of ``random_requests(n, 10000, seed=0)``, as in
``sdaas_fast.experiments.city_scale`` (Porto needs ``SDAAS_NETWORKS``)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import sdaas_fast
from sdaas_fast._atomic import write_text
from sdaas_fast.experiments.city_scale import load_network, random_requests
from sdaas_fast.routing import Planner, Stations


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("network", help="a dataset name or network file (copenhagen, porto, ...)")
    ap.add_argument("--requests", type=int, default=10_000, help="how many seeded requests")
    ap.add_argument("--rounds", type=int, default=1, help="batches timed after the preparation")
    ap.add_argument("--threads", type=int, default=2, help="Rust threads")
    ap.add_argument("--tag", default="", help="a name for this build in the output")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    a = ap.parse_args()
    sky = load_network(a.network)
    if sky.n_components > 1:
        sky = sky.largest_component()
    sky = sky.paper_wind(seed=0)
    planner = Planner(sky, stations=Stations.random(sky, seed=0))
    t0 = time.perf_counter()
    planner.prepare()
    prepare_s = time.perf_counter() - t0
    pairs = random_requests(sky.n_nodes, max(a.requests, 10_000), seed=0)[: a.requests]
    batches, labels, same, ref = [], 0, True, None
    for _ in range(a.rounds):
        t0 = time.perf_counter()
        b = planner.route_many(pairs, by_index=True, full=False, threads=a.threads, progress=False)
        batches.append(time.perf_counter() - t0)
        tt = np.nan_to_num(np.asarray(b.total_time_s), nan=-1.0)
        labels = int(np.sum(b.labels))
        same = same and (ref is None or bool(np.array_equal(tt, ref)))
        ref = tt if ref is None else ref
    out = {"tag": a.tag, "module": sdaas_fast.__file__, "network": sky.name, "requests": a.requests,
           "threads": a.threads, "prepare_s": prepare_s, "batch_s": batches, "labels": labels,
           "rounds_agree": same}
    print(a.tag, f"prepare {prepare_s:.2f} s, batch", " ".join(f"{x:.3f}" for x in batches),
          f"s, {labels} labels, rounds agree: {same}")
    if a.json is not None:
        write_text(a.json, json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
