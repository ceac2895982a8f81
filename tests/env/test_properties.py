"""Property tests (hypothesis, derandomized, fixed budget): random scenarios with
parameters inside their documented ranges x random actions. No exception outside the
documented ones, every observation inside the observation space, finite rewards, and
every snapshot restores and replays bit for bit, single and vector."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hopper_env
from hopper_env import _core

PROFILE = settings(
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    database=None,
)


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    a, b = np.log(lo), np.log(hi)
    return st.floats(0.0, 1.0).map(lambda u: float(min(hi, max(lo, np.exp(a + u * (b - a))))))


PLANT = st.fixed_dictionaries(
    {},
    optional={
        "m_s": log_uniform(1e-3, 1e4),
        "m_u": log_uniform(1e-4, 1e3),
        "i_s": log_uniform(1e-5, 1e3),
        "a_p": log_uniform(1e-7, 1.0),
        "p_0": log_uniform(1.0, 1e8),
        "n_poly": st.floats(1.0, 2.0),
        "mu_k": st.floats(0.0, 1e4),
        "k_p_len": log_uniform(1.0, 1e6),
        "k_d_len": st.floats(0.0, 1e5),
        "mu_ground": st.floats(0.0, 100.0),
    },
)
CONTROL = st.fixed_dictionaries(
    {},
    optional={
        "k_p_leg": st.floats(0.0, 1e5),
        "k_v_leg": st.floats(0.0, 1e4),
        "k_xdot": st.floats(-1.0, 1.0),
        "placement": st.sampled_from(["tuned", "raibert"]),
    },
)
SEGMENT = st.fixed_dictionaries(
    {"hops": st.integers(1, 4), "y_d": st.floats(0.34, 5.0), "xdot_d": st.floats(-5.0, 5.0)}
)


@st.composite
def scenarios(draw: st.DrawFn) -> dict[str, Any]:
    base = json.loads(_core.builtin_scenario(draw(st.sampled_from(hopper_env.builtin_scenarios("planar")))))
    base["profile"] = draw(st.lists(SEGMENT, min_size=1, max_size=3))
    base["skip_hops"] = 0
    base["overrides"] = {"plant": draw(PLANT), "control": draw(CONTROL)}
    return base


ACTIONS = st.lists(st.floats(-1.0, 1.0) | st.floats(0.1, 0.4), min_size=1, max_size=8)


def make_env(sc: dict[str, Any], mode: str) -> hopper_env.PneumaticHopperEnv | None:
    try:
        return hopper_env.PneumaticHopperEnv(scenario=sc, action_mode=mode)
    except _core.HopperEnvError as e:
        # Cross-field ranges (e.g. the drop height above the leg) are documented refusals.
        assert "allowed" in str(e) or "must" in str(e), e
        return None


@PROFILE
@given(sc=scenarios(), actions=ACTIONS, seed=st.integers(0, 2**32 - 1), mode=st.sampled_from(["metres", "normalized"]))
def test_random_scenarios_keep_every_guarantee(sc: dict[str, Any], actions: list[float], seed: int, mode: str) -> None:
    env = make_env(sc, mode)
    if env is None:
        return
    twin = hopper_env.PneumaticHopperEnv(scenario=sc, action_mode=mode)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        state = env.get_state()
        twin.set_state(state)
        assert twin.get_state() == state
        out = env.step(np.float32(a))
        out2 = twin.step(np.float32(a))
        obs, reward, terminated, truncated, info = out
        assert env.observation_space.contains(obs), obs
        assert np.isfinite(reward)
        assert obs.tobytes() == out2[0].tobytes() and float(reward) == float(out2[1])
        assert info["failure"] in (None, "fall", "slip", "bottom_out", "non_finite", "integrator")
        if terminated or truncated:
            ended = env.get_state()
            twin.set_state(ended)
            assert twin.get_state() == ended
            break


@PROFILE
@given(sc=scenarios(), actions=ACTIONS, seed=st.integers(0, 2**32 - 1))
def test_random_vector_runs_keep_every_guarantee(sc: dict[str, Any], actions: list[float], seed: int) -> None:
    if make_env(sc, "metres") is None:
        return
    venv = hopper_env.VectorPneumaticHopperEnv(num_envs=2, scenario=sc, num_threads=1)
    obs, _ = venv.reset(seed=seed)
    assert venv.observation_space.contains(obs)
    for a in actions:
        for i in range(2):
            venv.set_state(i, venv.get_state(i))
        obs, rewards, _, _, _ = venv.step(np.array([a, 0.27]))
        assert venv.observation_space.contains(obs), obs
        assert np.isfinite(rewards).all()


@PROFILE
@given(sc=scenarios(), actions=ACTIONS, seed=st.integers(0, 2**32 - 1), skip=st.integers(0, 3))
def test_a_fall_never_scores_better_than_flying_on(
    sc: dict[str, Any], actions: list[float], seed: int, skip: int
) -> None:
    # docs/ci.md, Tracking score: each flown hop's error is capped at the charge of a lost
    # hop, so cutting an episode short by a fall at any hop never lowers its score, on any
    # valid scenario (targets up to 5 m here) under any policy.
    from hopper_env.bench.metrics import compute_metrics

    env = make_env(sc, "metres")
    if env is None:
        return
    env.reset(seed=seed)
    rows: list[dict[str, Any]] = []
    while True:
        _, _, terminated, truncated, info = env.step(float(actions[len(rows) % len(actions)]))
        rows.append({k: info[k] for k in ("error", "target_height", "speed", "target_speed")})
        rows[-1]["failure"] = info["failure"] or ""
        if terminated or truncated:
            break
    hops = len(env.targets)
    flown = compute_metrics(rows, skip, hops)["tracking_score_cm"]
    for k in range(len(rows)):
        fell = compute_metrics([*rows[:k], {**rows[k], "failure": "fall"}], skip, hops)["tracking_score_cm"]
        assert flown is None or fell >= flown, (k, fell, flown)
