"""Shared helpers of the Python tests. Most tests use the 20-hop `vertical_short`
scenario to keep the whole run short."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hopper_env

ENV_ID = hopper_env.ENV_ID
SHORT = "vertical_short"


@pytest.fixture(scope="session")
def paper_1d_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The output directory of one `hopper-bench run` of paper_1d on vertical_short,
    seeds 0-2: a baseline for the comparison and report tests."""
    from hopper_env.bench.cli import main

    out = tmp_path_factory.mktemp("paper_1d_run")
    argv = "run --scenario vertical_short --policy paper_1d --seeds 0-2 --quiet --workers 1 --out".split()
    assert main([*argv, str(out)]) == 0
    return out


def make(**kwargs: Any) -> gym.Env:
    kwargs.setdefault("scenario", SHORT)
    return gym.make(ENV_ID, **kwargs)


def policy_actions(seed: int, n: int, low: float = 0.2, high: float = 0.285) -> np.ndarray:
    """A reproducible action sequence, shape (n, 1) float32."""
    rng = np.random.default_rng(seed)
    return rng.uniform(low, high, size=(n, 1)).astype(np.float32)


def same_value(a: Any, b: Any) -> bool:
    """Exact equality that treats NaN as equal to NaN and requires equal types."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    return bool(a == b)


def run_episode(env: gym.Env, seed: int, actions: np.ndarray) -> list[tuple]:
    """Resets with `seed` and steps through `actions` until the episode ends."""
    obs, info = env.reset(seed=seed)
    out: list[tuple] = [(obs, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return out


@pytest.fixture
def env() -> gym.Env:
    e = make()
    yield e
    e.close()


def bench(
    *args: str, path: Path | None = None, cwd: Path | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """The installed hopper-bench in a fresh interpreter, as a user runs it: `path`
    prepended to PYTHONPATH for policy modules, `cwd` its working directory."""
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(path), env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "hopper_env.bench.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=env,
    )


def one_line_exit_2(p: subprocess.CompletedProcess[str], needle: str) -> None:
    """A refusal as the harness promises it: exit 2, one line holding `needle`, no traceback."""
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def policy_module(tmp_path: Path, name: str, body: str) -> str:
    """A policy module `name` under `tmp_path` with source `body`; its ``--policy`` spec."""
    (tmp_path / f"{name}.py").write_text(body)
    return f"{name}:policy"


#: `hopper-bench zoo` on a tiny budget (tests/bench/test_zoo.py, test_engine_ray.py):
#: 300 hops on 2 sub-environments of the 20-hop scenario in PPO rollouts of 64, evaluated
#: on seed 90 and scored on seeds 0-4 of the same scenario.
ZOO_TINY = ["--timesteps", "300", "--n-envs", "2", "--scenario", "vertical_short", "--eval-seeds", "90"]
ZOO_TINY += ["--eval-every", "256", "--hyper", "n_steps=64", "--hyper", "batch_size=64"]
ZOO_TINY += ["--score-seeds", "0-4", "--score-scenario", "vertical_short", "--quiet"]
