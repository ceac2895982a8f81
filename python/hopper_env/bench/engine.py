"""The local engine: runs episode jobs across processes, results in job order."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from hopper_env.bench.episode import RunResult, run_episode

#: One episode to run: (scenario spec, policy spec, seed).
Job = tuple[str, str, int]


def _job(args: Job) -> RunResult:
    return run_episode(*args)


def run_many(jobs: Sequence[Job], workers: int | None = None, progress: bool = True) -> list[RunResult]:
    """Runs the jobs across processes (one per core by default), in job order."""
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    bar = _progress(len(jobs), progress)
    results: list[RunResult] = []
    if workers <= 1 or len(jobs) <= 1:
        for j in jobs:
            results.append(_job(j))
            bar(1)
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap(_job, jobs):
                results.append(r)
                bar(1)
    bar(0, close=True)
    return results


def _progress(total: int, enabled: bool) -> Callable[..., None]:
    if not enabled or total < 2:
        return lambda n, close=False: None
    try:
        from tqdm import tqdm
    except ImportError:
        return lambda n, close=False: None
    bar = tqdm(total=total, unit="run", leave=False)

    def update(n: int, close: bool = False) -> None:
        if n:
            bar.update(n)
        if close:
            bar.close()

    return update
