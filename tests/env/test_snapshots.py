"""Snapshots, scenario limits, the oracle's preconditions and the vector env's
pickling (issue 8, items 2-5, 12, 14 and 15): every state `get_state()` returns
restores, a tampered or foreign snapshot is refused, no valid input hangs a step."""

from __future__ import annotations

import copy
import json
import pickle
import time

import numpy as np
import pytest

import hopper_env
from conftest import make
from hopper_env import _core, baselines


def ended_in_stance() -> hopper_env.PneumaticHopperEnv:
    env = hopper_env.PneumaticHopperEnv(scenario="vertical")
    env.reset(seed=0)
    *_, terminated, _, info = env.step(np.float32(0.15))
    assert terminated and info["failure"] == "bottom_out"
    return env


def test_an_env_ended_in_stance_pickles_deepcopies_and_restores() -> None:
    env = ended_in_stance()
    state = env.get_state()
    assert json.loads(state)["sim"]["phase"] == "Stance"
    env.set_state(state)
    assert env.get_state() == state
    for copied in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        assert copied.get_state() == state
        obs, _ = copied.reset(seed=1)
        assert copied.observation_space.contains(obs)


def test_a_vector_sub_environment_ended_in_stance_restores() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(num_envs=2, scenario="vertical")
    venv.reset(seed=0)
    _, _, terminated, _, _ = venv.step(np.array([0.15, 0.27]))
    assert terminated[0]
    state = venv.get_state(0)
    venv.set_state(1, state)
    assert venv.get_state(1) == state
    assert venv.core.pending_reset().tolist() == [True, True]


def _tampered(env: hopper_env.PneumaticHopperEnv, edit: dict[str, object], where: tuple[str, ...]) -> str:
    d = json.loads(env.get_state())
    node = d
    for k in where:
        node = node[k]
    node.update(edit)
    return json.dumps(d)


@pytest.mark.parametrize(
    ("where", "edit", "field"),
    [
        (("sim", "integrator"), {"atol": 0.0, "atol_fast": 0.0, "h_min": 0.0}, "sim.integrator.atol"),
        (("sim", "integrator"), {"rtol": -1.0}, "sim.integrator.rtol"),
        (("sim",), {"t": 1e300}, "sim.t"),
        ((), {"extra": 1}, "unknown field `extra`"),
        (("sim", "integrator"), {"extra": 1}, "unknown field `extra`"),
        (("rng",), {"extra": 1}, "unknown field `extra`"),
    ],
)
def test_a_tampered_snapshot_is_refused_and_changes_nothing(
    where: tuple[str, ...], edit: dict[str, object], field: str
) -> None:
    env = hopper_env.PneumaticHopperEnv(scenario="vertical_short")
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(_core.HopperEnvError, match="invalid state snapshot") as e:
        env.set_state(_tampered(env, edit, where))
    assert field in str(e.value)
    assert env.get_state() == before
    env.step(np.float32(0.27))  # still steps


def test_a_positional_array_snapshot_is_refused() -> None:
    env = hopper_env.PneumaticHopperEnv(scenario="vertical_short")
    env.reset(seed=0)
    d = json.loads(env.get_state())
    d["obs"] = list(d["obs"].values())
    with pytest.raises(_core.HopperEnvError, match="obs: a positional array"):
        env.set_state(json.dumps(d))


def test_a_snapshot_of_another_scenario_is_refused_naming_both_hashes() -> None:
    a = hopper_env.PneumaticHopperEnv(scenario="lateral_045")
    b = hopper_env.PneumaticHopperEnv(scenario="lateral_050")
    assert a.max_hops == b.max_hops
    a.reset(seed=0)
    b.reset(seed=0)
    ha = json.loads(a.get_state())["scenario_hash"]
    hb = json.loads(b.get_state())["scenario_hash"]
    with pytest.raises(_core.HopperEnvError) as e:
        a.set_state(b.get_state())
    assert ha in str(e.value) and hb in str(e.value)
    # The same scenario with other integrator options is another scenario.
    tight = hopper_env.PneumaticHopperEnv(scenario="lateral_050", overrides={"integrator": {"rtol": 1e-9}})
    tight.reset(seed=0)
    with pytest.raises(_core.HopperEnvError, match="scenario hash"):
        b.set_state(tight.get_state())
    assert b.config["integrator"]["rtol"] == 1e-6


@pytest.mark.parametrize(
    "scenario",
    [
        {"name": "x", "profile": [{"hops": 1, "y_d": 0.5}], "overrides": []},
        {"name": "x", "profile": [[1, 0.5]]},
        {"name": "x", "profile": [{"hops": 1, "y_d": 0.5}], "initial": [0.8, 0.0, 0.0]},
    ],
)
def test_positional_arrays_in_a_scenario_are_refused(scenario: dict[str, object]) -> None:
    with pytest.raises((_core.HopperEnvError, TypeError), match="positional array|must be a dict"):
        hopper_env.PneumaticHopperEnv(scenario=scenario)
    with pytest.raises(_core.HopperEnvError, match="positional array"):
        _core.validate_scenario(json.dumps(scenario))


def test_array_overrides_are_refused_when_overrides_are_merged() -> None:
    sc = {"name": "x", "profile": [{"hops": 1, "y_d": 0.5}], "overrides": []}
    with pytest.raises(TypeError, match="overrides must be a dict"):
        hopper_env.PneumaticHopperEnv(scenario=sc, overrides={"plant": {"m_s": 9.0}})


def test_a_huge_profile_is_a_named_error_not_an_abort() -> None:
    sc = {"name": "huge", "profile": [{"hops": 1_000_000, "y_d": 0.5}] * 100}
    with pytest.raises(_core.HopperEnvError, match="100000000 hops; allowed at most 1000000"):
        hopper_env.PneumaticHopperEnv(scenario=sc)


def test_a_stiff_valid_plant_ends_its_hop_on_the_work_budget() -> None:
    env = hopper_env.PneumaticHopperEnv(
        scenario="vertical_short",
        overrides={
            "plant": {"m_u": 1e-4, "k_p_len": 1e6, "k_d_len": 1e5},
            "integrator": {"max_phase_steps": 10_000_000},
        },
    )
    env.reset(seed=0)
    t0 = time.perf_counter()
    *_, terminated, _, info = env.step(np.float32(0.27))
    elapsed = time.perf_counter() - t0
    assert terminated and info["failure"] == "integrator"
    assert "max_hop_steps" in info["failure_detail"]
    assert elapsed < 1.0, elapsed  # about 0.1 s is the design bound; room for a loaded CI


def test_the_vector_reset_takes_an_integer_seed_array() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(num_envs=3, scenario="vertical_noisy")
    obs_array, _ = venv.reset(seed=np.array([1, 2, 3]))
    obs_list, _ = venv.reset(seed=[1, 2, 3])
    np.testing.assert_array_equal(obs_array, obs_list)
    obs_u, _ = venv.reset(seed=np.array([1, 2, 3], dtype=np.uint32))
    np.testing.assert_array_equal(obs_u, obs_list)
    with pytest.raises(ValueError, match="num_envs=3"):
        venv.reset(seed=np.array([1, 2]))
    with pytest.raises(TypeError, match="integers"):
        venv.reset(seed=np.array([1.5, 2.0, 3.0]))


def test_the_oracle_refuses_an_env_not_running() -> None:
    oracle = baselines.make("oracle")
    env = make()
    with pytest.raises(_core.HopperEnvError, match="never reset"):
        oracle(None, env=env)
    env = ended_in_stance()
    with pytest.raises(_core.HopperEnvError, match=r"has ended \(bottom_out\)"):
        oracle(None, env=env)


def test_the_vector_env_pickles_with_its_state_reproducibly() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(num_envs=3, scenario="vertical_noisy")
    venv.reset(seed=5)
    for _ in range(3):
        venv.step(np.array([0.26, 0.27, 0.15]))
    copies = [pickle.loads(pickle.dumps(venv)), copy.deepcopy(venv)]
    runs = []
    for v in [venv, *copies]:
        out = [v.step(np.array([0.27, 0.26, 0.25])) for _ in range(4)]
        runs.append([(o[0].tobytes(), o[1].tobytes(), o[2].tolist()) for o in out])
    assert runs[0] == runs[1] == runs[2]
    core = pickle.loads(pickle.dumps(venv.core))
    assert core.to_json() == venv.core.to_json()
