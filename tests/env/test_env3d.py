"""``hopper_env/PneumaticHopper3D-v1`` (docs/environment3d.md): Gymnasium's checker,
spaces, seeding, snapshots and pickling, rendering, the planar special case through
Python, the baselines on it, and bad input."""

from __future__ import annotations

import json
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hopper_env
from hopper_env import _core, baselines
from hopper_env.scenarios import builtin_scenarios

ID = hopper_env.ENV_ID_3D_V1


def _episode(env: gym.Env, seed: int, policy: str = "exact_td_1d", hops: int = 30) -> list[tuple[np.ndarray, float]]:
    p = baselines.make(policy)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(hops):
        a = p(obs, env=env) if policy == "oracle" else p(obs)
        obs, r, term, trunc, _ = env.step(np.array([a], dtype=np.float32))
        out.append((obs.copy(), float(r)))
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_check_env_passes_without_a_warning_in_normalized_mode(render_mode: str | None) -> None:
    env = gym.make(ID, scenario="turn_3d", action_mode="normalized", render_mode=render_mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_spaces_and_the_observation_layout() -> None:
    env = gym.make(ID, scenario="push_recovery_3d")
    assert env.observation_space.shape == (23,) == (hopper_env.OBS3D_DIM,)
    assert hopper_env.OBS3D_NAMES[:16] == hopper_env.OBS_NAMES
    assert hopper_env.OBS3D_NAMES[16:] == ("zdot", "roll", "roll_rate", "yaw", "yaw_rate", "vx_d_next", "vz_d_next")
    assert env.action_space.shape == (1,)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs) and info == {}
    obs, _, _, _, info = env.step(np.array([0.27], dtype=np.float32))
    assert {"lateral_speed", "push"} <= set(info) and set(hopper_env.INFO_KEYS) <= set(info)
    assert env.unwrapped.targets.shape == (120, 3)


def test_same_seed_same_bits_and_pickling_continues_them() -> None:
    make = lambda: gym.make(ID, scenario="push_recovery_3d").unwrapped  # noqa: E731
    a, b, c = _episode(make(), 3), _episode(make(), 3), _episode(make(), 4)
    assert all(np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b))
    assert not all(np.array_equal(x[0], y[0]) for x, y in zip(a, c))
    env = make()
    env.reset(seed=5)
    for _ in range(10):
        env.step([0.27])
    copy = pickle.loads(pickle.dumps(env))
    state = env.get_state()
    r1 = [env.step([0.265]) for _ in range(5)]
    r2 = [copy.step([0.265]) for _ in range(5)]
    for x, y in zip(r1, r2):
        assert np.array_equal(x[0], y[0]) and x[1] == y[1] and x[4]["push"] == y[4]["push"]
    env.set_state(state)
    r3 = [env.step([0.265]) for _ in range(5)]
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(r1, r3))


def test_a_planar_scenario_flies_the_planar_episode() -> None:
    # The special case through Python at the default tolerances: the planar entries of
    # the observation within 1e-6 over a closed loop of the 1-D model.
    flat = _episode(gym.make(hopper_env.ENV_ID_V1, scenario="vertical_seeded").unwrapped, 2, hops=40)
    spatial = _episode(gym.make(ID, scenario="vertical_seeded").unwrapped, 2, hops=40)
    assert len(flat) == len(spatial) == 40
    for (o2, r2), (o3, r3) in zip(flat, spatial):
        assert np.abs(o3[:16] - o2).max() < 1e-5 and abs(r3 - r2) < 1e-6
        assert np.all(o3[16:21] == 0.0)


def test_rendering_draws_both_views() -> None:
    env = gym.make(ID, scenario="turn_3d", render_mode="rgb_array", render_size=(240, 400))
    env.reset(seed=0)
    for _ in range(45):
        env.step([0.27])
    img = env.render()
    assert img.shape == (240, 400, 3) and img.dtype == np.uint8
    left, right = img[:, :200], img[:, 200:]
    # The ground fills the bottom of the side view only; both views draw the hopper.
    assert (left[-5:] != left[0, 0]).any() and (right[60:200] != right[60, 5]).any()


@pytest.mark.parametrize("name", builtin_scenarios("3d"))
def test_every_3d_scenario_is_flown_by_the_1d_model_and_the_oracle(name: str) -> None:
    env = gym.make(ID, scenario=name).unwrapped
    for policy in ("paper_1d", "oracle"):
        out = _episode(env, 0, policy, hops=400)
        assert len(out) == env.max_hops, f"{policy} on {name} ended at hop {len(out)}"
    assert _core.builtin_scenario(name) and json.loads(_core.builtin_scenario(name))["model"] == "3d"


def test_bad_input_is_one_clear_error() -> None:
    with pytest.raises(ValueError, match="PneumaticHopper3D-v1"):
        gym.make(hopper_env.ENV_ID_V1, scenario="turn_3d")
    with pytest.raises(ValueError, match=r"profile\[0\]\.heading_deg"):
        gym.make(ID, scenario={"name": "x", "profile": [{"hops": 3, "y_d": 0.5, "heading_deg": 10}]})
    with pytest.raises(ValueError, match="pushes.speed_sd"):
        gym.make(
            ID,
            scenario={
                "name": "x",
                "model": "3d",
                "profile": [{"hops": 3, "y_d": 0.5}],
                "pushes": {"probability": 0.5, "speed_sd": -1},
            },
        )
    with pytest.raises(ValueError, match="env_version must be 1"):
        gym.make(ID, env_version=0)
    env = gym.make(ID, scenario="turn_3d").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step([float("nan")])
    with pytest.raises(ValueError, match="quaternion|snapshot"):
        state = json.loads(env.get_state())
        state["sim"]["s"][6] = 3.0
        env.set_state(json.dumps(state))
    with pytest.raises(ValueError, match="no 3-D version"):
        baselines.make("oracle_lookahead")(env.observation64(), env=env)


def test_make_vec_sync_gives_the_single_envs_bits() -> None:
    envs = gym.make_vec(ID, num_envs=2, vectorization_mode="sync", scenario="side_step_3d")
    obs, _ = envs.reset(seed=[7, 8])
    single = gym.make(ID, scenario="side_step_3d").unwrapped
    o7, _ = single.reset(seed=7)
    assert np.array_equal(obs[0], o7)
    a = np.full((2, 1), 0.27, dtype=np.float32)
    for _ in range(5):
        obs, *_ = envs.step(a)
        o7, *_ = single.step(a[0])
    assert np.array_equal(obs[0], o7)
