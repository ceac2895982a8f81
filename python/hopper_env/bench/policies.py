"""Policy loading: a baseline name or ``module:attribute`` to a callable.

A policy is anything callable on the float32 observation that returns the leg setting
in metres. Policies that need the simulator itself (the oracle) declare
``needs_env = True`` and are called as ``policy(obs, env=env)``.
"""

from __future__ import annotations

import importlib
import numbers
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.extras import require_rl


def resolve_policy(spec: str, model_plant: Mapping[str, Any] | None = None) -> Callable[..., float]:
    """A baseline name, ``tuned:PATH`` (a parameter file of ``hopper-bench tune``),
    ``learned:PATH`` (an actor ``.npz`` of ``hopper-bench train``), ``sb3:PATH.zip`` (an
    SB3 model, cached per process; needs the ``[rl]`` extra), or
    ``module:attribute`` naming a callable (or a class to instantiate with no
    arguments). A model baseline (``baselines.MODEL_NAMES``) is told the plant overrides
    ``model_plant`` when given (``--model-knows-plant``); other policies ignore them."""
    from hopper_env import baselines

    if spec.startswith("tuned:"):
        return _tuned(spec.removeprefix("tuned:"))
    if spec.startswith("learned:"):
        return _learned(spec.removeprefix("learned:"))
    if spec.startswith("sb3:"):
        return _sb3(spec.removeprefix("sb3:"))
    if ":" not in spec:
        spec = baselines.canonical(spec)
        if spec not in baselines.NAMES:
            raise HarnessError(
                f"unknown policy '{spec}'; baselines: {', '.join(baselines.NAMES)}, or give module:callable"
            )
        if model_plant is not None and spec in baselines.MODEL_NAMES:
            return baselines.make(spec, params=model_plant)
        return baselines.make(spec)
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # any import-time failure is the user's module's, sys.exit() included
        raise HarnessError(f"cannot import module '{module_name}': {describe(e)}") from None
    target: Any = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise HarnessError(f"module '{module_name}' has no attribute '{attr}'")
        target = getattr(target, part)
    if isinstance(target, type):
        try:
            target = target()
        except KeyboardInterrupt:
            raise
        except BaseException as e:
            raise HarnessError(f"cannot instantiate {spec}: {describe(e)}") from None
    if not callable(target):
        raise HarnessError(f"{spec} is not callable")
    return target  # type: ignore[no-any-return]


def _tuned(path: str) -> Callable[..., float]:
    """A tuned controller's parameter file (docs/harness.md, Tuned controllers)."""
    from hopper_env import tuned

    try:
        return tuned.load(path)
    except ValueError as e:
        raise HarnessError(str(e)) from None


def _learned(path: str) -> Callable[..., float]:
    """An exported actor (docs/harness.md, Learned controllers); numpy only."""
    from hopper_env import learned

    try:
        return learned.load(path)
    except ValueError as e:
        raise HarnessError(str(e)) from None


def _sb3(path: str) -> Callable[..., float]:
    """An SB3 model, loaded once per process (docs/harness.md, Learned controllers)."""
    require_rl("--policy sb3:PATH")
    from hopper_env import sb3

    try:
        return sb3.SB3Policy(path)
    except ValueError as e:
        raise HarnessError(str(e)) from None


def describe(e: BaseException) -> str:
    """An exception on one line: its type, and its message when it has one."""
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def as_setting(value: Any) -> float:
    """The leg setting a policy returned, as a float.

    Only real numbers are settings: int and float, numpy integer and floating scalars,
    and arrays of those with exactly one element. A bool, a string, a complex number or
    None is an error (a TypeError naming what came back), never silently converted.
    """
    if isinstance(value, np.ndarray):
        if value.size != 1:
            raise TypeError(f"an array of shape {value.shape}")
        value = value.reshape(-1)[0]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{type(value).__name__} {value!r}")
    return float(value)
