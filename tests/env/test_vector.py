"""Vector environments: SyncVectorEnv, AsyncVectorEnv (spawn) and the native one."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from conftest import ENV_ID, SHORT, make, policy_actions


def _make_short() -> gym.Env:
    return gym.make("hopper_env:hopper_env/PneumaticHopper-v0", scenario=SHORT)


def test_sync_vector_env_runs() -> None:
    envs = gym.vector.SyncVectorEnv([_make_short for _ in range(3)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, hopper_env.OBS_DIM) and obs.dtype == np.float32
    for _ in range(25):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert obs in envs.observation_space
    envs.close()


def test_async_vector_env_with_spawn_matches_native() -> None:
    pickled_env = make()  # sent to the worker by pickling (__getstate__)
    fns = [_make_short, _make_short, lambda: pickled_env]
    envs = gym.vector.AsyncVectorEnv(fns, context="spawn")
    native = hopper_env.VectorPneumaticHopperEnv(3, scenario=SHORT)
    try:
        o1, _ = envs.reset(seed=4)
        o2, _ = native.reset(seed=4)
        assert o1.tobytes() == o2.tobytes()
        actions = policy_actions(8, 30 * 3).reshape(30, 3, 1)
        for a in actions:
            r1 = envs.step(a)
            r2 = native.step(a)
            for k in range(4):
                assert r1[k].tobytes() == r2[k].tobytes()
    finally:
        envs.close()
        native.close()


def test_make_vec_reaches_the_native_vector_env() -> None:
    envs = gym.make_vec(
        ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", scenario=SHORT, action_mode="normalized"
    )
    assert isinstance(envs.unwrapped, hopper_env.VectorPneumaticHopperEnv)
    assert envs.single_action_space.low[0] == -1.0
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, _ = envs.reset(seed=1)
    assert obs in envs.observation_space
    obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert obs in envs.observation_space
    envs.close()
    # Without vectorization_mode, the vector entry point is the default.
    default = gym.make_vec(ENV_ID, num_envs=2, scenario=SHORT)
    assert isinstance(default.unwrapped, hopper_env.VectorPneumaticHopperEnv)


def test_native_returns_numpy_only_and_autoresets_next_step() -> None:
    n = 4
    venv = hopper_env.VectorPneumaticHopperEnv(n, scenario=SHORT)
    venv.reset(seed=0)
    a = np.full((n, 1), 0.27, dtype=np.float32)
    for _ in range(20):
        obs, rew, term, trunc, info = venv.step(a)
    assert trunc.all() and not term.any()  # the 20-hop limit
    for key, value in info.items():
        assert isinstance(value, np.ndarray) and value.shape == (n,), key
        assert value.dtype != object, key
    assert info["failure"].dtype.kind == "U"
    assert info["hop"].dtype == np.int64 and info["action_clipped"].dtype == np.bool_
    assert venv.core.pending_reset().all()
    # Next step: every sub-environment is reset; its action is ignored.
    obs, rew, term, trunc, info = venv.step(np.full((n,), np.float32(0.2)))
    assert not term.any() and not trunc.any() and (rew == 0.0).all()
    assert not info["_hop"].any() and (info["hop"] == 0).all()
    first_obs = hopper_env.VectorPneumaticHopperEnv(n, scenario=SHORT).reset(seed=0)[0]
    assert np.array_equal(obs[:, 0], first_obs[:, 0])  # the drop height
    obs, rew, term, trunc, info = venv.step(a)
    assert info["_hop"].all() and (info["hop"] == 0).all()


def test_native_partial_reset_with_mask() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(3, scenario=SHORT)
    obs0, _ = venv.reset(seed=0)
    obs1, *_ = venv.step(np.full(3, 0.25))
    obs2, _ = venv.reset(options={"reset_mask": np.array([True, False, False])})
    assert np.array_equal(obs2[0], obs0[0]) and np.array_equal(obs2[1:], obs1[1:])
    assert venv.core.hop_index(0) == 0 and venv.core.hop_index(1) == 1


def test_native_vector_env_state_access() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(2, scenario=SHORT)
    venv.reset(seed=[5, 6])
    venv.step(np.full(2, 0.25))
    snap = venv.get_state(1)
    r1 = venv.step(np.full(2, 0.26))
    venv.set_state(1, snap)
    r2 = venv.step(np.full(2, 0.26))
    assert r1[1][1] == r2[1][1]
    single = make()
    single.reset()
    single.unwrapped.set_state(snap)
    assert single.step(np.array([0.26]))[1] == r1[1][1]
    with pytest.raises(IndexError, match="out of range"):
        venv.get_state(2)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_native_thread_counts_agree(threads: int) -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(5, scenario=SHORT, num_threads=threads)
    assert venv.core.num_threads == threads
    venv.reset(seed=3)
    actions = policy_actions(2, 5 * 8).reshape(8, 5)
    out = b"".join(venv.step(a)[0].tobytes() for a in actions)
    ref = hopper_env.VectorPneumaticHopperEnv(5, scenario=SHORT, num_threads=1)
    ref.reset(seed=3)
    assert out == b"".join(ref.step(a)[0].tobytes() for a in actions)


def test_native_default_threads_follow_the_cores_the_process_may_use() -> None:
    # One core allowed (as taskset or a container's cpuset would): the default is one
    # thread, whatever the machine has. In a child, so this process keeps its cores.
    one = min(os.sched_getaffinity(0))
    code = (
        "import os, hopper_env\n"
        f"os.sched_setaffinity(0, {{{one}}})\n"
        f"print(hopper_env.VectorPneumaticHopperEnv(4, scenario={SHORT!r}).core.num_threads)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "1"


def test_native_set_state_of_an_ended_episode_autoresets_next() -> None:
    single = make()
    single.reset(seed=0)
    for _ in range(20):
        *_, trunc, _ = single.step(np.array([0.27], dtype=np.float32))
    assert trunc
    venv = hopper_env.VectorPneumaticHopperEnv(2, scenario=SHORT)
    venv.reset(seed=0)
    venv.set_state(0, single.unwrapped.get_state())
    assert venv.core.pending_reset().tolist() == [True, False]
    obs, rew, term, trunc, info = venv.step(np.full(2, 0.27))
    assert info["_hop"].tolist() == [False, True] and rew[0] == 0.0
