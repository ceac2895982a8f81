"""Policy loading: a baseline name or ``module:attribute`` to a callable.

A policy is anything callable on the float32 observation that returns the leg setting
in metres. Policies that need the simulator itself (the oracle) declare
``needs_env = True`` and are called as ``policy(obs, env=env)``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from hopper_env.bench.errors import HarnessError


def resolve_policy(spec: str) -> Callable[..., float]:
    """A baseline name, or ``module:attribute`` naming a callable (or a class to
    instantiate with no arguments)."""
    from hopper_env import baselines

    if ":" not in spec:
        if spec not in baselines.NAMES:
            raise HarnessError(
                f"unknown policy '{spec}'; baselines: {', '.join(baselines.NAMES)}, or give module:callable"
            )
        return baselines.make(spec)
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as e:  # any import-time failure is the user's module's
        raise HarnessError(f"cannot import module '{module_name}': {type(e).__name__}: {e}") from None
    target: Any = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise HarnessError(f"module '{module_name}' has no attribute '{attr}'")
        target = getattr(target, part)
    if isinstance(target, type):
        try:
            target = target()
        except Exception as e:
            raise HarnessError(f"cannot instantiate {spec}: {type(e).__name__}: {e}") from None
    if not callable(target):
        raise HarnessError(f"{spec} is not callable")
    return target  # type: ignore[no-any-return]
