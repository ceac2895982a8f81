"""``hopper-bench train``: PPO, SAC or TD3 (stable-baselines3, the ``[rl]`` extra) on the
native vector env (bench/train.py; docs/harness.md, Learned controllers)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hopper_env import strict_json
from hopper_env.bench import checkpoint, train
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import locked


def main(args: argparse.Namespace) -> int:
    cfg = train.TrainConfig(**settings(args))
    train.check(cfg)
    try:
        # Locked and checked before any work, as every writer (docs/harness.md, Output files).
        with locked(Path(args.out), train.OWNER):
            if args.resume and not (Path(args.out) / checkpoint.FILE).exists():
                print(f"train: no checkpoint in {args.out}; training from the start", file=sys.stderr)
            doc = train.train(cfg, resume=args.resume)
    except KeyboardInterrupt:
        print(f"train: interrupted; the last checkpoint in {args.out} continues with --resume", file=sys.stderr)
        return 130
    if doc["resumed_at"]:
        print(f"resumed at hop {doc['resumed_at'][-1]} from {args.out}/{checkpoint.FILE}")
    kept = doc["eval_kept"]
    per = ", ".join(f"{k} {v:.3f}" for k, v in kept["per_scenario_cm"].items())
    print(
        f"{doc['algorithm']}: {doc['timesteps']} steps in {doc['wall_time_s']:.0f} s "
        f"({doc['steps_per_s']:.0f} steps/s); kept step {doc['kept']['timesteps']}: "
        f"eval tracking score {kept['mean_cm']:.4f} cm ({per}), falls {kept['falls']}"
    )
    print(f"wrote {args.out}: actor.npz, model.zip, train.json, learning_curve.csv, learning_curve.png")
    return 0


def settings(args: argparse.Namespace) -> dict[str, Any]:
    """The TrainConfig fields: a flag given on the command line, else the ``--config``
    file's value, else the built-in default (docs/harness.md, Hyperparameter files)."""
    from_file = train.load_config(args.config) if args.config else {}
    given = {
        "algo": args.algo,
        "scenarios": args.scenario,
        "timesteps": args.timesteps,
        "n_envs": args.n_envs,
        "action": args.action,
        "residual_scale": args.residual_scale,
        "reward_scale": args.reward_scale,
    }
    out: dict[str, Any] = {k: v for k, v in from_file.items() if k != "overrides"}
    out.update({k: v for k, v in given.items() if v is not None})
    out["overrides"] = {**from_file.get("overrides", {}), **hyperparameters(args.hyper or [])}
    timesteps = out.get("timesteps", train.DEFAULT_TIMESTEPS)
    out.update(
        seed=args.seed,
        out=Path(args.out),
        eval_every=args.eval_every or max(timesteps // 10, 1),
        eval_seeds=args.eval_seeds,
        eval_scenarios=args.eval_scenario,
        fall_penalty=args.fall_penalty,
        keep=args.keep,
        torch_threads=args.torch_threads,
        progress=not args.quiet,
        config=args.config,
    )
    return out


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
