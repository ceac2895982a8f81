"""Statistics shared by the harness's tables: the bootstrap interval of a mean over seeds,
and the Student-t interval of a mean over training seeds."""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any

import numpy as np

#: The bootstrap of a mean tracking score over seeds (sweeps, the leaderboard).
CONFIDENCE = 0.95
N_RESAMPLES = 9999
METHOD = "percentile"


def bootstrap_ci(values: Sequence[float], seed: int) -> tuple[float | None, float | None]:
    """The 95 % percentile-bootstrap interval of the mean of `values` (scipy's, seeded);
    None for fewer than two values, the value itself when all are equal."""
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return None, None
    if np.all(x == x[0]):
        return float(x[0]), float(x[0])
    from scipy import stats

    kw: dict[str, Any] = {"confidence_level": CONFIDENCE, "n_resamples": N_RESAMPLES, "method": METHOD}
    rng = np.random.default_rng(seed)
    # scipy 1.15 renamed random_state to rng.
    kw["rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"] = rng
    res = stats.bootstrap((x,), np.mean, **kw)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def t_interval(values: Sequence[float]) -> tuple[float | None, float | None]:
    """The 95 % Student-t interval of the mean of `values` over training seeds (the
    leaderboard's zoo rows, the zoo's report; a bootstrap of three values says
    nothing); None for fewer than two."""
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return None, None
    from scipy import stats

    half = float(stats.t.ppf(CONFIDENCE / 2 + 0.5, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    m = float(x.mean())
    return m - half, m + half
