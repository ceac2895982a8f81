"""The episode loop: one policy on one scenario with one seed, a row per hop."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

from hopper_env.bench.errors import HarnessError
from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.provenance import scenario_hash
from hopper_env.bench.scenario import resolve_scenario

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
    }


def run_episode(scenario_spec: str, policy_spec: str, seed: int) -> RunResult:
    """One episode of one policy on one scenario."""
    from hopper_env import PneumaticHopperEnv

    name, text = resolve_scenario(scenario_spec)
    policy = resolve_policy(policy_spec)
    env = PneumaticHopperEnv(scenario=json.loads(text))
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    needs_env = bool(getattr(policy, "needs_env", False))
    rows: list[dict[str, Any]] = []
    hop = 0
    while True:
        try:
            action = float(policy(obs, env=env) if needs_env else policy(obs))
        except HarnessError:
            raise
        except Exception as e:
            raise HarnessError(f"policy {policy_spec} failed at hop {hop}: {type(e).__name__}: {e}") from None
        if not math.isfinite(action):
            raise HarnessError(f"policy {policy_spec} returned a non-finite setting {action} at hop {hop}")
        obs, _reward, terminated, truncated, info = env.step(action)
        rows.append(_hop_row(hop + 1, action, info))
        hop += 1
        if terminated or truncated:
            break
    skip = int(json.loads(text).get("skip_hops", 0))
    metrics = compute_metrics(rows, skip, total_hops=len(env.targets))
    env.close()
    return RunResult(name, scenario_hash(text), policy_spec, seed, rows, skip, metrics)
