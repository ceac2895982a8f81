"""The published height controllers and their improved variants, as policies.

Each policy is callable on an observation (the environment's float32 vector, or any
sequence of ``OBS_DIM`` numbers) and returns the leg setting in metres::

    from hopper_env import baselines
    policy = baselines.make("paper_1d")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(policy(obs))

| name          | what                                                                  |
|---------------|-----------------------------------------------------------------------|
| ``paper_1d``  | the paper's reduced 1-D model (Eqs. 4-5), literal                     |
| ``paper_2d_theta_behind`` | the 2-D model (Eqs. 2-3), literal, theta from the ground behind the foot |
| ``fixed``     | a constant setting (default 0.27 m; ``make("fixed", setting=...)``)    |
| ``exact_td_1d`` | 1-D model, measured apex, touch-down height solved as a fixed point |
| ``exact_td_2d`` | 2-D model, measured apex, touch-down height solved as a fixed point |
| ``oracle``    | root-finds the setting on a copy of the true simulator (needs the env) |
| ``oracle_lookahead`` | searches this hop's setting over the next hops on copies (needs the env) |
| ``paper_1d_*``, ``paper_2d_*`` | the paper's models under other readings (see docs/baselines.md, Readings) |

The readings beside ``paper_1d`` / ``paper_2d_theta_behind``, each named by what it
changes: ``fixed_point`` (touch-down height from the setting being chosen, a fixed
point), ``measured_apex`` (the measured apex instead of the one rebuilt from the
previous lift-off), ``theta_ahead`` (the printed lift-off rate with the paper's theta
read from the ground ahead of the foot, where it is the leg's kinematic rate: as
literal as ``theta_behind``), ``symmetric_lo`` (theta_lo^{k+1} = pi - theta_td^k
instead of theta_lo^k); ``MODEL_NAMES`` lists the baselines built on a model. The
names before plant version 4 (``paper_2d``, ``paper_2d_kinematic``, ...) are
deprecated aliases, ``DEPRECATED_ALIASES``: :func:`make` accepts them with a
``DeprecationWarning``.

The models use the nominal plant (the paper's Table III) unless told another:
``make(name, params={"m_s": 9.2, "n_poly": 1.4})`` gives the model those plant
parameters (keys and ranges of a scenario's ``overrides.plant``). A scenario with
model mismatch changes the simulated plant, not the controllers' model, unless the
controller is made with the same ``params``.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from .scenarios import _json_default

#: Every baseline name accepted by :func:`make`.
NAMES: tuple[str, ...] = tuple(_core.baseline_names())
#: The baselines built on the paper's models: the ones that take ``params``.
MODEL_NAMES: tuple[str, ...] = tuple(_core.model_baseline_names())
#: The baselines that act on the environment (``needs_env``), not on the observation.
ENV_NAMES: tuple[str, ...] = ("oracle", "oracle_lookahead")
#: What the lookahead oracle's horizon knows of the targets (docs/baselines.md,
#: oracle_lookahead, Information).
PREVIEWS: tuple[str, ...] = ("targets", "held")
#: Hops the lookahead oracle scores each candidate over by default (docs/baselines.md,
#: oracle_lookahead), and the longest horizon it takes.
LOOKAHEAD_HORIZON: int = _core.LOOKAHEAD_HORIZON
LOOKAHEAD_MAX_HORIZON: int = _core.LOOKAHEAD_MAX_HORIZON
#: Retired names and the names they stand for (docs/baselines.md, Renamed readings);
#: accepted by :func:`make` and ``--policy``, listed nowhere else.
DEPRECATED_ALIASES: dict[str, str] = dict(_core.baseline_aliases())


def canonical(name: str) -> str:
    """The registered name `name` stands for: a deprecated alias's new name (with a
    ``DeprecationWarning``), else `name`."""
    new = DEPRECATED_ALIASES.get(name)
    if new is None:
        return name
    warnings.warn(
        f"baseline '{name}' is now '{new}' (docs/baselines.md, Renamed readings)", DeprecationWarning, stacklevel=3
    )
    return new


class BaselinePolicy:
    """A Rust baseline acting on the observation alone."""

    needs_env = False

    def __init__(self, name: str, setting: float | None = None, params: Mapping[str, Any] | None = None) -> None:
        plant_json = None if params is None else plant_overrides_json(params)
        self._policy = _core.Policy(name, setting, plant_json)
        self.name = name
        #: The plant overrides the model was told (None: the nominal plant).
        self.params = None if params is None else dict(params)

    def __call__(self, obs: Sequence[float] | np.ndarray, env: Any = None) -> float:
        arr = np.asarray(obs, dtype=np.float64).reshape(-1)
        # On the 3-D plant a planar controller reads the planar entries, which the
        # observation gives in the commanded frame (docs/environment3d.md, Baselines).
        if arr.shape[0] == _core.OBS3D_DIM:
            arr = arr[: _core.OBS_DIM]
        return self._policy.act(arr)

    def reset(self) -> None:
        self._policy.reset()

    def __repr__(self) -> str:
        if self.params is None:
            return f"BaselinePolicy({self.name!r})"
        return f"BaselinePolicy({self.name!r}, params={self.params!r})"


class OraclePolicy:
    """Finds, on a copy of the environment's simulator, the setting whose next apex is
    the target (to ``tol`` metres). A reference on the true simulator, not a realisable
    controller, and not an upper bound: it looks one hop ahead (docs/baselines.md, oracle)."""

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
        if isinstance(core, _core.Env3d):
            return _core.oracle_setting_3d(core, self.tol)
        return _core.oracle_setting(core, self.tol)

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        return "OraclePolicy()"


class OracleLookaheadPolicy:
    """At each apex, tries candidate settings for this hop, scores each over the next
    ``horizon`` hops (this one, then the greedy oracle) on copies of the true simulator,
    and takes the cheapest; ties go to the greedy oracle's setting (docs/baselines.md,
    oracle_lookahead). A reference on the true simulator, not a realisable controller,
    and one planner's result, not an upper bound."""

    needs_env = True
    name = "oracle_lookahead"

    def __init__(self, tol: float = 1e-7, horizon: int = LOOKAHEAD_HORIZON, preview: str = "targets") -> None:
        if not (tol > 0 and np.isfinite(tol)):
            raise ValueError(f"tol must be a positive number of metres, got {tol}")
        if isinstance(horizon, bool) or not isinstance(horizon, int) or not 1 <= horizon <= LOOKAHEAD_MAX_HORIZON:
            raise ValueError(f"horizon = {horizon!r} is out of range; allowed [1, {LOOKAHEAD_MAX_HORIZON}] hops")
        if preview not in PREVIEWS:
            raise ValueError(f"preview = {preview!r}; allowed: {', '.join(map(repr, PREVIEWS))}")
        self.tol = float(tol)
        self.horizon = horizon
        #: "targets": the horizon sees the scenario's coming targets (the shipped oracle);
        #: "held": only the coming hop's, taken to hold, as an agent's observation tells.
        self.preview = preview

    def __call__(self, obs: Any, env: Any = None) -> float:
        core = getattr(getattr(env, "unwrapped", env), "core", None)
        if core is None:
            raise TypeError("the lookahead oracle needs the environment: call policy(obs, env=env)")
        if isinstance(core, _core.Env3d):
            raise ValueError("oracle_lookahead has no 3-D version; the 3-D plant's upper bound is 'oracle'")
        return _core.oracle_lookahead_setting(core, self.tol, self.horizon, self.preview == "held")

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        held = ", preview='held'" if self.preview == "held" else ""
        return f"OracleLookaheadPolicy(horizon={self.horizon}{held})"


def plant_overrides_json(params: Mapping[str, Any]) -> str:
    """Plant overrides (``{"m_s": 9.2}``) as JSON for the core, which validates them
    like a scenario's ``overrides.plant``."""
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a dict of plant parameters like {{'m_s': 9.2}}, got {type(params).__name__}")
    try:
        return json.dumps(dict(params), allow_nan=False, default=_json_default)
    except ValueError as e:
        raise ValueError(f"params values must be finite numbers: {e}") from None


def make(name: str, **kwargs: Any) -> BaselinePolicy | OraclePolicy | OracleLookaheadPolicy:
    """A baseline by name; ``fixed`` takes ``setting`` (m), ``oracle`` takes ``tol``,
    ``oracle_lookahead`` takes ``tol``, ``horizon`` (hops) and ``preview`` (``PREVIEWS``),
    the model baselines (``MODEL_NAMES``) take ``params``: plant overrides their model
    is told (default: the nominal plant). A deprecated alias builds its new name."""
    name = canonical(name)
    if name == "oracle":
        return OraclePolicy(**kwargs)
    if name == "oracle_lookahead":
        return OracleLookaheadPolicy(**kwargs)
    if name not in NAMES:
        raise ValueError(f"unknown policy '{name}'; known: {', '.join(NAMES)}")
    setting = kwargs.pop("setting", None)
    params = kwargs.pop("params", None)
    if kwargs:
        raise TypeError(f"unexpected arguments for {name}: {', '.join(kwargs)}")
    if setting is not None and name != "fixed":
        raise TypeError(f"only 'fixed' takes a setting, not '{name}'")
    if params is not None and name not in MODEL_NAMES:
        raise TypeError(f"only the model baselines take params, not '{name}'")
    return BaselinePolicy(name, setting, params)
