"""The local engine: runs episode jobs across processes, results in job order.

Every engine (this one, ``engine_ray.py``) has ``iter_results``: (job index, result)
pairs as the runs finish; ``run_many`` puts them in job order, so the output does not
depend on the engine (docs/harness.md, Engines).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from hopper_env.bench import extras, referee, worker
from hopper_env.bench.episode import RunResult
from hopper_env.bench.errors import HarnessError

#: One episode to run: (scenario: a name, a path or a scenario dict; policy spec; seed).
Job = tuple["str | Mapping[str, Any]", str, int]

ENGINES = ("local", "ray")


def _chunk(
    spec: str,
    chunk: list[tuple[int, Any, int]],
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
    contestant: referee.Contestant | None = None,
) -> list[tuple[int, RunResult]]:
    return referee.fly(chunk, spec, timeout_s, action_mode, model_knows_plant, contestant)


#: Backstop past a chunk's own per-episode limits, s: the referee enforces those.
_CHUNK_GRACE_S = 30.0


def chunks(jobs: Sequence[Job], workers: int) -> list[tuple[str, list[tuple[int, Any, int]]]]:
    """The jobs grouped by policy (in order of first appearance), each group split into
    as many chunks as it takes for at least two chunks a worker: a chunk is one referee
    task with one contestant, every episode of it flown at once."""
    groups: dict[str, list[tuple[int, Any, int]]] = {}
    for i, (sc, policy, seed) in enumerate(jobs):
        groups.setdefault(policy, []).append((i, sc, seed))
    per = max(1, -(-2 * workers // max(1, len(groups))))
    out = []
    for policy, group in groups.items():
        k = min(per, len(group))
        size = -(-len(group) // k)
        out += [(policy, group[j : j + size]) for j in range(0, len(group), size)]
    return out


def run_many(
    jobs: Sequence[Job],
    workers: int | None = None,
    progress: bool = True,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
    engine: str = "local",
    address: str | None = None,
) -> list[RunResult]:
    """Runs the jobs on `engine` (local: across processes, one per core by default),
    results in job order; each episode ends with an error after `timeout_s` seconds
    (None: no limit); `action_mode` is ``--action-mode`` (None: each policy's own, else
    metres). With `model_knows_plant` the model baselines are told each scenario's plant
    overrides. `address` is the Ray cluster's (None: a local Ray instance)."""
    bar = run_bar(len(jobs), progress)
    results: list[RunResult | None] = [None] * len(jobs)
    kw = {"timeout_s": timeout_s, "action_mode": action_mode, "model_knows_plant": model_knows_plant}
    try:
        for i, r in iter_engine(engine, jobs, workers, address, **kw):
            results[i] = r
            bar.update(1)
    finally:
        bar.close()
    assert all(r is not None for r in results)
    return results  # type: ignore[return-value]


def run_bar(total: int, enabled: bool) -> Any:
    """The progress bar of `total` episodes (none for a single one)."""
    return extras.progress(total, enabled and total >= 2, "run")


def iter_engine(
    engine: str, jobs: Sequence[Job], workers: int | None, address: str | None, **kw: Any
) -> Iterator[tuple[int, RunResult]]:
    """``iter_results`` of the named engine."""
    if engine == "local":
        if address is not None:
            raise HarnessError("--address is for --engine ray")
        return iter_results(jobs, workers, **kw)
    if engine == "ray":
        from hopper_env.bench import engine_ray

        return engine_ray.iter_results(jobs, workers, address, **kw)
    raise HarnessError(f"unknown engine '{engine}'; known: {', '.join(ENGINES)}")


def iter_results(
    jobs: Sequence[Job],
    workers: int | None = None,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
) -> Iterator[tuple[int, RunResult]]:
    """(job index, result) as each run finishes, across `workers` worker processes
    (default: one per core, capped by the jobs), also for one job or one worker: the
    policy is untrusted code (docs/harness.md, The referee and the contestant). The first failure
    ends the iteration with its HarnessError."""
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    planned = chunks(jobs, workers)
    if len(planned) == 1 and (early := referee.take_early(planned[0][0])) is not None:
        # One chunk and a contestant forked at the command's start: this process is the
        # referee (it never imports user code), with no forkserver to start.
        policy, chunk = planned[0]
        yield from referee.fly(chunk, policy, timeout_s, action_mode, model_knows_plant, early)
        return
    tasks = []
    for policy, chunk in planned:
        fn = functools.partial(
            _chunk, policy, chunk, timeout_s=timeout_s, action_mode=action_mode, model_knows_plant=model_knows_plant
        )
        limit = None if timeout_s is None else timeout_s * (len(chunk) + 1) + _CHUNK_GRACE_S
        tasks.append(worker.Task(fn, (), _label(jobs[chunk[0][0]]), limit, contestant=not referee.is_trusted(policy)))
    for _, results in worker.run_tasks(tasks, workers):
        yield from results


def _label(job: Job) -> str:
    sc, policy, seed = job
    name = sc.get("name", "?") if isinstance(sc, Mapping) else sc
    return f"policy {policy} on {name} seed {seed}"
