"""The episode loop: one policy on one scenario with one seed, a row per hop."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import threading
from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from hopper_env.bench.action_mode import DEFAULT_ACTION_MODE, env_kwargs, policy_action_mode
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.policies import as_setting, describe, resolve_policy
from hopper_env.bench.provenance import scenario_hash
from hopper_env.bench.seeds import check_held_out
from hopper_env.scenarios import resolve_scenario

if TYPE_CHECKING:
    from hopper_env import PneumaticHopperEnv

#: Keys of a per-hop row, in the order of the CSV columns.
CSV_COLUMNS = (
    "hop",
    "target_height",
    "apex_height",
    "error",
    "target_speed",
    "speed",
    "action",
    "action_applied",
    "l_td",
    "theta_td",
    "theta_lo",
    "t_stance",
    "failure",
)


@dataclasses.dataclass
class RunResult:
    scenario: str
    scenario_hash: str
    policy: str
    seed: int
    rows: list[dict[str, Any]]
    skip_hops: int
    metrics: dict[str, Any]
    action_mode: str = DEFAULT_ACTION_MODE
    #: Plant overrides a model baseline was told (``--model-knows-plant``); None: the
    #: nominal plant (or not a model baseline).
    model_plant: dict[str, Any] | None = None


def _hop_row(hop: int, action: float, info: dict[str, Any]) -> dict[str, Any]:
    """The row of hop number `hop` (from 1) from the setting asked for and the step's info."""
    return {
        "hop": hop,
        "target_height": info["target_height"],
        "apex_height": info["apex_height"],
        "error": info["error"],
        "target_speed": info["target_speed"],
        "speed": info["speed"],
        "action": action,
        "action_applied": info["action_applied"],
        "l_td": info["l_td"],
        "theta_td": info["theta_td"],
        "theta_lo": info["theta_lo"],
        "t_stance": info["t_stance"],
        "failure": info.get("failure") or "",
        # Counted into the metrics' clipped_actions; not a CSV column.
        "action_clipped": bool(info.get("action_clipped", False)),
    }


class EpisodeTimeout(HarnessError):
    """An episode ran past its ``timeout_s``."""


@contextlib.contextmanager
def _deadline(timeout_s: float | None, message: Callable[[], str]) -> Iterator[None]:
    """Raises EpisodeTimeout(message()) in the block once `timeout_s` seconds have passed.

    SIGALRM interrupts Python code (a policy in an endless loop); a call into native code
    is interrupted when it returns to Python.
    """
    if timeout_s is None:
        yield
        return
    if not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        raise HarnessError("--timeout-s needs SIGALRM in the main thread (POSIX)")

    def fire(signum: int, frame: Any) -> None:
        raise EpisodeTimeout(message())

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _ask(policy: Callable[..., Any], policy_spec: str, hop: int, obs: Any, env: Any) -> float:
    """The policy's setting for this hop; any failure of the policy is a HarnessError."""
    try:
        value = policy(obs, env=env) if env is not None else policy(obs)
    except (KeyboardInterrupt, HarnessError):
        raise
    except BaseException as e:  # sys.exit() in a policy is its failure, not the harness's exit
        raise HarnessError(f"policy {policy_spec} failed at hop {hop}: {describe(e)}") from None
    try:
        action = as_setting(value)
    except (TypeError, ValueError, OverflowError) as e:
        raise HarnessError(
            f"policy {policy_spec} returned {e} at hop {hop}; a policy returns a real number "
            "(int, float, numpy scalar or size-1 array)"
        ) from None
    if not math.isfinite(action):
        raise HarnessError(f"policy {policy_spec} returned a non-finite setting {action} at hop {hop}")
    return action


def run_episode(
    scenario_spec: str | Mapping[str, Any],
    policy_spec: str,
    seed: int,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
) -> RunResult:
    """One episode of one policy on one scenario, ended with EpisodeTimeout after
    `timeout_s` seconds (None: no limit), in the policy's action mode (`action_mode`:
    the ``--action-mode`` flag, None for the policy's own or metres). With
    `model_knows_plant` a model baseline is told the scenario's plant overrides; by
    default it models the nominal plant."""
    hop = 0

    def late() -> str:
        return f"policy {policy_spec} did not finish the episode within {timeout_s} s (stopped at hop {hop})"

    with _deadline(timeout_s, late):
        name, text = resolve_scenario(scenario_spec)
        model_plant = _model_plant(text, policy_spec) if model_knows_plant else None
        policy = resolve_policy(policy_spec, model_plant)
        mode = policy_action_mode(policy, policy_spec, action_mode)
        check_held_out(policy, policy_spec, [seed])
        env = _make_env(text, mode, policy_spec, env_kwargs(policy, policy_spec, mode))
        obs, _ = env.reset(seed=seed)
        if hasattr(policy, "reset"):
            try:
                policy.reset()
            except (KeyboardInterrupt, HarnessError):
                raise
            except BaseException as e:
                raise HarnessError(f"policy {policy_spec} failed in reset(): {describe(e)}") from None
        pass_env = env if getattr(policy, "needs_env", False) else None
        rows: list[dict[str, Any]] = []
        while True:
            action = _ask(policy, policy_spec, hop, obs, pass_env)
            obs, _reward, terminated, truncated, info = env.step(action)
            rows.append(_hop_row(hop + 1, action, info))
            hop += 1
            if terminated or truncated:
                break
    skip = int(json.loads(text).get("skip_hops", 0))
    metrics = compute_metrics(rows, skip, total_hops=len(env.targets))
    env.close()
    return RunResult(name, scenario_hash(text), policy_spec, seed, rows, skip, metrics, mode, model_plant)


def _model_plant(text: str, policy_spec: str) -> dict[str, Any] | None:
    """The scenario's plant overrides ({} when it has none), for a model baseline;
    None for any other policy."""
    from hopper_env import baselines

    if policy_spec not in baselines.MODEL_NAMES:
        return None
    plant = (json.loads(text).get("overrides") or {}).get("plant") or {}
    return dict(plant)


def _make_env(
    text: str,
    action_mode: str = DEFAULT_ACTION_MODE,
    policy_spec: str = "",
    kwargs: dict[str, Any] | None = None,
) -> PneumaticHopperEnv:
    from hopper_env import PneumaticHopper3DEnv, PneumaticHopperEnv
    from hopper_env.scenarios import scenario_model

    try:
        if scenario_model(text) == "3d":
            # The 3-D environment has one version, the planar v1's. An undeclared version
            # reads as 0, which in metres differs from v1 only in the reward (not scored);
            # v0's normalized and residual actions map differently, so those are refused.
            kw = dict(kwargs or {})
            version = kw.pop("env_version", 1)
            if version != 1 and action_mode != "metres":
                raise HarnessError(
                    f"policy {policy_spec} acts in the {action_mode} mode of env_version {version}; "
                    "the 3-D environment has that mode in version 1 only"
                )
            return PneumaticHopper3DEnv(scenario=json.loads(text), action_mode=action_mode, **kw)  # type: ignore[return-value]
        return PneumaticHopperEnv(scenario=json.loads(text), action_mode=action_mode, **(kwargs or {}))
    except ValueError as e:
        # A bad residual_base or residual_scale that the policy declared.
        raise HarnessError(f"policy {policy_spec}: {e}") from None
