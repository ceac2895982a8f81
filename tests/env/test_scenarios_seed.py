"""``scenarios.draws_from_seed`` against the core (docs/harness.md, Leaderboard,
Protocol): a scenario it calls seed-free flies the same bits under two seeds, one it
says draws from its seed flies different episodes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hopper_env import baselines
from hopper_env.env import PneumaticHopperEnv
from hopper_env.env3d import PneumaticHopper3DEnv
from hopper_env.scenarios import builtin_scenarios, draws_from_seed, resolve_scenario, scenario_model


def _episode(scenario: str, seed: int) -> np.ndarray:
    _, text = resolve_scenario(scenario)
    env = (
        PneumaticHopper3DEnv(scenario=scenario)
        if scenario_model(text) == "3d"
        else PneumaticHopperEnv(scenario=scenario)
    )
    policy = baselines.make("exact_td_1d")
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(25):
        obs, _, term, trunc, _ = env.step(np.array([policy(obs[:16])], dtype=np.float64))
        out.append(obs)
        if term or trunc:
            break
    return np.array(out)


@pytest.mark.parametrize("name", builtin_scenarios())
def test_the_rule_matches_what_the_core_draws(name: str) -> None:
    _, text = resolve_scenario(name)
    same = np.array_equal(_episode(name, 0), _episode(name, 1))
    assert same == (not draws_from_seed(text))


@pytest.mark.parametrize(
    "change",
    [
        {"initial": {"y0": 0.75, "xdot0": 0.0, "y0_jitter": 0.01}},
        {"noise": {"height": 0.001}},
        {"noise": {"action": 0.001}},
    ],
)
def test_each_source_of_randomness_counts(change: dict[str, object]) -> None:
    _, text = resolve_scenario("vertical")
    sc = {**json.loads(text), **change}
    _, changed = resolve_scenario(sc)
    assert not draws_from_seed(text) and draws_from_seed(changed)
