"""The action mode a policy is scored in (docs/harness.md, Action mode).

A policy declares the units of what it returns with an attribute
``action_mode = "metres"`` (the default) or ``"normalized"``; ``--action-mode`` on
``run`` and ``score`` gives it for a policy that does not declare one. The harness
builds the environment in that mode, so a normalized policy is never read as metres.
"""

from __future__ import annotations

from typing import Any

from hopper_env.bench.errors import HarnessError

#: The action modes of the environment (docs/environment.md, Action).
ACTION_MODES: tuple[str, ...] = ("metres", "normalized")
DEFAULT_ACTION_MODE = "metres"


def policy_action_mode(policy: Any, spec: str, flag: str | None = None) -> str:
    """The mode to build the environment in: the policy's declared ``action_mode``, or
    `flag` (``--action-mode``), or metres. A declared mode that is not one of
    `ACTION_MODES`, or that contradicts `flag`, is a HarnessError."""
    if flag is not None and flag not in ACTION_MODES:
        raise HarnessError(f"--action-mode must be one of {', '.join(ACTION_MODES)}, got '{flag}'")
    declared = getattr(policy, "action_mode", None)
    if declared is not None and declared not in ACTION_MODES:
        raise HarnessError(
            f"policy {spec} declares action_mode {declared!r}; allowed: {', '.join(repr(m) for m in ACTION_MODES)}"
        )
    if flag is not None and declared is not None and flag != declared:
        raise HarnessError(f"policy {spec} declares action_mode '{declared}' but --action-mode {flag} was given")
    return str(flag or declared or DEFAULT_ACTION_MODE)


def clipped_warning(policy: str, scenario: str, seed: int, clipped: int, hops: int, mode: str) -> str | None:
    """A one-line warning when the environment clipped some of a run's actions, else None:
    a policy whose settings are clipped is often returning the other mode's units."""
    if clipped <= 0:
        return None
    other = "normalized" if mode == "metres" else "metres"
    return (
        f"hopper-bench: warning: {clipped} of {hops} actions of {policy} on {scenario} seed {seed} were "
        f"clipped to the {mode} action bounds; if the policy returns {other} values, declare "
        f"action_mode = '{other}' on it or pass --action-mode {other}"
    )
