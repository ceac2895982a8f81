"""Defects of the binding's argument handling (issue 8, items 13 and 14): sharing an
environment between threads, and Python ints that do not fit the Rust types."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import hopper_env
from conftest import SHORT
from hopper_env import _core

THREAD_HINT = "not thread-safe"


def _race(step: Callable[[], Any], poke: Callable[[], Any], seconds: float = 10.0) -> list[Exception]:
    """Runs `step` in a thread while this thread calls `poke`; the RuntimeErrors seen."""
    errors: list[Exception] = []
    done = threading.Event()

    def worker() -> None:
        try:
            while not done.is_set():
                step()
        except RuntimeError as e:
            errors.append(e)
        finally:
            done.set()

    t = threading.Thread(target=worker)
    t.start()
    timer = threading.Timer(seconds, done.set)
    timer.start()
    try:
        while not done.is_set():
            try:
                poke()
            except RuntimeError as e:
                errors.append(e)
                break
    finally:
        done.set()
        t.join()
        timer.cancel()
    return errors


def test_one_env_from_two_threads_names_the_remedy() -> None:
    core = _core.Env(_core.builtin_scenario("vertical"))
    core.reset(0)

    def step() -> None:
        if core.status != "running":
            core.reset(None)
        core.step(0.25)

    errors = _race(step, core.observation)
    assert errors, "no concurrent use was detected"
    for e in errors:
        msg = str(e)
        assert THREAD_HINT in msg and "one environment per thread" in msg, msg
        assert "VectorPneumaticHopperEnv" in msg, msg
    # The environment is still usable from one thread.
    core.reset(0)
    core.step(0.25)


def test_one_vector_env_from_two_threads_names_the_remedy() -> None:
    core = _core.VecEnv(_core.builtin_scenario("vertical"), 4, num_threads=1)
    core.reset([0, 1, 2, 3])
    actions = np.full(4, 0.25)

    errors = _race(lambda: core.step(actions), core.observations)
    assert errors, "no concurrent use was detected"
    for e in errors:
        assert THREAD_HINT in str(e) and "per thread" in str(e), str(e)


@pytest.mark.parametrize("action", [10**400, -(10**400)])
def test_huge_int_action_is_a_value_error(action: int) -> None:
    env = hopper_env.PneumaticHopperEnv(scenario=SHORT)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    core = _core.Env(_core.builtin_scenario(SHORT))
    core.reset(0)
    with pytest.raises(ValueError, match="action must be a finite number"):
        core.step(action)
    # Nothing was lost: both still step.
    env.step(np.array([0.25], dtype=np.float32))
    core.step(0.25)


@pytest.mark.parametrize("num_envs", [-1, 2**70, 0, 10**6 + 1])
def test_num_envs_out_of_range_is_a_value_error(num_envs: int) -> None:
    with pytest.raises(ValueError, match=r"num_envs = .* allowed \[1, 1000000\]"):
        hopper_env.VectorPneumaticHopperEnv(num_envs=num_envs, scenario=SHORT)
    with pytest.raises(ValueError, match=r"num_envs = .* allowed \[1, 1000000\]"):
        _core.VecEnv(_core.builtin_scenario(SHORT), num_envs)


@pytest.mark.parametrize("num_threads", [10**30, 2**64])
def test_num_threads_too_large_is_a_value_error(num_threads: int) -> None:
    with pytest.raises(ValueError, match=r"num_threads = .* allowed \[0, "):
        hopper_env.VectorPneumaticHopperEnv(num_envs=2, scenario=SHORT, num_threads=num_threads)
    with pytest.raises(ValueError, match=r"num_threads = .* allowed \[0, "):
        _core.VecEnv(_core.builtin_scenario(SHORT), 2, num_threads=num_threads)


def test_big_num_threads_that_fits_is_clamped() -> None:
    envs = _core.VecEnv(_core.builtin_scenario(SHORT), 2, num_threads=2**40)
    assert envs.num_threads == 2


@pytest.mark.parametrize("index", [-1, 2, 2**70, -(2**70)])
def test_bad_sub_environment_index_is_an_index_error(index: int) -> None:
    envs = hopper_env.VectorPneumaticHopperEnv(num_envs=2, scenario=SHORT)
    envs.reset(seed=0)
    state = envs.get_state(0)
    with pytest.raises(IndexError, match=rf"index {index} out of range; allowed \[0, 1\]"):
        envs.get_state(index)
    with pytest.raises(IndexError, match="out of range"):
        envs.set_state(index, state)
    core = envs.core
    for call in (
        core.observation,
        core.true_observation,
        core.sim_state,
        core.last_path,
        core.targets,
        core.hop_index,
        core.get_state,
    ):
        with pytest.raises(IndexError, match="out of range"):
            call(index)
    envs.set_state(1, state)
    assert envs.get_state(1) == state


def test_index_of_wrong_type_is_a_type_error() -> None:
    envs = _core.VecEnv(_core.builtin_scenario(SHORT), 2)
    with pytest.raises(TypeError, match="index must be an int"):
        envs.get_state("0")  # type: ignore[arg-type]


def test_bad_seed_in_a_vector_reset_is_a_value_error() -> None:
    envs = _core.VecEnv(_core.builtin_scenario(SHORT), 2)
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\)"):
        envs.reset([0, -1])
