"""Every bad input raises ValueError or TypeError naming the problem, and the
environment stays usable afterwards."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from conftest import ENV_ID, SHORT, make


def _twin_check(env: gym.Env, twin: gym.Env) -> None:
    """env (which saw errors) and twin (which did not) still step identically."""
    a = np.array([0.25], dtype=np.float32)
    r1, r2 = env.step(a), twin.step(a)
    assert r1[0].tobytes() == r2[0].tobytes() and r1[1:4] == r2[1:4]


@pytest.mark.parametrize(
    "action, exc, match",
    [
        (np.array([np.nan], dtype=np.float32), ValueError, "action must be finite, got NaN"),
        (np.array([np.inf]), ValueError, "action must be finite, got inf"),
        (-np.inf, ValueError, "action must be finite"),
        (float("nan"), ValueError, "must be finite"),
        (np.zeros(2, dtype=np.float32), ValueError, r"shape \(1,\), got shape \(2,\)"),
        (np.zeros((1, 1), dtype=np.float32), ValueError, r"got shape \(1, 1\)"),
        (np.zeros(0), ValueError, r"got shape \(0,\)"),
        ([0.2, 0.3], ValueError, "shape"),
        ("0.25", TypeError, "action must be a float"),
        (None, TypeError, "got NoneType"),
        (True, TypeError, "got bool"),
        (np.array(["a"]), TypeError, "must be numeric"),
        (np.array([True]), TypeError, "must be numeric"),
        ({"a": 1}, TypeError, "got dict"),
    ],
)
def test_bad_actions(action, exc, match) -> None:
    env, twin = make(), make()
    env.reset(seed=2)
    twin.reset(seed=2)
    with pytest.raises(exc, match=match):
        env.step(action)
    _twin_check(env, twin)


def test_step_before_reset() -> None:
    for env in (make(), hopper_env.PneumaticHopperEnv(scenario=SHORT)):
        with pytest.raises(ValueError, match=r"step\(\) called before reset\(\)"):
            env.step(np.array([0.25], dtype=np.float32))
        env.reset(seed=0)
        env.step(np.array([0.25], dtype=np.float32))


def test_step_after_episode_end() -> None:
    env = make()
    env.reset(seed=0)
    for _ in range(20):
        *_, trunc, _ = env.step(np.array([0.27], dtype=np.float32))
    assert trunc
    with pytest.raises(ValueError, match="episode has ended .*call reset"):
        env.step(np.array([0.25], dtype=np.float32))
    env.reset()
    env.step(np.array([0.25], dtype=np.float32))


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"scenario": "no_such_scenario"}, ValueError, "unknown scenario 'no_such_scenario'; known: vertical"),
        ({"scenario": "missing/file.json"}, ValueError, "cannot read scenario file missing/file.json"),
        ({"scenario": 5}, TypeError, "scenario must be a built-in name"),
        ({"scenario": {"name": "x"}}, ValueError, "missing field `profile`"),
        ({"scenario": {"name": "x", "profile": [], "extra": 1}}, ValueError, "unknown field `extra`"),
        ({"scenario": {"name": "x", "profile": [{"hops": 0, "y_d": 0.5}]}}, ValueError, r"profile\[0\].hops"),
        ({"overrides": {"plant": {"wings": 2}}}, ValueError, "overrides.plant.wings: unknown parameter"),
        ({"overrides": {"plant": {"m_s": -1.0}}}, ValueError, r"plant.m_s = -1 is out of range"),
        ({"overrides": {"plant": {"m_s": "heavy"}}}, ValueError, "overrides.plant: invalid type"),
        ({"overrides": {"plant": {"m_s": float("nan")}}}, ValueError, "finite"),
        ({"overrides": {"integrator": {"rtol": 1.0}}}, ValueError, "integrator.rtol"),
        ({"overrides": {"control": {"placement": "magic"}}}, ValueError, "overrides.control"),
        ({"overrides": {"physics": {"g": 1.0}}}, ValueError, "overrides.physics: unknown section"),
        ({"overrides": {"plant": 3}}, TypeError, "overrides.plant must be a dict"),
        ({"overrides": [("plant", {})]}, TypeError, "overrides must be a dict"),
        ({"action_mode": "inches"}, ValueError, "action_mode must be 'metres', 'normalized' or 'residual'"),
        ({"action_mode": 1}, TypeError, "action_mode must be a str"),
        ({"render_mode": "human"}, ValueError, "render_mode must be None or one of"),
        ({"render_size": (0, 10)}, ValueError, "render_size"),
    ],
)
def test_bad_construction(kwargs, exc, match) -> None:
    kwargs = {"scenario": SHORT, **kwargs}
    with pytest.raises(exc, match=match):
        hopper_env.PneumaticHopperEnv(**kwargs)
    with pytest.raises(exc, match=match):
        hopper_env.VectorPneumaticHopperEnv(2, **kwargs)
    if "render_mode" not in kwargs:  # gym.make wraps other render modes itself
        with pytest.raises(exc, match=match):
            make(**kwargs)
        with pytest.raises(exc, match=match):
            gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)


def test_core_errors_are_value_errors() -> None:
    assert issubclass(hopper_env.HopperEnvError, ValueError)
    with pytest.raises(hopper_env.HopperEnvError, match="invalid scenario JSON"):
        hopper_env._core.Env("not json")
    with pytest.raises(TypeError):
        hopper_env._core.Env(5)  # type: ignore[arg-type]
    core = hopper_env._core.Env(hopper_env.scenario_json(SHORT))
    with pytest.raises(TypeError, match="seed must be an int"):
        core.reset("1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\)"):
        core.reset(-1)
    with pytest.raises(TypeError):
        core.step("x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"num_envs = 0 is out of range; allowed \[1, 1000000\]"):
        hopper_env._core.VecEnv(hopper_env.scenario_json(SHORT), 0)


def test_bad_states() -> None:
    env, twin = make(), make()
    env.reset(seed=1)
    twin.reset(seed=1)
    good = env.unwrapped.get_state()
    with pytest.raises(ValueError, match="invalid state snapshot"):
        env.unwrapped.set_state("{}")
    with pytest.raises(TypeError, match="state must be the str"):
        env.unwrapped.set_state(5)  # type: ignore[arg-type]
    other = make(scenario="vertical")
    other.reset(seed=0)
    with pytest.raises(ValueError, match="snapshot of scenario hash .* scenario 'vertical_short'"):
        env.unwrapped.set_state(other.unwrapped.get_state())
    # A hand-edited snapshot whose hop counter is past the targets would index out of
    # bounds in the core; it is rejected instead of panicking.
    state = json.loads(good)
    state["hop"] = 1000
    with pytest.raises(ValueError, match=r"hop = 1000 is out of range for status Running; allowed \[0, 19\]"):
        env.unwrapped.set_state(json.dumps(state))
    state = json.loads(good)
    state["sim"]["s"][1] = None
    with pytest.raises(ValueError, match="invalid state snapshot"):
        env.unwrapped.set_state(json.dumps(state))
    with pytest.raises(ValueError, match="invalid state snapshot"):
        hopper_env._core.Env.from_json("[1, 2]")
    _twin_check(env, twin)


def test_vector_bad_inputs() -> None:
    n = 3
    venv = hopper_env.VectorPneumaticHopperEnv(n, scenario=SHORT)
    twin = hopper_env.VectorPneumaticHopperEnv(n, scenario=SHORT)
    with pytest.raises(ValueError, match=r"step\(\) called before reset\(\)"):
        venv.step(np.full(n, 0.25))
    venv.reset(seed=0)
    twin.reset(seed=0)
    bad = np.full(n, 0.25)
    bad[1] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\]: action must be finite, got NaN"):
        venv.step(bad)
    bad[1] = -np.inf
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        venv.step(bad)
    with pytest.raises(ValueError, match=r"actions must have shape \(3, 1\) or \(3,\), got shape \(2,\)"):
        venv.step(np.full(2, 0.25))
    with pytest.raises(ValueError, match="got shape"):
        venv.step(np.full((n, 2), 0.25))
    with pytest.raises(TypeError, match="actions must be numeric"):
        venv.step(np.array(["a"] * n))
    with pytest.raises(ValueError, match="length must match num_envs=3"):
        venv.reset(seed=[1, 2])
    with pytest.raises(TypeError, match="seed must be None, an int, a list of ints or an integer array"):
        venv.reset(seed="1")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="reset_mask"):
        venv.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(TypeError, match="num_envs must be an int"):
        hopper_env.VectorPneumaticHopperEnv(2.5, scenario=SHORT)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="num_threads"):
        hopper_env.VectorPneumaticHopperEnv(2, scenario=SHORT, num_threads=0)
    # Nothing was stepped by the failed calls.
    a = np.full(n, 0.25)
    r1, r2 = venv.step(a), twin.step(a)
    for x, y in zip(r1[:4], r2[:4]):
        assert x.tobytes() == y.tobytes()
