"""Long fuzz run of the environment: random scenarios (parameters inside their
documented ranges, see docs/model.md, Parameters) x random actions, for N minutes.

    python -m research.fuzz --minutes 10 [--seed 0]

Each case checks what tests/env/test_properties.py checks (observations in the
observation space, finite rewards, every snapshot restores and replays bit for bit,
no exception but the documented refusals) and prints cases, steps, failures by reason,
the slowest hop, and any violation with the case seed that reproduces it. Exit status
1 when a violation was found.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from typing import Any

import numpy as np

import hopper_env
from hopper_env import _core

BUILTINS = hopper_env.builtin_scenarios()


def log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(min(hi, max(lo, np.exp(rng.uniform(np.log(lo), np.log(hi))))))


def random_scenario(rng: np.random.Generator) -> dict[str, Any]:
    sc: dict[str, Any] = json.loads(_core.builtin_scenario(str(rng.choice(BUILTINS))))
    sc["profile"] = [
        {"hops": int(rng.integers(1, 6)), "y_d": float(rng.uniform(0.34, 5.0)), "xdot_d": float(rng.uniform(-5, 5))}
        for _ in range(int(rng.integers(1, 4)))
    ]
    sc["skip_hops"] = 0
    ranges = {
        "m_s": (1e-3, 1e4),
        "m_u": (1e-4, 1e3),
        "i_s": (1e-5, 1e3),
        "a_p": (1e-7, 1.0),
        "p_0": (1.0, 1e8),
        "mu_k": (1e-3, 1e4),
        "k_p_len": (1.0, 1e6),
        "k_d_len": (1e-3, 1e5),
        "mu_ground": (1e-3, 100.0),
    }
    plant: dict[str, Any] = {k: log_uniform(rng, *r) for k, r in ranges.items() if rng.random() < 0.5}
    if rng.random() < 0.5:
        plant["n_poly"] = float(rng.uniform(1.0, 2.0))
    control: dict[str, Any] = {}
    if rng.random() < 0.5:
        control["k_p_leg"] = log_uniform(rng, 1e-3, 1e5)
    if rng.random() < 0.3:
        control["placement"] = "raibert"
    sc["overrides"] = {"plant": plant, "control": control}
    return sc


def run_case(seed: int, stats: dict[str, Any]) -> None:
    rng = np.random.default_rng(seed)
    sc = random_scenario(rng)
    mode = "normalized" if rng.random() < 0.3 else "metres"
    try:
        env = hopper_env.PneumaticHopperEnv(scenario=sc, action_mode=mode)
    except _core.HopperEnvError:
        stats["refused"] += 1
        return
    twin = hopper_env.PneumaticHopperEnv(scenario=sc, action_mode=mode)
    obs, _ = env.reset(seed=int(rng.integers(2**32)))
    check(env.observation_space.contains(obs), seed, "reset observation outside the space", stats)
    for _ in range(int(rng.integers(1, 30))):
        a = np.float32(rng.uniform(-1.2, 1.2) if mode == "normalized" else rng.uniform(0.1, 0.4))
        state = env.get_state()
        twin.set_state(state)
        t0 = time.perf_counter()
        obs, reward, terminated, truncated, info = env.step(a)
        dt = time.perf_counter() - t0
        stats["steps"] += 1
        if dt > stats["slowest"][0]:
            stats["slowest"] = (dt, seed, info["integrator_steps"], info["failure"])
        obs2, reward2, *_ = twin.step(a)
        check(env.observation_space.contains(obs), seed, "observation outside the space", stats)
        check(bool(np.isfinite(float(reward))), seed, "non-finite reward", stats)
        check(obs.tobytes() == obs2.tobytes() and reward == reward2, seed, "restored replay differs", stats)
        if info["failure"]:
            stats["failures"][info["failure"]] += 1
        if terminated or truncated:
            twin.set_state(env.get_state())
            break


def check(ok: bool, seed: int, what: str, stats: dict[str, Any]) -> None:
    if not ok:
        stats["violations"].append((seed, what))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0, help="first case seed (cases are seed, seed+1, ...)")
    args = ap.parse_args(argv)
    stats: dict[str, Any] = {
        "steps": 0,
        "refused": 0,
        "failures": Counter(),
        "violations": [],
        "slowest": (0.0, None, 0.0, None),
    }
    end = time.monotonic() + 60.0 * args.minutes
    cases = 0
    while time.monotonic() < end:
        seed = args.seed + cases
        try:
            run_case(seed, stats)
        except Exception as e:  # anything escaping is a violation, not a crash of the run
            stats["violations"].append((seed, f"{type(e).__name__}: {e}"))
        cases += 1
    dt, seed, steps, failure = stats["slowest"]
    print(f"cases: {cases} ({stats['refused']} refused by validation), steps: {stats['steps']}")
    print("failures by reason: " + (", ".join(f"{k} {v}" for k, v in sorted(stats["failures"].items())) or "none"))
    print(f"slowest hop: {dt * 1e3:.1f} ms (case seed {seed}, {steps:.0f} integrator steps, failure {failure})")
    print(f"violations: {len(stats['violations'])}")
    for seed, what in stats["violations"][:20]:
        print(f"  case seed {seed}: {what}")
    return 1 if stats["violations"] else 0


if __name__ == "__main__":
    sys.exit(main())
