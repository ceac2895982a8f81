"""The published height controllers and their improved variants, as policies.

Each policy is callable on an observation (the environment's float32 vector, or any
sequence of ``OBS_DIM`` numbers) and returns the leg setting in metres::

    from hopper_env import baselines
    policy = baselines.make("paper_1d")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(policy(obs))

| name          | what                                                                  |
|---------------|-----------------------------------------------------------------------|
| ``paper_1d``  | the paper's reduced 1-D model (Eqs. 4-5), faithful                    |
| ``paper_2d``  | the paper's 2-D model (Eqs. 2-3), faithful, symmetry assumptions kept |
| ``fixed``     | a constant setting (default 0.27 m; ``make("fixed", setting=...)``)    |
| ``exact_td_1d`` | 1-D model, measured apex, touch-down height solved as a fixed point |
| ``exact_td_2d`` | 2-D model, measured apex, touch-down height solved as a fixed point |
| ``oracle``    | root-finds the setting on a copy of the true simulator (needs the env) |

The models use the nominal plant (the paper's Table III); a scenario with model
mismatch changes the simulated plant, not the controllers' model.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core

#: Every baseline name accepted by :func:`make`.
NAMES: tuple[str, ...] = tuple(_core.baseline_names())


class BaselinePolicy:
    """A Rust baseline acting on the observation alone."""

    needs_env = False

    def __init__(self, name: str, setting: float | None = None) -> None:
        self._policy = _core.Policy(name, setting)
        self.name = name

    def __call__(self, obs: Sequence[float] | np.ndarray, env: Any = None) -> float:
        return self._policy.act(np.asarray(obs, dtype=np.float64).reshape(-1))

    def reset(self) -> None:
        self._policy.reset()

    def __repr__(self) -> str:
        return f"BaselinePolicy({self.name!r})"


class OraclePolicy:
    """Finds, on a copy of the environment's simulator, the setting whose next apex is
    the target (to ``tol`` metres). An upper bound, not a realisable controller."""

    needs_env = True
    name = "oracle"

    def __init__(self, tol: float = 1e-7) -> None:
        if not (tol > 0 and np.isfinite(tol)):
            raise ValueError(f"tol must be a positive number of metres, got {tol}")
        self.tol = float(tol)

    def __call__(self, obs: Any, env: Any = None) -> float:
        core = getattr(getattr(env, "unwrapped", env), "core", None)
        if core is None:
            raise TypeError("the oracle needs the environment: call policy(obs, env=env)")
        return _core.oracle_setting(core, self.tol)

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        return "OraclePolicy()"


def make(name: str, **kwargs: Any) -> BaselinePolicy | OraclePolicy:
    """A baseline by name; ``fixed`` takes ``setting`` (m), ``oracle`` takes ``tol``."""
    if name == "oracle":
        return OraclePolicy(**kwargs)
    if name not in NAMES:
        raise ValueError(f"unknown policy '{name}'; known: {', '.join(NAMES)}")
    setting = kwargs.pop("setting", None)
    if kwargs:
        raise TypeError(f"unexpected arguments for {name}: {', '.join(kwargs)}")
    if setting is not None and name != "fixed":
        raise TypeError(f"only 'fixed' takes a setting, not '{name}'")
    return BaselinePolicy(name, setting)
