"""The native vector environment on the 3-D plant (docs/environment3d.md, Vector
environment): the single environments' bits through next-step autoresets, thread
counts, pickling, spaces and infos, rendering, and bad input."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from hopper_env import VectorPneumaticHopper3DEnv

ID = hopper_env.ENV_ID_3D_V1
N = 4


def _make_vec(scenario: str, **kwargs: object) -> VectorPneumaticHopper3DEnv:
    envs = gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point", scenario=scenario, **kwargs)
    assert isinstance(envs, VectorPneumaticHopper3DEnv)
    return envs


def _actions(k: int) -> np.ndarray:
    # float32 values, so that the single environments get the same float64 actions.
    return np.array([[0.26 + 0.004 * ((i + k) % 5)] for i in range(N)], dtype=np.float32)


def _run(envs: gym.vector.VectorEnv, steps: int, start: int = 0) -> list[tuple]:
    out = []
    for k in range(start, start + steps):
        obs, rew, term, trunc, info = envs.step(_actions(k))
        out.append((obs.copy(), rew.copy(), term.copy(), trunc.copy(), {key: v.copy() for key, v in info.items()}))
    return out


def _same(a: list[tuple], b: list[tuple]) -> bool:
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x[:4], y[:4], strict=True):
            if u.tobytes() != v.tobytes():
                return False
        if x[4].keys() != y[4].keys() or any(x[4][k].tobytes() != y[4][k].tobytes() for k in x[4]):
            return False
    return True


@pytest.mark.parametrize("scenario", ["vertical_short", "push_recovery_3d"])
def test_the_same_bits_as_single_environments_through_next_step_autoresets(scenario: str) -> None:
    envs = _make_vec(scenario, num_threads=2)
    singles = [gym.make(ID, scenario=scenario).unwrapped for _ in range(N)]
    obs, info = envs.reset(seed=10)
    assert info == {}
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        assert o.tobytes() == obs[i].tobytes()
    ended = [False] * N
    resets = 0
    for k in range(45 if scenario == "vertical_short" else 25):
        a = _actions(k)
        obs, rew, term, trunc, info = envs.step(a)
        for i, env in enumerate(singles):
            if ended[i]:
                # Next-step autoreset: the reset observation, reward 0, no flags, masked info.
                o, _ = env.reset()
                assert o.tobytes() == obs[i].tobytes()
                assert rew[i] == 0.0 and not term[i] and not trunc[i]
                assert not info["_lateral_speed"][i] and not info["_apex_height"][i]
                ended[i] = False
                resets += 1
                continue
            o, r, te, tr, inf = env.step(a[i])
            assert o.tobytes() == obs[i].tobytes(), (i, k)
            assert np.float64(r).tobytes() == rew[i].tobytes()
            assert (te, tr) == (term[i], trunc[i])
            for key in ("lateral_speed", "push", "apex_height", "setting"):
                assert np.float64(inf[key]).tobytes() == info[key][i].tobytes(), key
            assert info["_lateral_speed"][i] and info["_push"][i]
            assert info["failure"][i] == (inf["failure"] or "")
            ended[i] = te or tr
    if scenario == "vertical_short":
        assert resets == 2 * N, "every sub-environment ended its 20-hop episode twice"


def test_one_and_two_threads_give_the_same_bits() -> None:
    runs = []
    for threads in (1, 2):
        envs = _make_vec("push_recovery_3d", num_threads=threads)
        assert envs.core.num_threads == threads
        envs.reset(seed=3)
        runs.append(_run(envs, 30))
    assert _same(runs[0], runs[1])
    assert any(step[4]["push"].any() for step in runs[0]), "the scenario pushes"


def test_pickling_mid_episode_continues_the_same_bits() -> None:
    envs = _make_vec("vertical_short", num_threads=2)
    envs.reset(seed=1)
    _run(envs, 17)
    copy = pickle.loads(pickle.dumps(envs))
    assert copy.core.to_json() == envs.core.to_json()
    a, b = _run(envs, 6, start=17), _run(copy, 6, start=17)
    assert _same(a, b)
    assert any((~step[4]["_lateral_speed"]).any() for step in a), "an autoreset happened after the copy"
    # A snapshot of one sub-environment restores into another.
    envs.set_state(0, envs.get_state(1))
    assert envs.core.observation(0).tobytes() == envs.core.observation(1).tobytes()


def test_spaces_metadata_and_the_3d_info_keys() -> None:
    envs = _make_vec("push_recovery_3d")
    assert envs.single_observation_space.shape == (hopper_env.OBS3D_DIM,) == (23,)
    assert envs.observation_space.shape == (N, 23) and envs.action_space.shape == (N, 1)
    assert envs.metadata["autoreset_mode"] in ("next_step", gym.vector.AutoresetMode.NEXT_STEP)
    assert envs.env_version == 1 and envs.action_mode == "metres"
    obs, _ = envs.reset(seed=0)
    assert obs.dtype == np.float32 and envs.observation_space.contains(obs)
    obs, rew, term, trunc, info = envs.step(_actions(0))
    assert envs.observation_space.contains(obs)
    assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
    for key in ("lateral_speed", "push"):
        assert info[key].shape == (N,) and info[key].dtype == np.float64
        assert info[f"_{key}"].dtype == np.bool_ and info[f"_{key}"].all()
    assert set(hopper_env.INFO_KEYS) - {"failure_detail"} <= set(info)
    spec = gym.spec(ID)
    assert spec.vector_entry_point == "hopper_env.vector3d:VectorPneumaticHopper3DEnv"


def test_rendering_gives_one_frame_per_sub_environment() -> None:
    envs = VectorPneumaticHopper3DEnv(2, scenario="turn_3d", render_mode="rgb_array", render_size=(120, 160))
    envs.reset(seed=0)
    envs.step(np.full((2, 1), 0.27, dtype=np.float32))
    frames = envs.render()
    assert frames is not None and len(frames) == 2
    assert all(f.shape == (120, 160, 3) and f.dtype == np.uint8 for f in frames)


def test_bad_input_is_one_value_error_naming_the_field() -> None:
    envs = _make_vec("push_recovery_3d")
    with pytest.raises(ValueError, match="reset"):
        envs.step(_actions(0))
    envs.reset(seed=0)
    before = envs.core.to_json()
    with pytest.raises(ValueError, match=r"actions must have shape \(4, 1\)"):
        envs.step(np.zeros(3))
    a = _actions(0)
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        envs.step(a)
    with pytest.raises(IndexError):
        envs.get_state(N)
    with pytest.raises(ValueError, match="env_version"):
        VectorPneumaticHopper3DEnv(2, env_version=0)
    with pytest.raises(ValueError, match="num_envs"):
        VectorPneumaticHopper3DEnv(0)
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})
    assert envs.core.to_json() == before


def test_residual_mode_matches_the_single_environment_and_survives_pickling() -> None:
    kwargs = {"scenario": "heading_30_3d", "action_mode": "residual", "residual_base": "exact_td_1d"}
    envs = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    single = gym.make(ID, **kwargs).unwrapped
    obs, _ = envs.reset(seed=[5, 6])
    o, _ = single.reset(seed=5)
    assert o.tobytes() == obs[0].tobytes()
    assert envs.residual_base == "exact_td_1d" and envs.base_action(0) == single.base_action
    copy = pickle.loads(pickle.dumps(envs))
    a = np.array([[0.1], [-0.2]], dtype=np.float32)
    for _ in range(5):
        obs, rew, *_ = envs.step(a)
        o, r, *_ = single.step(a[0])
        assert o.tobytes() == obs[0].tobytes() and np.float64(r) == rew[0]
        assert copy.step(a)[0].tobytes() == obs.tobytes()
