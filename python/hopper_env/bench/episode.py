"""One episode's record (RunResult, its CSV columns, a row per hop) and the helpers the
referee flies it with (referee.py, which has ``run_episode``)."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import threading
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

from hopper_env.bench.action_mode import DEFAULT_ACTION_MODE
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.policies import as_setting, describe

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
    #: Whether the policy read the simulator (``needs_env``): the privileged track,
    #: never ranked among observation-only controllers (docs/harness.md).
    privileged: bool = False


#: The mark of a privileged policy on boards, reports and verdict lines.
PRIVILEGED_MARK = "privileged: sees the simulator"


def hop_row(hop: int, action: float, info: dict[str, Any]) -> dict[str, Any]:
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
def deadline(timeout_s: float | None, message: Callable[[], str]) -> Iterator[None]:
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


def ask(policy: Callable[..., Any], policy_spec: str, hop: int, obs: Any, env: Any) -> float:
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


def model_plant_of(text: str, policy_spec: str) -> dict[str, Any] | None:
    """The scenario's plant overrides ({} when it has none), for a model baseline;
    None for any other policy."""
    from hopper_env import baselines

    if policy_spec not in baselines.MODEL_NAMES:
        return None
    plant = (json.loads(text).get("overrides") or {}).get("plant") or {}
    return dict(plant)


def make_env(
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
