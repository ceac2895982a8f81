"""What running every policy in a worker process costs a short ``score``
(docs/harness.md, The referee and the contestant).

    python -m research.worker_cost [--repeats 20]

Times, best and median of `repeats`: a worker's start and one empty task (fork and
forkserver; forkserver pays its server's start once per command, timed apart), and one
``vertical_short`` episode of paper_1d in the driver against through
``engine.iter_results`` (one worker: its start, the pre-flight's is apart). Prints a
Markdown table; nothing is written.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from typing import Any


def _nothing() -> None:
    return None


def _timed(fn: Callable[[], Any], repeats: int) -> tuple[float, float]:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    from hopper_env.bench import engine, forkserver, worker
    from hopper_env.bench.referee import run_episode

    task = worker.Task(_nothing, (), "nothing")
    rows = []
    rows.append(("worker start + empty task (fork)", *_timed(lambda: worker.run_one(task), args.repeats)))
    fs = forkserver.forkserver_context()
    t = time.perf_counter()
    fs.Process(target=_nothing).start()  # starts the server, once per command
    server = time.perf_counter() - t
    orig = worker._context
    worker._context = lambda: fs
    try:
        rows.append(("worker start + empty task (forkserver)", *_timed(lambda: worker.run_one(task), args.repeats)))
    finally:
        worker._context = orig
    rows.append(("forkserver's server start (once)", server, server))
    job = ("vertical_short", "paper_1d", 0)
    rows.append(("one vertical_short episode in the driver", *_timed(lambda: run_episode(*job), args.repeats)))
    rows.append(
        ("the same through iter_results (1 worker)", *_timed(lambda: list(engine.iter_results([job], 1)), args.repeats))
    )
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}, best / median of {args.repeats}\n")
    print("| what | best ms | median ms |\n|---|---|---|")
    for name, best, med in rows:
        print(f"| {name} | {best * 1e3:.1f} | {med * 1e3:.1f} |")


if __name__ == "__main__":
    main()
