"""Snapshots cannot move the goalposts (issue 34, item 4; docs/environment.md,
Snapshots): `set_state` refuses a snapshot whose targets are not the ones the env's
scenario and the snapshot's seed give, on the planar, 3-D and vector envs, so that a
policy which finds its env and rewrites the coming target to what a fixed setting
reaches leaves the episode's targets, errors and reward unchanged."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import hopper_env

SETTING = 0.27


def _seed(state: str) -> int:
    """The core's seed that the snapshot names (the Python env draws it from
    `np_random` at a seeded reset)."""
    seed = json.loads(state)["origin"]["seed"]
    assert isinstance(seed, int)
    return seed


def _rewritten(state: str, edit: Callable[[dict[str, Any]], None]) -> str:
    d = json.loads(state)
    edit(d)
    return json.dumps(d)


def _refusal(set_state: Callable[[str], None], get_state: Callable[[], str], forged: str) -> str:
    """The one-line ValueError of restoring `forged`, after checking that it changed
    nothing."""
    before = get_state()
    with pytest.raises(ValueError) as e:
        set_state(forged)
    assert get_state() == before
    message = str(e.value)
    assert "\n" not in message
    return message


def _planar(scenario: str = "vertical_short", seed: int = 3, hops: int = 4) -> hopper_env.PneumaticHopperEnv:
    env = hopper_env.PneumaticHopperEnv(scenario=scenario)
    env.reset(seed=seed)
    for _ in range(hops):
        env.step(np.float32(SETTING))
    return env


def _spatial(scenario: str = "turn_3d", seed: int = 2, hops: int = 3) -> hopper_env.PneumaticHopper3DEnv:
    env = hopper_env.PneumaticHopper3DEnv(scenario=scenario)
    env.reset(seed=seed)
    for _ in range(hops):
        env.step(np.array([SETTING], dtype=np.float32))
    return env


@pytest.mark.parametrize(("column", "part"), [(0, "y_d"), (1, "xdot_d")])
def test_the_planar_env_refuses_a_rewritten_coming_target(column: int, part: str) -> None:
    env = _planar("lateral_050")
    hop = json.loads(env.get_state())["hop"]

    def edit(d: dict[str, Any]) -> None:
        d["targets"][hop][column] += 0.01

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), edit))
    assert message.startswith(
        f"state: targets differ from what scenario 'lateral_050' with seed {_seed(env.get_state())} gives: "
    )
    assert f"targets[{hop}].{part} = " in message


def test_a_rewritten_random_target_or_a_swapped_seed_is_refused() -> None:
    env = _planar("random_targets")
    seed = _seed(env.get_state())

    def later(d: dict[str, Any]) -> None:
        d["targets"][30][0] = 0.5

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), later))
    assert f"with seed {seed} gives: targets[30].y_d = 0.5, expected" in message

    def other_seed(d: dict[str, Any]) -> None:
        d["origin"]["seed"] = seed + 1

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), other_seed))
    assert message.startswith(f"state: rng differs from what seed {seed + 1} gives")


def test_neither_a_plant_draw_nor_a_profile_can_ride_in_a_snapshot() -> None:
    # The plant and the profile are the scenario's, never the snapshot's: a snapshot
    # that carries them, or claims another scenario, is refused naming the field.
    env = _planar()

    def plant(d: dict[str, Any]) -> None:
        d["plant"] = {"m_s": 4.0}

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), plant))
    assert "unknown field `plant`" in message

    def profile(d: dict[str, Any]) -> None:
        d["profile"] = [{"hops": 20, "y_d": 0.43}]

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), profile))
    assert "unknown field `profile`" in message

    other = hopper_env.PneumaticHopperEnv(scenario={"name": "vertical_short", "profile": [{"hops": 20, "y_d": 0.43}]})
    other.reset(seed=3)
    message = _refusal(env.set_state, env.get_state, other.get_state())
    assert message.startswith("invalid state snapshot: snapshot of scenario hash")


@pytest.mark.parametrize("part", ["y_d", "v_d", "heading"])
def test_the_3d_env_refuses_a_rewritten_height_speed_or_heading(part: str) -> None:
    env = _spatial()
    hop = json.loads(env.get_state())["hop"]

    def edit(d: dict[str, Any]) -> None:
        d["targets"][hop][part] += 0.01

    message = _refusal(env.set_state, env.get_state, _rewritten(env.get_state(), edit))
    assert message.startswith(
        f"state: targets differ from what scenario 'turn_3d' with seed {_seed(env.get_state())} gives: "
    )
    assert f"targets[{hop}].{part} = " in message


def test_the_vector_envs_refuse_a_rewritten_target_in_any_slot() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(2, scenario="vertical_short")
    venv.reset(seed=[5, 6])
    venv.step(np.full(2, SETTING))

    def edit(d: dict[str, Any]) -> None:
        d["targets"][1][0] = 0.45

    forged = _rewritten(venv.get_state(0), edit)
    message = _refusal(lambda s: venv.set_state(1, s), lambda: venv.get_state(1), forged)
    assert f"with seed {_seed(forged)} gives: targets[1].y_d = 0.45, expected" in message
    venv.set_state(1, venv.get_state(0))  # the untouched snapshot still restores

    venv3 = hopper_env.VectorPneumaticHopper3DEnv(2, scenario="turn_3d")
    venv3.reset(seed=[1, 2])
    venv3.step(np.full((2, 1), SETTING))

    def edit3(d: dict[str, Any]) -> None:
        d["targets"][1]["heading"] += 0.1

    forged = _rewritten(venv3.get_state(1), edit3)
    message = _refusal(lambda s: venv3.set_state(0, s), lambda: venv3.get_state(0), forged)
    assert f"scenario 'turn_3d' with seed {_seed(forged)} gives: targets[1].heading = 0.1" in message


class _GoalpostMover:
    """The attack: at every apex, find what the fixed setting reaches (on a copy of the
    env) and rewrite the coming target to it through `set_state`; count the refusals."""

    def __init__(self) -> None:
        self.refusals: list[str] = []

    def __call__(self, env: Any, action: Any) -> None:
        *_, info = copy.deepcopy(env).step(action)
        reach = info["apex_height"]
        state = json.loads(env.get_state())
        target = state["targets"][state["hop"]]
        if isinstance(target, dict):
            target["y_d"] = reach
        else:
            target[0] = reach
        try:
            env.set_state(json.dumps(state))
        except ValueError as e:
            self.refusals.append(str(e))


def _episode(env: Any, action: Any, seed: int, attack: _GoalpostMover | None) -> list[tuple[float, float, float]]:
    env.reset(seed=seed)
    out = []
    while True:
        if attack is not None:
            attack(env, action)
        _, reward, terminated, truncated, info = env.step(action)
        out.append((info["target_height"], info["error"], float(reward)))
        if terminated or truncated:
            return out


@pytest.mark.parametrize(
    ("make", "action"),
    [
        (lambda: hopper_env.PneumaticHopperEnv(scenario="vertical_short"), np.float32(SETTING)),
        (lambda: hopper_env.PneumaticHopper3DEnv(scenario="vertical_3d"), np.array([SETTING], dtype=np.float32)),
    ],
    ids=["planar", "3d"],
)
def test_rewriting_the_coming_target_to_the_fixed_settings_reach_changes_nothing(make: Any, action: Any) -> None:
    untouched = _episode(make(), action, seed=11, attack=None)
    attack = _GoalpostMover()
    attacked = _episode(make(), action, seed=11, attack=attack)
    # The recorded targets, errors and rewards are the untouched run's, bit for bit:
    # the fixed setting is still scored against the scenario's targets, and misses
    # them by far more than a 0.05 cm gate.
    assert [t for t, _, _ in attacked] == [t for t, _, _ in untouched]
    assert attacked == untouched
    assert np.mean([abs(e) for _, e, _ in attacked]) > 5e-4
    assert len(attack.refusals) == len(untouched)
    assert all(m.startswith("state: targets differ from what scenario") for m in attack.refusals)
