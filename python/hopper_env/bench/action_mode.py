"""The action mode a policy is scored in (docs/harness.md, Action mode).

A policy declares the units of what it returns with an attribute
``action_mode = "metres"`` (the default), ``"normalized"`` or ``"residual"``;
``--action-mode`` on ``run`` and ``score`` gives it for a policy that does not declare
one. The harness builds the environment in that mode, so a normalized policy is never
read as metres. A residual policy may also declare ``residual_base`` and
``residual_scale`` (defaults ``exact_td_1d``, 0.01 m), and any policy ``env_version``
(0 or 1, default 0: what a normalized action means, docs/environment.md, Versions).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.escape import printable
from hopper_env.env import DEFAULT_RESIDUAL_BASE, DEFAULT_RESIDUAL_SCALE, ENV_VERSIONS
from hopper_env.strict_json import is_finite_number

#: The action modes of the environment (docs/environment.md, Action).
ACTION_MODES: tuple[str, ...] = ("metres", "normalized", "residual")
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


def env_kwargs(policy: Any, spec: str, mode: str) -> dict[str, Any]:
    """The environment arguments the policy declares besides its mode: ``env_version``,
    and in the residual mode ``residual_base`` and ``residual_scale``. A declared value
    of the wrong kind is a HarnessError (the environment checks names and ranges)."""
    version = getattr(policy, "env_version", 0)
    if isinstance(version, bool) or version not in ENV_VERSIONS:
        raise HarnessError(f"policy {spec} declares env_version {version!r}; allowed: {list(ENV_VERSIONS)}")
    out: dict[str, Any] = {"env_version": int(version)}
    if mode != "residual":
        for attr in ("residual_base", "residual_scale"):
            if getattr(policy, attr, None) is not None:
                raise HarnessError(f"policy {spec} declares {attr} but its action mode is {mode}, not residual")
        return out
    base = getattr(policy, "residual_base", None)
    scale = getattr(policy, "residual_scale", None)
    if base is not None and not isinstance(base, str):
        raise HarnessError(f"policy {spec} declares residual_base {base!r}; it must be a baseline name")
    if scale is not None and not is_finite_number(scale):
        raise HarnessError(f"policy {spec} declares residual_scale {scale!r}; it must be a number of metres")
    out["residual_base"] = DEFAULT_RESIDUAL_BASE if base is None else base
    out["residual_scale"] = DEFAULT_RESIDUAL_SCALE if scale is None else float(scale)
    return out


def clipped_warning(policy: str, clipped: int, hops: int, mode: str, where: str) -> str | None:
    """A one-line warning when the environment clipped some of a policy's actions over
    its runs (`where` names them: "vertical seed 0" or "4 scenarios x 10 seeds"),
    else None: a policy whose settings are clipped is often returning the other mode's
    units (in the residual mode, the setting may also be clipped at the bounds of the
    box, which is expected). One line per policy and command, not per run (issue 24)."""
    if clipped <= 0:
        return None
    what = f"{clipped} of {hops} actions of {printable(policy)} ({printable(where)}) were clipped"
    if mode == "residual":
        # Expected at the edge of the box: base + scale a past a bound the base sits at.
        return (
            f"hopper-bench: warning: {what}: the action to [-1, 1], or the setting "
            f"base + residual_scale * a to the action bounds"
        )
    other = "normalized" if mode == "metres" else "metres"
    return (
        f"hopper-bench: warning: {what} to the {mode} action bounds; if the policy returns {other} values, "
        f"declare action_mode = '{other}' on it or pass --action-mode {other}"
    )


def clipped_warnings(results: Sequence[Any]) -> list[str]:
    """`clipped_warning` for each policy (and action mode) of `results`, in order of
    first appearance, summed over its runs."""
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in results:
        groups.setdefault((r.policy, r.action_mode), []).append(r)
    lines = []
    for (policy, mode), rs in groups.items():
        clipped = sum(int(r.metrics["clipped_actions"]) for r in rs)
        hops = sum(int(r.metrics["hops"]) for r in rs)
        if len(rs) == 1:
            where = f"{rs[0].scenario} seed {rs[0].seed}"
        else:
            n_sc = len({r.scenario for r in rs})
            n_seeds = len({r.seed for r in rs})
            where = f"{len(rs)} runs: {n_sc} scenario{'s' * (n_sc != 1)} x {n_seeds} seed{'s' * (n_seeds != 1)}"
        w = clipped_warning(policy, clipped, hops, mode, where)
        if w:
            lines.append(w)
    return lines
