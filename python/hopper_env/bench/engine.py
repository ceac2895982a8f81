"""The local engine: runs episode jobs across processes, results in job order."""

from __future__ import annotations

import functools
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from hopper_env.bench.episode import RunResult, run_episode
from hopper_env.bench.errors import HarnessError

#: One episode to run: (scenario spec, policy spec, seed).
Job = tuple[str, str, int]


def _job(
    args: Job, timeout_s: float | None = None, action_mode: str | None = None, model_knows_plant: bool = False
) -> RunResult:
    return run_episode(*args, timeout_s=timeout_s, action_mode=action_mode, model_knows_plant=model_knows_plant)


def run_many(
    jobs: Sequence[Job],
    workers: int | None = None,
    progress: bool = True,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
) -> list[RunResult]:
    """Runs the jobs across processes (one per core by default), in job order; each
    episode ends with an error after `timeout_s` seconds (None: no limit); `action_mode`
    is ``--action-mode`` (None: each policy's own, else metres). With
    `model_knows_plant` the model baselines are told each scenario's plant overrides."""
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    bar = _progress(len(jobs), progress)
    results: list[RunResult] = []
    if workers <= 1 or len(jobs) <= 1:
        for j in jobs:
            results.append(_job(j, timeout_s, action_mode, model_knows_plant))
            bar(1)
    else:
        job = functools.partial(_job, timeout_s=timeout_s, action_mode=action_mode, model_knows_plant=model_knows_plant)
        results = _in_pool(jobs, workers, job, bar)
    bar(0, close=True)
    return results


def _in_pool(
    jobs: Sequence[Job], workers: int, job: Callable[[Job], RunResult], bar: Callable[..., None]
) -> list[RunResult]:
    # concurrent.futures, not multiprocessing.Pool: a worker that dies (os._exit, a
    # crash) breaks the pool with BrokenProcessPool instead of losing its task and
    # leaving the wait for it hanging.
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    futures: list[Future[RunResult]] = []
    finished = False
    try:
        futures = [pool.submit(job, j) for j in jobs]
        results = []
        for f in futures:
            results.append(f.result())
            bar(1)
        finished = True
        return results
    except BrokenProcessPool:
        raise HarnessError(
            "a worker process died while running an episode (a policy that calls os._exit() "
            "or crashes the interpreter); run with --workers 1 to see it"
        ) from None
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:
            # On an error or Ctrl-C the other episodes are not waited for.
            for f in futures:
                f.cancel()
            _kill_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    kill = getattr(pool, "kill_workers", None)  # Python 3.14
    if kill is not None:
        kill()
        return
    for p in list((getattr(pool, "_processes", None) or {}).values()):
        p.kill()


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
