"""``hopper-bench train``: PPO or SAC (stable-baselines3, the ``[rl]`` extra) on the
native vector env (bench/train.py; docs/harness.md, Learned controllers)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hopper_env import strict_json
from hopper_env.bench import train
from hopper_env.bench.errors import HarnessError


def main(args: argparse.Namespace) -> int:
    cfg = train.TrainConfig(
        algo=args.algo,
        scenarios=args.scenario or list(train.DEFAULT_SCENARIOS),
        timesteps=args.timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        out=Path(args.out),
        eval_every=args.eval_every or max(args.timesteps // 10, 1),
        eval_seeds=args.eval_seeds,
        eval_scenarios=args.eval_scenario,
        action=args.action,
        residual_scale=args.residual_scale,
        fall_penalty=args.fall_penalty,
        reward_scale=args.reward_scale,
        keep=args.keep,
        torch_threads=args.torch_threads,
        overrides=hyperparameters(args.hyper or []),
        progress=not args.quiet,
    )
    doc = train.train(cfg)
    kept = doc["eval_kept"]
    per = ", ".join(f"{k} {v:.3f}" for k, v in kept["per_scenario_cm"].items())
    print(
        f"{doc['algorithm']}: {doc['timesteps']} steps in {doc['wall_time_s']:.0f} s "
        f"({doc['steps_per_s']:.0f} steps/s); kept step {doc['kept']['timesteps']}: "
        f"eval tracking score {kept['mean_cm']:.4f} cm ({per}), falls {kept['falls']}"
    )
    print(f"wrote {args.out}: actor.npz, model.zip, train.json, learning_curve.csv, learning_curve.png")
    return 0


def hyperparameters(items: list[str]) -> dict[str, Any]:
    """``--hyper KEY=VALUE`` flags (VALUE a JSON value) as SB3 keyword arguments."""
    overrides: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise HarnessError(f"--hyper takes KEY=VALUE (a JSON value), got '{item}'")
        try:
            overrides[key] = strict_json.loads(value)
        except ValueError as e:
            raise HarnessError(f"--hyper {key}: '{value}' is not a strict JSON value ({e})") from None
    return overrides
