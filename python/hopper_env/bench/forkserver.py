"""The forkserver the harness starts its referee workers and contestants from
(docs/harness.md, The referee and the contestant): its server is a fresh interpreter,
so that a process it forks holds nothing of the driver's memory."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
from collections.abc import Sequence
from typing import Any

#: Modules the forkserver's server imports besides the harness (`preload`).
_EXTRA_PRELOAD: list[str] = []


def preload(modules: Sequence[str]) -> None:
    """`modules` imported once in the forkserver's server (when it has not started yet),
    not in every worker it forks: torch and SB3 for ``sb3:`` policies."""
    for m in modules:
        if m not in _EXTRA_PRELOAD:
            _EXTRA_PRELOAD.append(m)


def forkserver_context() -> Any:
    """The forkserver context, its server preloaded with the harness: imported once in
    the server, not in every worker it forks."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["hopper_env.bench.referee", "hopper_env.bench.commands.common", *_EXTRA_PRELOAD])
    return ctx


def flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(BaseException):
            stream.flush()


def start(proc: Any) -> None:
    """`proc` started without its preparation naming this process's ``__main__``: a
    forkserver child would otherwise import the caller's main module (a user's script,
    its top-level code run again in every referee and contestant)."""
    main = sys.modules.get("__main__")
    saved: dict[str, Any] = {
        k: main.__dict__[k] for k in ("__file__", "__spec__") if main is not None and k in main.__dict__
    }
    try:
        if main is not None:
            main.__dict__.pop("__file__", None)
            main.__dict__["__spec__"] = None
        proc.start()
    finally:
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


def how_ended(proc: Any) -> str:
    """How process `proc` (a multiprocessing.Process or the referee's forked one) ended:
    its exit code, or the signal that killed it (SIGXCPU: its CPU-time limit)."""
    code = proc.exitcode
    if code is not None and code < 0:
        with contextlib.suppress(ValueError):
            name = signal.Signals(-code).name
            if name == "SIGXCPU":
                return "signal SIGXCPU: its CPU-time limit was reached"
            return f"signal {name}"
        return f"signal {-code}"
    return f"exit code {code}"
