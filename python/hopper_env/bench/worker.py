"""Worker processes: the referee workers that fly the episodes (docs/harness.md, The
referee and the contestant), and the pool that runs them.

A task runs in a worker process and sends its value back over a pipe; any other way a
worker ends (an exit of any code, SystemExit anywhere, a signal, a timeout) is a
HarnessError in the parent. A task that flies a user policy (``Task.contestant``) gets
a worker of its own from the forkserver, which forks the policy's contestant before it
is sent the task (referee.py). Workers die with their driver (PR_SET_PDEATHSIG, else a
watch of the parent's pid); a worker's stdout is its stderr, so nothing printed there
falls between the verdict lines.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.forkserver import flush, forkserver_context, how_ended
from hopper_env.bench.forkserver import start as forkserver_start

#: Seconds the parent waits past a task's timeout before it kills the worker: the
#: worker's own SIGALRM (``episode._deadline``) names the hop it stopped at first.
GRACE_S = 1.0

#: Seconds between a worker's checks that its parent is still alive.
_WATCH_S = 0.2

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


@dataclass(frozen=True)
class Task:
    """A call to run in a worker: ``fn(*args)`` (module-level, so that it pickles);
    `label` names it in errors ("policy X on S seed N"); `timeout_s` is None for no limit."""

    fn: Callable[..., Any]
    args: tuple[Any, ...]
    label: str
    timeout_s: float | None = None
    #: Run in a worker of its own, which before it is sent the task forks a contestant
    #: (referee.py) and calls ``fn(*args, contestant=...)``: the contestant's memory
    #: then holds nothing of the task, and no other task's policy ever ran beside it.
    contestant: bool = False


def _context() -> Any:
    # fork is the cheapest start (docs/harness.md, The referee and the contestant: its cost); a
    # driver with threads (Ray's, a notebook's) forks unsafely, so it uses forkserver.
    if sys.platform == "linux" and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    if sys.platform == "win32":
        return multiprocessing.get_context("spawn")
    return forkserver_context()


def _die_with_parent(driver: int) -> None:
    """Ends this worker when its parent dies (the driver; under forkserver the server,
    which ends with the driver): at once on Linux (the kernel's PR_SET_PDEATHSIG), else
    within `_WATCH_S` (a daemon thread watching the parent's pid)."""
    deathsig = False
    if sys.platform == "linux":
        with contextlib.suppress(Exception):
            import ctypes

            deathsig = ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL) == 0
    parent = os.getppid()
    try:
        os.kill(driver, 0)  # the driver died before the death signal was set
    except ProcessLookupError:
        os._exit(1)
    except OSError:
        pass
    if deathsig:
        _release_forkserver()
        return  # no thread: a worker may fork its contestant

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_WATCH_S)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _release_forkserver() -> None:
    """A forkserver's child holds the server's liveness pipe, so that the server outlives
    its driver while the child lives; this one dies with the server (PR_SET_PDEATHSIG),
    so it lets the pipe go: the driver's death then ends the server, and with it this
    worker and its contestant."""
    with contextlib.suppress(Exception):
        from multiprocessing import forkserver

        server: Any = forkserver._forkserver
        fd = server._forkserver_alive_fd
        if fd is not None and multiprocessing.parent_process() is not None and server._forkserver_pid is None:
            os.close(fd)
            server._forkserver_alive_fd = None


def _serve(conn: Connection, driver: int, fresh: bool = False) -> None:
    """The worker's loop: a task in, ("ok", value) or ("error", text) out, until told
    to stop; it then leaves with os._exit, so a thread the policy left running cannot
    hold it. A `fresh` worker serves one task, with a contestant forked first."""
    _die_with_parent(driver)
    os.dup2(2, 1)  # the policy's prints go to stderr (the log), not to the verdict lines
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    from hopper_env.bench.policies import describe

    while True:
        contestant = None
        if fresh:
            from hopper_env.bench import referee

            referee.not_dumpable()
            contestant = referee.Contestant.fork()
        try:
            task = conn.recv()
        except BaseException:
            os._exit(0)
        if task is None:
            flush()
            os._exit(0)
        try:
            kw = {"contestant": contestant} if task.contestant else {}
            if contestant is not None and not task.contestant:
                contestant.close()
            reply: tuple[str, Any] = ("ok", task.fn(*task.args, **kw))
        except HarnessError as e:
            reply = ("error", str(e))
        except BaseException as e:  # SystemExit or anything else outside a policy call
            reply = ("error", f"{task.label}: {describe(e)}")
        flush()
        try:
            conn.send(reply)
        except BaseException:
            os._exit(1)
        if fresh:
            flush()
            os._exit(0)


class _Worker:
    def __init__(self, ctx: Any, fresh: bool = False) -> None:
        self.conn, child = ctx.Pipe()
        flush()  # a forked child must not inherit (and print again) the parent's buffer
        self.fresh = fresh
        # A fresh worker starts its contestant, which a daemonic process may not.
        self.proc = ctx.Process(target=_serve, args=(child, os.getpid(), fresh), daemon=not fresh)
        forkserver_start(self.proc)
        child.close()
        self.task: tuple[int, Task] | None = None
        self.deadline: float | None = None

    def give(self, i: int, task: Task) -> None:
        self.task = (i, task)
        self.deadline = None if task.timeout_s is None else time.monotonic() + task.timeout_s + GRACE_S
        try:
            self.conn.send(task)
        except (BrokenPipeError, OSError):
            pass  # a dead worker: its sentinel reports it

    def stop(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(None)

    def kill(self) -> None:
        with contextlib.suppress(Exception):
            self.proc.kill()


def run_tasks(tasks: Sequence[Task], workers: int) -> Iterator[tuple[int, Any]]:
    """(task index, value) as each task finishes, across `workers` processes reused
    across tasks. The first task that fails, dies, or runs past its timeout ends the
    iteration with a HarnessError naming it; every worker is killed then (and on
    Ctrl-C or a consumer that stops early)."""
    # A task with a contestant gets a worker of its own from the forkserver, whose
    # server is a fresh interpreter: nothing of this process's memory is in it.
    fresh = any(t.contestant for t in tasks)
    ctx = forkserver_context() if fresh else _context()
    pool = [_Worker(ctx, fresh) for _ in range(max(1, min(workers, len(tasks))))]
    todo = list(enumerate(tasks))[::-1]
    done = 0
    clean = False
    try:
        for w in pool:
            if todo:
                w.give(*todo.pop())
        while done < len(tasks):
            busy = [w for w in pool if w.task is not None]
            deadlines = [w.deadline for w in busy if w.deadline is not None]
            timeout = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], timeout)
            for w in busy:
                assert w.task is not None
                i, task = w.task
                if w.conn in ready:
                    try:
                        status, value = w.conn.recv()
                    except (EOFError, OSError):
                        w.proc.join(1)
                        raise HarnessError(
                            f"{task.label}: the worker process died without a result ({how_ended(w.proc)})"
                        ) from None
                    if status != "ok":
                        raise HarnessError(value)
                    w.task = None
                    done += 1
                    yield i, value
                    if todo:
                        if w.fresh:
                            w.proc.join(1)
                            w.conn.close()
                            pool[pool.index(w)] = w = _Worker(ctx, True)
                        w.give(*todo.pop())
                elif w.proc.sentinel in ready:
                    w.proc.join(1)
                    raise HarnessError(f"{task.label}: the worker process died without a result ({how_ended(w.proc)})")
                elif w.deadline is not None and time.monotonic() >= w.deadline:
                    w.kill()
                    raise HarnessError(
                        f"{task.label} did not finish within {task.timeout_s} s (its worker process was killed)"
                    )
        clean = True
    finally:
        for w in pool:
            if clean:
                w.stop()
            else:
                w.kill()
        for w in pool:
            w.proc.join(1)
            if w.proc.is_alive():  # one that ignored the stop: a hang after its result
                w.kill()
                w.proc.join()
            w.conn.close()


def run_one(task: Task) -> Any:
    """`task`'s value, computed in a worker process."""
    for _, value in run_tasks([task], 1):
        return value
    raise AssertionError("run_tasks gave no value")
