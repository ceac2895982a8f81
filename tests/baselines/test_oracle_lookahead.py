"""The lookahead oracle through Python (docs/baselines.md, oracle_lookahead)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from hopper_env import _core, baselines
from hopper_env.bench.cli import main
from hopper_env.bench.referee import run_episode


def test_it_is_registered_needs_the_env_and_takes_a_horizon() -> None:
    policy = baselines.make("oracle_lookahead")
    assert policy.needs_env and policy.horizon == baselines.LOOKAHEAD_HORIZON == 4
    assert baselines.make("oracle_lookahead", horizon=2).horizon == 2
    env = gym.make(hopper_env.ENV_ID, scenario="vertical_short")
    obs, _ = env.reset(seed=0)
    with pytest.raises(TypeError, match="needs the environment"):
        policy(obs)
    assert 0.15 <= policy(obs, env=env) <= 0.285


@pytest.mark.parametrize("horizon", [0, baselines.LOOKAHEAD_MAX_HORIZON + 1, 2.0, True])
def test_a_bad_horizon_is_one_line_naming_it(horizon: object) -> None:
    with pytest.raises(ValueError, match=r"^horizon = .* is out of range; allowed \[1, 10\] hops$"):
        baselines.make("oracle_lookahead", horizon=horizon)


def test_the_binding_checks_its_arguments_and_the_episode() -> None:
    env = gym.make(hopper_env.ENV_ID, scenario="vertical")
    core = env.unwrapped.core  # type: ignore[attr-defined]
    with pytest.raises(_core.HopperEnvError, match="never reset"):
        _core.oracle_lookahead_setting(core, 1e-7, 3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"horizon = 0 is out of range; allowed \[1, 10\]"):
        _core.oracle_lookahead_setting(core, 1e-7, 0)
    with pytest.raises(ValueError, match="tol must be a positive number"):
        _core.oracle_lookahead_setting(core, 0.0, 3)
    env.step(0.15)  # bottoms out from the 0.75 m drop
    with pytest.raises(_core.HopperEnvError, match=r"has ended \(bottom_out\)"):
        _core.oracle_lookahead_setting(core, 1e-7, 3)


def test_horizon_1_is_the_greedy_oracle() -> None:
    # One hop: the greedy root hits the target, and ties keep it.
    g = run_episode("vertical_short", "oracle", 0).rows
    env = gym.make(hopper_env.ENV_ID, scenario="vertical_short")
    env.reset(seed=0)
    one = baselines.make("oracle_lookahead", horizon=1)
    for row in g:
        a = one(None, env=env)
        assert a == row["action"]
        *_, term, trunc, _ = env.step(a)
        if term or trunc:
            break


def test_it_tracks_vertical_better_than_greedy() -> None:
    # Where greedy slips and the lookahead lasts (lateral_050_i_s_02): the Rust tests,
    # baselines/src/lookahead.rs (about a minute of search here).
    look = run_episode("vertical", "oracle_lookahead", 0).metrics
    greedy = run_episode("vertical", "oracle", 0).metrics
    assert look["falls"] == greedy["falls"] == 0
    assert look["tracking_score_cm"] < greedy["tracking_score_cm"]


def test_hopper_bench_runs_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    argv = ["run", "--scenario", "vertical_short", "--policy", "oracle_lookahead", "--workers", "1", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "oracle_lookahead seed 0: tracking score" in capsys.readouterr().out
    assert (out / "summary.json").exists()


def test_a_held_preview_sees_only_the_coming_target() -> None:
    held = baselines.make("oracle_lookahead", preview="held")
    assert held.preview == "held" and "preview='held'" in repr(held)
    with pytest.raises(ValueError, match=r"^preview = 'future'; allowed: 'targets', 'held'$"):
        baselines.make("oracle_lookahead", preview="future")
    # While the horizon (4 hops) stays at one target the two searches are one; the full
    # preview may act on a change before it comes, the held one cannot see it.
    full = baselines.make("oracle_lookahead")
    env = gym.make(hopper_env.ENV_ID, scenario="random_targets")
    env.reset(seed=0)
    targets = np.asarray(env.unwrapped.targets)  # type: ignore[attr-defined]
    differ = 0
    for k in range(40):
        a, b = full(None, env=env), held(None, env=env)
        if (targets[k : k + 4] == targets[k]).all():
            assert a == b, k
        else:
            differ += a != b
        env.step(a)
    assert differ > 0
