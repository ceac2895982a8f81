"""Cells per second of a sweep against workers, the local pool and Ray side by side
(docs/harness.md, Engines; docs/performance.md).

    python -m research.engines [--cells 480] [--repeats 3] [--out results/perf]

The grid is ``vertical`` (100 hops) with paper_1d on seeds 0..cells-1 under sensor
noise, so that every cell is a distinct episode of the same cost. For each worker
count the cells run through each engine's ``iter_results``, as ``hopper-bench sweep``
runs them, the engines alternated; the best of `repeats` is kept. Ray's start-up
(``ray.init``) is timed apart, since a cluster pays it once. Writes engines.json and
engines.md into --out, with the machine's load average before and after.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import time
from importlib import metadata
from pathlib import Path
from typing import Any


def _jobs(n: int) -> list[Any]:
    from hopper_env.scenarios import load_scenario

    sc = load_scenario("vertical")
    sc["name"] = "vertical+noise"
    sc["noise"] = {"height": 0.002, "speed": 0.01, "angle": 0.005, "rate": 0.02}
    return [(sc, "paper_1d", s) for s in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=480)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="results/perf")
    args = ap.parse_args()
    from hopper_env.bench import engine

    jobs = _jobs(args.cells)
    load_before = os.getloadavg()
    rows: list[dict[str, Any]] = []
    reference = [r.metrics["tracking_score_cm"] for _, r in sorted(engine.iter_results(jobs[:4], 1))]
    import ray

    from hopper_env.bench import engine_ray

    # Per worker count one Ray instance, and the two engines alternated run by run, so
    # that both see the same share of a machine that other processes load unevenly.
    for workers in (1, 2):
        t0 = time.perf_counter()
        ray.init(num_cpus=workers, include_dashboard=False, logging_level=logging.ERROR, log_to_driver=False)
        start = time.perf_counter() - t0
        walls: dict[str, list[float]] = {"local": [], "ray": []}
        try:
            # A first small batch starts Ray's workers; a sweep of many cells pays it once.
            list(engine_ray.iter_results(jobs[: 2 * workers], workers))
            for _ in range(args.repeats):
                for name, it in (("local", engine.iter_results), ("ray", engine_ray.iter_results)):
                    t0 = time.perf_counter()
                    got = sorted(it(jobs, workers))
                    walls[name].append(time.perf_counter() - t0)
                    assert [r.metrics["tracking_score_cm"] for _, r in got[:4]] == reference, name
        finally:
            ray.shutdown()
        for name in ("local", "ray"):
            rows.append(
                {
                    "engine": name,
                    "workers": workers,
                    "wall_s": min(walls[name]),
                    "walls_s": walls[name],
                    "start_s": start if name == "ray" else None,
                }
            )
    rows.sort(key=lambda r: (r["engine"], r["workers"]))
    load_after = os.getloadavg()
    for r in rows:
        r["cells_per_s"] = args.cells / r["wall_s"]
    doc = {
        "benchmark": "research/engines.py",
        "cells": args.cells,
        "cell": "vertical (100 hops) with sensor noise, paper_1d, one seed a cell",
        "repeats": args.repeats,
        "cpu_count": os.cpu_count(),
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "versions": {
            "hopper_env": metadata.version("hopper_env"),
            "ray": metadata.version("ray"),
            "python": platform.python_version(),
        },
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "engines.json").write_text(json.dumps(doc, indent=2) + "\n")
    one = {r["engine"]: r["cells_per_s"] for r in rows if r["workers"] == 1}
    lines = [
        "# Engines: cells per second against workers",
        "",
        f"`python -m research.engines` (docs/harness.md, Engines): {args.cells} cells, each "
        f"{doc['cell']}; best of {args.repeats}. The same cells on each engine (the scores are checked "
        "equal). The local pool's wall time includes spawning its worker processes, which each "
        "command pays (with 1 worker the cells run in the calling process, no pool); Ray's excludes "
        "its start-up (`ray.init`, timed apart) and the warm-up of its workers (a first small batch), "
        "which a cluster pays once for many commands.",
        "",
        f"Machine: {os.cpu_count()} cores; load average {load_before[0]:.2f} before and "
        f"{load_after[0]:.2f} after the run (1-minute, the run's own load included"
        + (
            "; above 1 before it, so other processes held part of the cores and the figures are "
            "lower bounds of an idle machine's)."
            if load_before[0] > 1.0
            else ")."
        ),
        "",
        "| engine | workers | wall (s), best | every run (s) | cells/s | speed-up over 1 worker | start-up (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        start_s = "–" if r["start_s"] is None else f"{r['start_s']:.2f}"
        lines.append(
            f"| {r['engine']} | {r['workers']} | {r['wall_s']:.2f} | {', '.join(f'{w:.2f}' for w in r['walls_s'])} "
            f"| {r['cells_per_s']:.1f} "
            f"| {r['cells_per_s'] / one[r['engine']]:.2f} | {start_s} |"
        )
    (out / "engines.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
