"""Environment version v1 (docs/environment.md, Versions): registration, the reward that
never lets a failure beat surviving, the centred normalized action, the residual mode
(single and vector, bit for bit), bad arguments, and v0 left exactly as it was."""

from __future__ import annotations

import csv
import math
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hopper_env
from conftest import SHORT, same_value
from hopper_env import ENV_ID_V0, ENV_ID_V1, PneumaticHopperEnv, VectorPneumaticHopperEnv, baselines
from hopper_env.env import (
    DEFAULT_LOST_HOP_COST_V1,
    DEFAULT_RESIDUAL_SCALE,
    NORMALIZED_CENTRE_V1,
    NORMALIZED_SCALE_ABOVE_V1,
    NORMALIZED_SCALE_BELOW_V1,
)

ROOT = Path(__file__).resolve().parents[2]


def _a(x: float) -> np.ndarray:
    return np.array([x], dtype=np.float32)


def test_both_ids_and_the_module_form_make_their_versions() -> None:
    assert hopper_env.ENV_ID == ENV_ID_V0
    for env_id, version in [(ENV_ID_V0, 0), (ENV_ID_V1, 1), ("hopper_env:" + ENV_ID_V1, 1)]:
        env = gym.make(env_id, scenario=SHORT)
        assert env.unwrapped.env_version == version
        assert env.unwrapped.lost_hop_cost == (DEFAULT_LOST_HOP_COST_V1 if version else 0.0)
        env.close()
        venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", scenario=SHORT)
        assert venv.unwrapped.env_version == version
        venv.close()
    assert gym.spec(ENV_ID_V1).max_episode_steps is None


def test_v0_episodes_are_the_committed_ones() -> None:
    """v0 through gym.make flies exactly the committed paper runs, with the v0 reward."""
    for policy in ("paper_1d", "exact_td_1d"):
        with open(ROOT / f"results/paper/csv/lateral_050__{policy}__seed0.csv") as f:
            rows = list(csv.DictReader(f))
        env = gym.make(ENV_ID_V0, scenario="lateral_050")
        pol = baselines.make(policy)
        obs, _ = env.reset(seed=0)
        for row in rows:
            # A float, as the harness passes it.
            obs, reward, term, trunc, info = env.step(pol(obs))
            assert info["apex_height"] == float(row["apex_height"])
            assert info["action_applied"] == float(row["action_applied"])
            assert reward == -abs(info["error"]) and info["reward_lost_hops"] == 0.0
        assert trunc and not term


def test_v0_normalized_mapping_and_flat_penalty_are_unchanged() -> None:
    env = PneumaticHopperEnv(scenario=SHORT, action_mode="normalized")
    env.reset(seed=0)
    info = env.step(_a(0.0))[4]
    assert info["action_applied"] == 0.15 + (0.0 + 1) / 2 * (0.285 - 0.15)
    env.reset(seed=0)
    while True:
        _, reward, term, trunc, info = env.step(_a(-1.0))
        if term or trunc:
            break
    assert term and reward == -1.0 and info["reward_fall"] == -1.0


def test_v1_normalized_is_centred_on_a_surviving_setting() -> None:
    env = PneumaticHopperEnv(scenario="lateral_050", action_mode="normalized", env_version=1)
    assert env.action_space == gym.spaces.Box(-1, 1, (1,), np.float32)
    env.reset(seed=0)
    for a, want in [(0.0, NORMALIZED_CENTRE_V1), (-1.0, NORMALIZED_CENTRE_V1 - NORMALIZED_SCALE_BELOW_V1)]:
        info = env.step(_a(a))[4]
        assert math.isclose(info["setting"], want, abs_tol=1e-15) and not info["action_clipped"]
    info = env.step(_a(1.0))[4]
    assert math.isclose(info["setting"], NORMALIZED_CENTRE_V1 + NORMALIZED_SCALE_ABOVE_V1, abs_tol=1e-15)
    assert env.step(_a(3.0))[4]["action_clipped"]
    # a = 0 holds the hopper up for the whole episode.
    env.reset(seed=1)
    while True:
        _, _, term, trunc, _ = env.step(_a(0.0))
        if term or trunc:
            break
    assert trunc and not term


def test_residual_zero_flies_the_base_policy_episode_exactly() -> None:
    env = PneumaticHopperEnv(scenario="lateral_050", action_mode="residual", env_version=1)
    assert env.residual_base == "exact_td_1d" and env.residual_scale == DEFAULT_RESIDUAL_SCALE
    ref = PneumaticHopperEnv(scenario="lateral_050", env_version=1)
    pol = baselines.make("exact_td_1d")
    obs, _ = env.reset(seed=4)
    ref_obs, _ = ref.reset(seed=4)
    while True:
        setting = pol(ref_obs)
        assert env.base_action == setting
        obs, reward, term, trunc, info = env.step(_a(0.0))
        ref_obs, ref_reward, *_, ref_info = ref.step(setting)
        assert np.array_equal(obs, ref_obs) and reward == ref_reward
        assert info["base_action"] == setting == info["setting"] == ref_info["action_applied"]
        if term or trunc:
            break
    assert trunc


def test_residual_adds_the_scaled_correction_to_the_base() -> None:
    env = PneumaticHopperEnv(scenario=SHORT, action_mode="residual", residual_base="fixed", residual_scale=0.004)
    env.reset(seed=0)
    info = env.step(_a(-0.5))[4]
    assert info["base_action"] == 0.27 and math.isclose(info["setting"], 0.268, abs_tol=1e-15)
    info = env.step(_a(2.0))[4]
    assert info["action_clipped"] and math.isclose(info["setting"], 0.274, abs_tol=1e-15)


@pytest.mark.parametrize("mode", ["residual", "normalized"])
def test_vector_residual_matches_single_environments_bit_for_bit(mode: str) -> None:
    n = 3
    kw = dict(scenario="vertical_noisy", action_mode=mode, env_version=1)
    venv = VectorPneumaticHopperEnv(n, num_threads=2, **kw)
    singles = [PneumaticHopperEnv(**kw) for _ in range(n)]
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1.5, 1.5, size=(130, n)).astype(np.float32)
    vobs, _ = venv.reset(seed=7)
    sobs = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    pending = [False] * n
    for a in acts:
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(a.reshape(n, 1))
        for i, e in enumerate(singles):
            if pending[i]:
                sobs[i], _ = e.reset()
                pending[i] = False
                assert not vinfo["_base_action"][i]
            else:
                sobs[i], r, term, trunc, info = e.step(_a(a[i]))
                assert vrew[i] == r and vterm[i] == term and vtrunc[i] == trunc
                assert vinfo["base_action"][i] == info["base_action"]
                assert vinfo["setting"][i] == info["setting"]
                pending[i] = term or trunc
            assert np.array_equal(vobs[i], sobs[i])
    copy = pickle.loads(pickle.dumps(venv))
    a = np.zeros((n, 1))
    assert all(same_value(x, y) for x, y in zip(venv.step(a), copy.step(a)))


@pytest.mark.parametrize("mode", ["metres", "normalized", "residual"])
def test_pickle_and_snapshots_keep_every_mode(mode: str) -> None:
    env = PneumaticHopperEnv(scenario=SHORT, action_mode=mode, env_version=1, lost_hop_cost=0.05)
    a = 0.27 if mode == "metres" else 0.1
    env.reset(seed=2)
    env.step(_a(a))
    copy = pickle.loads(pickle.dumps(env))
    assert (copy.action_mode, copy.env_version, copy.lost_hop_cost) == (mode, 1, 0.05)
    state = env.get_state()
    first = env.step(_a(a))
    env.set_state(state)
    for again in (env.step(_a(a)), copy.step(_a(a))):
        assert all(same_value(x, y) for x, y in zip(again, first))


@pytest.mark.parametrize("mode", ["metres", "normalized", "residual"])
def test_check_env_passes_on_v1(mode: str) -> None:
    env = gym.make(ENV_ID_V1, scenario=SHORT, action_mode=mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    messages = [str(w.message) for w in caught]
    if mode == "metres":
        # The metres box is [0.15, 0.285] on purpose (see test_api.py).
        messages = [m for m in messages if "we recommend using a symmetric and normalized space" not in m]
    assert messages == []


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"lost_hop_cost": float("nan")}, ["lost_hop_cost", "[0, 1000]"]),
        ({"lost_hop_cost": -0.1}, ["lost_hop_cost", "[0, 1000]"]),
        ({"residual_base": "paper_3d"}, ["residual_base", "paper_3d", "unknown", "exact_td_1d"]),
        ({"residual_base": "oracle"}, ["residual_base", "oracle", "simulator"]),
        ({"residual_scale": -0.01}, ["residual_scale", "(0, 1]"]),
        ({"env_version": 2}, ["env_version", "[0, 1]"]),
    ],
)
def test_bad_arguments_give_one_clear_error(kwargs: dict, words: list[str]) -> None:
    for make in (
        lambda: PneumaticHopperEnv(scenario=SHORT, action_mode="residual", **kwargs),
        lambda: VectorPneumaticHopperEnv(2, scenario=SHORT, action_mode="residual", **kwargs),
    ):
        with pytest.raises(ValueError) as e:
            make()
        assert all(w in str(e.value) for w in words), str(e.value)


PROPERTY = settings(
    derandomize=True, max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)


def _run(env: PneumaticHopperEnv, policy, seed: int | None = None, state: str | None = None) -> list:
    """(reward, terminated, info) of every hop until the episode ends, from a reset with
    `seed` or from the snapshot `state`."""
    if state is None:
        env.reset(seed=seed)
    else:
        env.set_state(state)
    out = []
    while True:
        obs = env.observation64().astype(np.float32)
        _, reward, term, trunc, info = env.step(policy(obs))
        out.append((float(reward), term, info))
        if term or trunc:
            return out


@PROPERTY
@given(
    # 0.15 m bottoms out on the hop after it is given, so from the last hop (19) the
    # episode ends truncated first: the fall must start by hop 18.
    k=st.integers(0, 18),
    gamma=st.floats(0.01, 1.0),
    fall_penalty=st.floats(0.0, 20.0),
    cost=st.floats(1e-3, 1.0),
)
def test_falling_never_beats_surviving(k: int, gamma: float, fall_penalty: float, cost: float) -> None:
    """On real runs: a failure at hop j (a 0.15 m setting from hop k on bottoms out) returns
    at least fall_penalty gamma^j less than exact_td_1d's run flying hops j to the end."""
    sc = dict(hopper_env.load_scenario(SHORT), fall_penalty=fall_penalty)
    env = PneumaticHopperEnv(scenario=sc, env_version=1, lost_hop_cost=cost)
    pol = baselines.make("exact_td_1d")
    env.reset(seed=0)
    states = []
    survive = []
    while True:
        states.append(env.get_state())
        _, reward, term, trunc, _ = env.step(pol(env.observation64().astype(np.float32)))
        survive.append(float(reward))
        if term or trunc:
            break
    assert trunc and len(survive) == env.max_hops
    failing = _run(env, lambda obs: 0.15, state=states[k])
    reward, term, info = failing[-1]
    assert term, "0.15 m ends the episode in a failure"
    j = info["hop"]
    assert reward == -(fall_penalty + cost * (env.max_hops - j)) or math.isclose(
        reward, -(fall_penalty + cost * (env.max_hops - j)), rel_tol=1e-12
    )
    assert all(-cost <= r <= 0 for r, _, _ in failing[:-1]), "surviving hops cost at most lost_hop_cost"
    rest = sum(gamma**i * r for i, r in enumerate(survive) if i >= j)
    assert gamma**j * reward <= rest - fall_penalty * gamma**j + 1e-12
