"""The Ray engine: each run a Ray task, results as they finish (docs/harness.md, Engines).

Ray is the optional extra ``[ray]``, imported only here and only when asked for.
A task that fails is retried once, then reported by its name; the other runs go on.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
from collections.abc import Iterator, Sequence
from typing import Any

from hopper_env.bench.episode import RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.evaluator import Evaluator
from hopper_env.bench.extras import require
from hopper_env.bench.policies import describe
from hopper_env.bench.referee import run_episode

#: Tries of a task after its first failure (an exception or a lost worker).
RETRIES = 1

#: Seconds to wait for the TCP connection to ``--address`` before Ray is asked: an
#: unreachable address fails within this bound, not after Ray's minutes of retries
#: (docs/harness.md, Engines).
CONNECT_TIMEOUT_S = 5.0

#: Seconds of one wait for a finished task.
_WAIT_S = 0.5


def import_ray() -> Any:
    """The ray module, or a HarnessError naming the extra."""
    return require("--engine ray needs the ray extra", "ray", "ray")


@contextlib.contextmanager
def session(address: str | None, workers: int | None) -> Iterator[Any]:
    """Ray, connected: to the cluster at `address`, else to a local instance with
    `workers` CPUs (default: the machine's cores). One already connected (a test's, a
    notebook's) is used as it is and left running."""
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    kw: dict[str, Any] = {"include_dashboard": False, "logging_level": "ERROR", "log_to_driver": False}
    if address is not None:
        check_reachable(address)
        kw["address"] = address
    else:
        kw["num_cpus"] = workers or os.cpu_count() or 1
    try:
        ray.init(**kw)
    except (ConnectionError, ValueError, RuntimeError) as e:
        raise HarnessError(f"cannot start or reach Ray{' at ' + address if address else ''}: {e}") from None
    try:
        with _sigterm_interrupts():  # after ray.init, which sets a handler of its own
            yield ray
    finally:
        ray.shutdown()


def check_reachable(address: str) -> None:
    """A HarnessError unless a TCP connection to `address` (``HOST:PORT`` or
    ``ray://HOST:PORT``) opens within `CONNECT_TIMEOUT_S`; other forms ("auto") are
    left to Ray."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit() or not host:
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except (OSError, ValueError, OverflowError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else (str(e) or type(e).__name__)
        raise HarnessError(
            f"cannot reach Ray at {address}: {why} (checked for {CONNECT_TIMEOUT_S:g} s; is the cluster running?)"
        ) from None


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM as Ctrl-C while Ray runs: the command ends promptly with exit 130 and
    Ray shut down, rather than Ray's handlers delaying it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _task(job: Any, cwd: str, kw: dict[str, Any]) -> RunResult:
    # Relative paths of the job (a scenario file, tuned:PATH) are the driver's; on a
    # cluster node without that directory they must resolve where the worker runs.
    if os.path.isdir(cwd):
        os.chdir(cwd)
    return run_episode(*job, **kw)


def label(job: Any) -> str:
    sc, pol, seed = job
    name = sc.get("name", "?") if isinstance(sc, dict) else sc
    return f"{name} / {pol} / seed {seed}"


def iter_results(
    jobs: Sequence[Any],
    workers: int | None = None,
    address: str | None = None,
    **kw: Any,
) -> Iterator[tuple[int, RunResult]]:
    """(job index, result) as each task finishes. Failed tasks (after their retry) do
    not stop the others; once every task has ended they are raised as one HarnessError
    naming each. Ctrl-C (or a consumer that stops early) cancels the tasks not done."""
    with session(address, workers) as ray:
        remote = ray.remote(max_retries=RETRIES, retry_exceptions=True)(_task)
        cwd = os.getcwd()
        refs = {remote.options(name=label(j)).remote(j, cwd, kw): i for i, j in enumerate(jobs)}
        pending = list(refs)
        failed: list[str] = []
        try:
            while pending:
                # With a timeout, so that Ctrl-C and SIGTERM are handled between waits
                # (a signal handler runs only when the call returns to Python).
                done, pending = ray.wait(pending, num_returns=1, timeout=_WAIT_S)
                for ref in done:
                    i = refs[ref]
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayError as e:
                        failed.append(f"{label(jobs[i])}: {_reason(e)}")
                        continue
                    yield i, result
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
        if failed:
            n = len(failed)
            raise HarnessError(
                f"{n} run{'s' if n > 1 else ''} failed (each tried {RETRIES + 1} times): " + "; ".join(failed)
            )


def _reason(e: BaseException) -> str:
    """A failed task's cause on one line: the policy's own error for a task that raised,
    else what Ray says (a lost worker or node)."""
    cause = getattr(e, "cause", None)
    if isinstance(cause, HarnessError):
        return str(cause)
    if isinstance(cause, BaseException):
        return describe(cause)
    first = str(e).strip().splitlines()
    return f"{type(e).__name__}: {first[0] if first else ''}".strip()


def _score_chunk(family: str, scenarios: list[str], seeds: list[int], params: Any, cwd: str) -> Any:
    if os.path.isdir(cwd):
        os.chdir(cwd)
    ev = Evaluator(family, scenarios, seeds, len(params))
    try:
        return ev.scores(params)
    finally:
        ev.close()


class RayEvaluator:
    """``evaluator.Evaluator`` on Ray: each generation's candidates split into one task per
    worker, each a batched rollout of its share. A sub-environment's episode does not
    depend on the others of its batch, so the scores are the local engine's bits."""

    def __init__(
        self,
        family_name: str,
        scenarios: Sequence[str],
        seeds: Sequence[int],
        popsize: int,
        address: str | None = None,
        workers: int | None = None,
    ) -> None:
        # The scenarios' names and hashes, and an early error for a bad one, from a
        # one-candidate evaluator in the driver.
        meta = Evaluator(family_name, scenarios, seeds, 1)
        meta.close()
        self.family, self.seeds, self.cells, self.popsize = meta.family, meta.seeds, meta.cells, popsize
        self._scenarios = list(scenarios)
        self._stack = contextlib.ExitStack()
        self._ray = self._stack.enter_context(session(address, workers))
        self._remote = self._ray.remote(max_retries=RETRIES, retry_exceptions=True)(_score_chunk)
        cpus = int(self._ray.cluster_resources().get("CPU", 1))
        self._tasks = max(1, min(popsize, workers or cpus))

    def scores(self, params: Any) -> Any:
        import numpy as np

        p = np.asarray(params, dtype=np.float64)
        if p.shape[0] != self.popsize:
            raise ValueError(f"{p.shape[0]} candidates for an evaluator of popsize {self.popsize}")
        chunks = [c for c in np.array_split(p, self._tasks) if len(c)]
        cwd = os.getcwd()
        refs = [
            self._remote.options(name=f"tune {self.family.name} candidates {i}").remote(
                self.family.name, self._scenarios, self.seeds, c, cwd
            )
            for i, c in enumerate(chunks)
        ]
        try:
            parts = self._ray.get(refs)
        except self._ray.exceptions.RayError as e:
            raise HarnessError(f"a tune task failed (tried {RETRIES + 1} times): {_reason(e)}") from None
        except BaseException:
            for r in refs:
                with contextlib.suppress(Exception):
                    self._ray.cancel(r, force=True)
            raise
        return np.concatenate(parts, axis=0)

    def close(self) -> None:
        self._stack.close()
