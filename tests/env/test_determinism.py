"""Bit-for-bit reproducibility: same seed, pickling, and the vector environment
against single environments with the same seeds."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import hopper_env
from conftest import ENV_ID, SHORT, make, policy_actions, run_episode, same_value


def _assert_same_transitions(a: list[tuple], b: list[tuple]) -> None:
    assert len(a) == len(b)
    for ta, tb in zip(a, b):
        assert len(ta) == len(tb)
        for xa, xb in zip(ta, tb):
            assert same_value(xa, xb), (xa, xb)


@pytest.mark.parametrize("scenario", [SHORT, "vertical_noisy", "random_targets"])
def test_same_seed_same_episode(scenario: str) -> None:
    actions = policy_actions(0, 200)
    first = run_episode(make(scenario=scenario), 42, actions)
    second = run_episode(make(scenario=scenario), 42, actions)
    _assert_same_transitions(first, second)
    other = run_episode(make(scenario=scenario), 43, actions)
    if scenario != SHORT:  # noise or random targets depend on the seed
        assert not all(np.array_equal(x[0], y[0]) for x, y in zip(first, other))


def test_unseeded_resets_continue_the_stream_reproducibly() -> None:
    """reset(seed) then reset() twice gives the same observations in two envs."""
    obs = []
    for _ in range(2):
        env = make(scenario="random_targets")
        env.reset(seed=9)
        o2, _ = env.reset()
        o3, _ = env.reset()
        obs.append((o2, o3, env.unwrapped.targets))
    for x, y in zip(*obs):
        assert np.array_equal(x, y)
    assert not np.array_equal(obs[0][0], obs[0][1])  # new targets at each reset


@pytest.mark.parametrize("copier", ["pickle", "deepcopy"])
def test_pickle_round_trip_continues_bit_for_bit(copier: str) -> None:
    actions = policy_actions(1, 20, 0.265, 0.285)
    env = make(scenario="vertical_noisy", render_mode="rgb_array")
    env.reset(seed=5)
    for a in actions[:7]:
        env.step(a)
    if copier == "pickle":
        twin = pickle.loads(pickle.dumps(env))
    else:
        twin = copy.deepcopy(env)
    assert twin.unwrapped.core is not env.unwrapped.core
    for a in actions[7:]:
        ra, rb = env.step(a), twin.step(a)
        for xa, xb in zip(ra, rb):
            assert same_value(xa, xb)
    # np_random survives the round trip, so seeded and unseeded resets agree too.
    assert same_value(env.reset()[0], twin.reset()[0])
    assert twin.render().shape == (480, 640, 3)


def test_core_env_pickles() -> None:
    core = hopper_env._core.Env(hopper_env.scenario_json(SHORT), "metres", record_path=True)
    core.reset(3)
    core.step(0.25)
    twin = pickle.loads(pickle.dumps(core))
    assert twin.record_path and twin.to_json() == core.to_json()
    assert core.step(0.26)[1] == twin.step(0.26)[1]


def _single_env_trajectories(seeds, actions, scenario=SHORT):
    """Single environments with gymnasium's next-step autoreset done by hand."""
    envs = [make(scenario=scenario) for _ in seeds]
    obs = np.stack([e.reset(seed=s)[0] for e, s in zip(envs, seeds)])
    done = np.zeros(len(seeds), dtype=bool)
    steps = [(obs, None, None, None, None)]
    for a in actions:
        rows = []
        for i, e in enumerate(envs):
            if done[i]:
                o, _ = e.reset()
                rows.append((o, 0.0, False, False, {}))
                done[i] = False
            else:
                o, r, te, tr, info = e.step(a[i])
                rows.append((o, r, te, tr, info))
                done[i] = te or tr
        steps.append(rows)
    return steps


def test_native_vector_env_matches_single_envs_bit_for_bit() -> None:
    seeds = [100, 101, 102, 103, 104]
    n = len(seeds)
    rng = np.random.default_rng(7)
    # Wide actions make some episodes fail early (termination) while others run to
    # the 20-hop limit (truncation); 50 steps cover several autoresets.
    actions = rng.uniform(0.15, 0.285, size=(50, n, 1)).astype(np.float32)
    actions[:, 0] = 0.27
    expected = _single_env_trajectories(seeds, actions)
    venv = hopper_env.VectorPneumaticHopperEnv(n, scenario=SHORT, num_threads=2)
    obs, info = venv.reset(seed=seeds)
    assert info == {}
    assert obs.dtype == np.float32 and obs.tobytes() == expected[0][0].tobytes()
    saw_term = saw_trunc = False
    for t, a in enumerate(actions):
        obs, rew, term, trunc, info = venv.step(a)
        assert obs.dtype == np.float32 and obs.shape == (n, hopper_env.OBS_DIM)
        assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
        for i, (o, r, te, tr, inf) in enumerate(expected[t + 1]):
            assert obs[i].tobytes() == o.tobytes()
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            assert info["_hop"][i] == bool(inf)
            for key, value in inf.items():
                if key == "failure_detail":
                    continue
                if key == "failure":
                    assert info["failure"][i] == (value or "")
                    continue
                assert same_value(type(value)(info[key][i]), value), key
        saw_term |= bool(term.any())
        saw_trunc |= bool(trunc.any())
    assert saw_term and saw_trunc


def test_native_vector_env_matches_sync_vector_env() -> None:
    n = 3
    actions = policy_actions(3, 45 * n, 0.15, 0.285).reshape(45, n, 1)
    sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync", scenario=SHORT)
    native = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", scenario=SHORT)
    assert isinstance(native.unwrapped, hopper_env.VectorPneumaticHopperEnv)
    o1, _ = sync.reset(seed=21)
    o2, _ = native.reset(seed=21)
    assert o1.tobytes() == o2.tobytes()
    for a in actions:
        s = sync.step(a)
        v = native.step(a)
        for k in range(4):
            assert s[k].dtype == v[k].dtype and s[k].tobytes() == v[k].tobytes()
        for key, value in s[4].items():
            if key in ("failure", "failure_detail"):
                continue
            if key == "_failure_detail":
                continue
            assert value.dtype == v[4][key].dtype, key
            assert np.array_equal(value, v[4][key], equal_nan=value.dtype.kind == "f"), key
        if "failure" in s[4]:
            expected = [f or "" for f in s[4]["failure"]]
            assert list(v[4]["failure"]) == expected
    sync.close()
    native.close()
