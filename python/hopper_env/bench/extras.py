"""What the optional extras bring, in one place: the one-line error naming the extra
to install (docs/harness.md), and the progress bar that shows when tqdm is there."""

from __future__ import annotations

import importlib
from typing import Any

from hopper_env.bench.errors import HarnessError


class MissingExtra(HarnessError):
    """An optional extra of the package is not installed."""


def install_hint(extra: str) -> str:
    return f"pip install 'hopper_env[{extra}]'"


def missing(what: str, extra: str) -> MissingExtra:
    """The error for `what` ("tune needs the cma package") without the `extra`."""
    return MissingExtra(f"{what}: {install_hint(extra)}")


def require(what: str, extra: str, *modules: str) -> Any:
    """Imports `modules` (the first one returned), else raises ``missing(what, extra)``."""
    try:
        found = [importlib.import_module(m) for m in modules]
    except ImportError:
        raise missing(what, extra) from None
    return found[0]


def check_installed(what: str, extra: str, *modules: str) -> None:
    """``missing(what, extra)`` unless `modules` can be found, none imported: the
    driver's check before a contestant imports them."""
    import importlib.util

    for m in modules:
        try:
            found = importlib.util.find_spec(m) is not None
        except (ImportError, ValueError):  # a None entry in sys.modules
            found = False
        if not found:
            raise missing(what, extra)


def require_rl(what: str) -> None:
    """stable-baselines3 and torch, the ``[rl]`` extra."""
    require(f"{what} needs stable-baselines3 and torch", "rl", "stable_baselines3", "torch")


class _NoBar:
    """A bar that shows nothing but counts as tqdm's does (`n`)."""

    def __init__(self) -> None:
        self.n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix(self, **kw: Any) -> None:
        pass

    def close(self) -> None:
        pass


def progress(total: int, enabled: bool, unit: str, desc: str | None = None) -> Any:
    """A tqdm bar of `total` steps when `enabled` and tqdm is installed (it comes with
    no extra of its own), else one that shows nothing; both have n, update, set_postfix
    and close."""
    if not enabled:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    # No monitor thread: a driver without threads forks its workers, the cheap start
    # (docs/harness.md, The referee and the contestant).
    tqdm.monitor_interval = 0
    return tqdm(total=total, unit=unit, desc=desc, leave=False)
