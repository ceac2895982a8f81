"""The Gymnasium API: registration, spaces, returned types, check_env, and the type
rules of stable-baselines3's env checker (asserted directly; SB3 is not a
dependency)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hopper_env
from conftest import ENV_ID, SHORT, make

# check_env warnings that are expected, each with its reason. Nothing else may warn.
CHECK_ENV_ALLOWED = [
    # The default action space is the leg setting in metres, [0.15, 0.285], on purpose
    # (the paper's controllers output metres); action_mode="normalized" gives [-1, 1]
    # and is checked below without this entry.
    "we recommend using a symmetric and normalized space",
]


def _check_env_warnings(env: gym.Env) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    return [str(w.message) for w in caught]


@pytest.mark.parametrize("action_mode", ["metres", "normalized"])
def test_check_env_passes_without_unexpected_warnings(action_mode: str) -> None:
    env = make(action_mode=action_mode)
    messages = _check_env_warnings(env.unwrapped)
    unexpected = [m for m in messages if not any(a in m for a in CHECK_ENV_ALLOWED)]
    assert unexpected == []
    if action_mode == "normalized":
        assert messages == []
    env.close()


def test_check_env_with_rgb_array_render_mode() -> None:
    env = make(render_mode="rgb_array", action_mode="normalized")
    assert _check_env_warnings(env.unwrapped) == []


def test_both_registration_ids_make_the_environment() -> None:
    for env_id in (ENV_ID, "hopper_env:hopper_env/PneumaticHopper-v0"):
        env = gym.make(env_id, scenario=SHORT)
        assert isinstance(env.unwrapped, hopper_env.PneumaticHopperEnv)
        env.close()
    assert ENV_ID in gym.registry
    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps is None  # the environment truncates itself
    assert spec.vector_entry_point is not None


def test_no_time_limit_wrapper_and_self_truncation() -> None:
    env = make()
    wrapper: gym.Env = env
    while isinstance(wrapper, gym.Wrapper):
        assert not isinstance(wrapper, gym.wrappers.TimeLimit)
        wrapper = wrapper.env
    env.reset(seed=0)
    n = 0
    while True:
        _, _, term, trunc, _ = env.step(np.array([0.27], dtype=np.float32))
        n += 1
        if term or trunc:
            break
    assert trunc and not term
    assert n == env.unwrapped.max_hops == 20


def test_spaces() -> None:
    env = make()
    a, o = env.action_space, env.observation_space
    assert isinstance(a, gym.spaces.Box) and a.shape == (1,) and a.dtype == np.float32
    assert a.low[0] == np.float32(0.15) and a.high[0] == np.float32(0.285)
    assert isinstance(o, gym.spaces.Box) and o.shape == (hopper_env.OBS_DIM,)
    assert o.dtype == np.float32
    assert len(hopper_env.OBS_NAMES) == hopper_env.OBS_DIM
    norm = make(action_mode="normalized").action_space
    assert norm.low[0] == -1.0 and norm.high[0] == 1.0


def test_stable_baselines3_checker_type_rules() -> None:
    """The rules of stable_baselines3.common.env_checker, asserted directly."""
    env = make()
    for space in (env.observation_space, env.action_space):
        assert isinstance(space, gym.spaces.Box)
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
        assert np.all(space.low < space.high)
        assert space.dtype == np.float32
    obs, info = env.reset(seed=3)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
    assert obs.shape == env.observation_space.shape and obs in env.observation_space
    assert isinstance(info, dict)
    for _ in range(5):
        result = env.step(env.action_space.sample())
        assert isinstance(result, tuple) and len(result) == 5
        obs, reward, terminated, truncated, info = result
        assert type(reward) is float
        assert type(terminated) is bool and type(truncated) is bool
        assert isinstance(info, dict)
        assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
        assert obs in env.observation_space
        if terminated or truncated:
            env.reset()


def test_info_content_types() -> None:
    env = make()
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.24], dtype=np.float32))
    assert set(info) == set(hopper_env.INFO_KEYS)
    for key, value in info.items():
        if key in hopper_env.INFO_BOOL_KEYS:
            assert type(value) is bool, key
        elif key in hopper_env.INFO_INT_KEYS:
            assert type(value) is int, key
        elif key in ("failure", "failure_detail"):
            assert value is None
        else:
            assert type(value) is float, key
    assert info["hop"] == 0 and info["action_clipped"] is False
    assert reward == -abs(info["apex_height"] - info["target_height"])
    assert info["reward_tracking"] == reward


def test_info_dicts_are_fresh_and_ordered() -> None:
    # The binding copies a template dict for each step: a caller's change to one info
    # must not reach the next, and the keys keep the order of INFO_KEYS.
    env = make()
    env.reset(seed=0)
    action = np.array([0.24], dtype=np.float32)
    first = env.step(action)[4]
    hop = first["hop"]
    first["hop"] = "changed"
    first["extra"] = 1
    second = env.step(action)[4]
    assert second is not first
    assert tuple(second) == tuple(hopper_env.INFO_KEYS)
    assert second["hop"] == hop + 1
    assert "extra" not in second


def test_out_of_range_action_is_clipped_and_reported() -> None:
    env = make()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    assert info["action_clipped"] is True
    assert info["action_applied"] == pytest.approx(0.285)
    env = make(action_mode="normalized")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-3.0], dtype=np.float32))
    assert info["action_clipped"] is True
    assert info["action_applied"] == pytest.approx(0.15)


def test_normalized_mode_maps_onto_metres() -> None:
    metres, norm = make(), make(action_mode="normalized")
    metres.reset(seed=1)
    norm.reset(seed=1)
    a = 0.5  # maps to 0.15 + 0.75 * 0.135
    r_n = norm.step(np.array([a], dtype=np.float32))
    r_m = metres.step(np.array([0.15 + 0.75 * 0.135]))
    assert r_n[4]["action_applied"] == pytest.approx(r_m[4]["action_applied"], abs=1e-12)
    assert r_n[1] == pytest.approx(r_m[1], abs=1e-9)


def test_actions_of_accepted_forms() -> None:
    env = make()
    env.reset(seed=0)
    for a in (
        0.25,
        0.25,
        np.float32(0.25),
        np.float64(0.25),
        [0.25],
        (0.25,),
        np.array(0.25),
        np.array([0.25]),
        np.array([0.25], dtype=np.float32),
    ):
        env.step(a)


def test_scenario_forms(tmp_path) -> None:
    sc = hopper_env.load_scenario(SHORT)
    path = tmp_path / "mine.json"
    import json

    path.write_text(json.dumps(sc))
    results = []
    for scenario in (SHORT, sc, str(path), path):
        env = make(scenario=scenario)
        env.reset(seed=5)
        results.append(env.step(np.array([0.25], dtype=np.float32))[1])
    assert len(set(results)) == 1
    assert set(hopper_env.builtin_scenarios()) >= {"vertical", "lateral_050", SHORT}


def test_integrator_method_dop853_through_overrides_agrees_with_dopri5() -> None:
    apexes = {}
    for method in ("dopri5", "dop853"):
        env = gym.make(
            hopper_env.ENV_ID_V1,
            scenario="lateral_050",
            overrides={"integrator": {"method": method, "rtol": 1e-10, "atol": 1e-11, "atol_fast": 1e-11}},
        )
        assert env.unwrapped.config["integrator"]["method"] == method
        env.reset(seed=0)
        apexes[method] = [env.step(np.array([0.27], dtype=np.float32))[4]["apex_height"] for _ in range(5)]
    assert apexes["dopri5"] != apexes["dop853"]
    assert np.max(np.abs(np.subtract(apexes["dopri5"], apexes["dop853"]))) < 1e-8


def test_an_unknown_integrator_method_names_the_field_and_the_methods() -> None:
    with pytest.raises(ValueError, match=r"integrator\.method = 'rk4'.*dopri5, dop853"):
        gym.make(hopper_env.ENV_ID_V1, scenario="lateral_050", overrides={"integrator": {"method": "rk4"}})


def test_overrides_are_merged() -> None:
    base = make()
    heavy = make(overrides={"plant": {"m_s": 9.0}, "integrator": {"rtol": 1e-8}})
    assert heavy.unwrapped.config["plant"]["m_s"] == 9.0
    assert heavy.unwrapped.config["integrator"]["rtol"] == 1e-8
    assert base.unwrapped.config["plant"]["m_s"] == 8.375
    base.reset(seed=0)
    heavy.reset(seed=0)
    a = np.array([0.25], dtype=np.float32)
    assert base.step(a)[1] != heavy.step(a)[1]


def test_get_state_set_state_rolls_forward_identically() -> None:
    env = make()
    env.reset(seed=11)
    a = np.array([0.25], dtype=np.float32)
    for _ in range(3):
        env.step(a)
    snap = env.unwrapped.get_state()
    first = [env.step(np.array([x], dtype=np.float32)) for x in (0.24, 0.26, 0.25)]
    env.unwrapped.set_state(snap)
    second = [env.step(np.array([x], dtype=np.float32)) for x in (0.24, 0.26, 0.25)]
    for r1, r2 in zip(first, second):
        assert r1[0].tobytes() == r2[0].tobytes()
        assert r1[1:4] == r2[1:4]
    # Restoring into a fresh environment of the same scenario works as well.
    other = make()
    other.reset()
    other.unwrapped.set_state(snap)
    third = [other.step(np.array([x], dtype=np.float32)) for x in (0.24, 0.26, 0.25)]
    assert [r[1] for r in third] == [r[1] for r in first]


def test_float64_and_true_observations() -> None:
    env = make()
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped.observation64()
    assert raw.dtype == np.float64 and np.array_equal(raw.astype(np.float32), obs)
    assert np.array_equal(env.unwrapped.true_observation(), raw)  # no noise here
    targets = env.unwrapped.targets
    assert targets.shape == (20, 2) and targets[0, 0] == 0.5 and targets[-1, 0] == 0.55


def test_core_env_clone_is_independent() -> None:
    core = make().unwrapped.core
    core.reset(7)
    twin = core.clone()
    r1 = core.step(0.25)
    r2 = twin.step(0.25)
    assert r1[1] == r2[1]
    assert core.hop_index == twin.hop_index == 1
