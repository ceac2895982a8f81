"""The baselines as Python policies."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from hopper_env import baselines


def test_names_include_the_paper_controllers_and_the_oracle() -> None:
    for name in ("paper_1d", "paper_2d_theta_behind", "fixed", "exact_td_1d", "exact_td_2d", "oracle"):
        assert name in baselines.NAMES
    assert set(baselines.ENV_NAMES) == {"oracle", "oracle_lookahead"} < set(baselines.NAMES)


@pytest.mark.parametrize("name", [n for n in baselines.NAMES if n not in baselines.ENV_NAMES])
def test_policies_give_settings_within_the_leg_range(name: str) -> None:
    env = gym.make(hopper_env.ENV_ID, scenario="vertical_short")
    policy = baselines.make(name)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        a = policy(obs)
        assert isinstance(a, float) and 0.15 <= a <= 0.285
        obs, *_ = env.step(a)


def test_fixed_takes_a_setting_and_rejects_bad_ones() -> None:
    assert baselines.make("fixed", setting=0.25)(np.zeros(hopper_env.OBS_DIM)) == 0.25
    with pytest.raises(ValueError, match="setting"):
        baselines.make("fixed", setting=float("nan"))
    with pytest.raises(ValueError, match="unknown policy 'nope'"):
        baselines.make("nope")
    with pytest.raises(ValueError, match="observation"):
        baselines.make("paper_1d")(np.zeros(3))


def test_oracle_hits_reachable_targets_to_10_micrometres() -> None:
    env = gym.make(hopper_env.ENV_ID, scenario="vertical_short")
    oracle = baselines.make("oracle")
    obs, _ = env.reset(seed=0)
    errors = []
    for _ in range(20):
        a = oracle(obs, env=env)
        obs, _, term, trunc, info = env.step(a)
        if 0.15 < a < 0.285:
            errors.append(abs(info["error"]))
        if term or trunc:
            break
    assert len(errors) >= 10
    assert max(errors) < 1e-5
    with pytest.raises(TypeError, match="needs the environment"):
        oracle(obs)


def test_paper_1d_tracks_better_than_a_fixed_setting() -> None:
    def mean_err(name: str) -> float:
        env = gym.make(hopper_env.ENV_ID, scenario="vertical")
        policy = baselines.make(name)
        obs, _ = env.reset(seed=0)
        errs = []
        while True:
            obs, _, term, trunc, info = env.step(policy(obs))
            errs.append(abs(info["error"]))
            if term or trunc:
                return float(np.mean(errs))

    assert mean_err("paper_1d") < 0.5 * mean_err("fixed")


def test_deprecated_aliases_give_their_new_name_bit_for_bit_and_are_not_listed() -> None:
    # docs/baselines.md, Renamed readings: the names before plant version 4.
    assert baselines.DEPRECATED_ALIASES["paper_2d"] == "paper_2d_theta_behind"
    assert baselines.DEPRECATED_ALIASES["paper_2d_kinematic"] == "paper_2d_theta_ahead"
    assert len(baselines.DEPRECATED_ALIASES) == 8
    env = gym.make(hopper_env.ENV_ID, scenario="lateral_050")
    obs, _ = env.reset(seed=0)
    observations = []
    for _ in range(40):  # into the ramp, where the 2-D readings differ from each other
        observations.append(obs)
        obs, *_ = env.step(0.27)
    for old, new in baselines.DEPRECATED_ALIASES.items():
        assert old not in baselines.NAMES and new in baselines.NAMES
        with pytest.warns(DeprecationWarning, match=f"'{old}' is now '{new}'"):
            alias = baselines.make(old)
        assert isinstance(alias, baselines.BaselinePolicy) and alias.name == new
        current = baselines.make(new)
        assert [alias(o) for o in observations] == [current(o) for o in observations], old
    assert baselines.canonical("paper_1d") == "paper_1d"
