"""Throughput of the Python package in hops per second (docs/performance.md).

- one environment through ``gymnasium.make`` (with gymnasium's default wrappers),
  stepped with a constant action (target: 30,000 hops/s);
- the native vector environment with 64 sub-environments (target: 150,000 hops/s on
  2 cores), stepped with a constant action;
- for reference, the Rust environment called directly (``env.unwrapped.core``) and the
  native vector environment on one thread.

Run after building the release extension (``pip install .``):

    python -m research.throughput [--scenario lateral_050] [--seconds 3]

A constant setting keeps the episode running (0.27 m on the default scenarios);
every episode end is followed by a reset, which counts as no hop.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import hopper_env


def gym_make_rate(scenario: str, setting: float, seconds: float) -> tuple[float, float]:
    env = gym.make(hopper_env.ENV_ID, scenario=scenario)
    action = np.array([setting], dtype=np.float32)
    env.reset(seed=0)
    hops = 0
    steps = 0.0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(200):
            _, _, terminated, truncated, info = env.step(action)
            hops += 1
            steps += info["integrator_steps"]
            if terminated or truncated:
                env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return hops / elapsed, steps / hops


def core_rate(scenario: str, setting: float, seconds: float) -> float:
    core = gym.make(hopper_env.ENV_ID, scenario=scenario).unwrapped.core  # type: ignore[attr-defined]
    core.reset(0)
    hops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(200):
            _, _, terminated, truncated, _ = core.step(setting)
            hops += 1
            if terminated or truncated:
                core.reset(None)
    return hops / (time.perf_counter() - start)


def vector_rate(scenario: str, setting: float, seconds: float, num_envs: int, num_threads: int | None) -> float:
    envs = gym.make_vec(
        hopper_env.ENV_ID,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        num_threads=num_threads,
    )
    actions = np.full((num_envs, 1), setting, dtype=np.float32)
    envs.reset(seed=0)
    hops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(10):
            _, _, _, _, info = envs.step(actions)
            hops += int(info["_hop"].sum())  # autoreset steps are not hops
    elapsed = time.perf_counter() - start
    envs.close()
    return hops / elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="lateral_050")
    p.add_argument("--setting", type=float, default=0.27, help="constant leg setting, m")
    p.add_argument("--seconds", type=float, default=3.0, help="duration of each measurement")
    p.add_argument("--num-envs", type=int, default=64)
    args = p.parse_args()
    print(
        f"hopper_env {hopper_env.__version__}, Python {platform.python_version()}, "
        f"gymnasium {gym.__version__}, numpy {np.__version__}, {os.cpu_count()} cores; "
        f"scenario {args.scenario}, constant setting {args.setting} m"
    )
    rate, steps = gym_make_rate(args.scenario, args.setting, args.seconds)
    print(
        f"gymnasium.make, 1 env             {rate:>10,.0f} hops/s  ({steps:.0f} integrator steps/hop)  [target 30,000]"
    )
    print(f"Rust env called directly, 1 env   {core_rate(args.scenario, args.setting, args.seconds):>10,.0f} hops/s")
    n = args.num_envs
    one_thread = vector_rate(args.scenario, args.setting, args.seconds, n, 1)
    print(f"native vector env, {n} envs, 1 thread {one_thread:>8,.0f} hops/s")
    all_cores = vector_rate(args.scenario, args.setting, args.seconds, n, None)
    print(f"native vector env, {n} envs, all cores {all_cores:>7,.0f} hops/s  [target 150,000 on 2 cores]")


if __name__ == "__main__":
    main()
