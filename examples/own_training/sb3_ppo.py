"""Your own SB3 training code on hopper_env, from scratch (docs/harness.md, Your own
training code): PPO in the normalized action mode on `random_targets`, in the vector
environment ``hopper-bench train`` uses, exported as a numpy-only actor and scored by
the harness on held-out seeds.

    python examples/own_training/sb3_ppo.py [--timesteps 100000] [--out ppo_actor.npz]

Needs the rl extra (``pip install 'hopper_env[rl]'``).
"""

from __future__ import annotations

import argparse
import statistics

import torch
from report import finish
from stable_baselines3 import PPO

from hopper_env import learned, sb3
from hopper_env.bench.referee import run_episode
from hopper_env.wrappers import TRAIN_GAMMA

PACKAGES = ("stable-baselines3", "torch", "numpy", "gymnasium")
SEED, N_ENVS = 100, 8  # training seeds 100-107: never the scored 0-99


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=100_000, help="hops to learn from (100000)")
    ap.add_argument("--out", default="ppo_actor.npz", help="the exported actor (ppo_actor.npz)")
    ap.add_argument("--eval-seeds", type=int, default=10, help="score on seeds 0..N-1 (10)")
    ap.add_argument("--md", help="also write the result as Markdown to this file")
    args = ap.parse_args(argv)

    # One torch thread, as hopper-bench train (--torch-threads 1): the network is small,
    # and torch's default of a thread per core contends with the env and other processes.
    torch.set_num_threads(1)
    # The recipe: train's vector env (normalised observations, reward x 100), gamma 0.5.
    venv = sb3.training_vec_env(["random_targets"], N_ENVS, SEED, action_mode="normalized", env_version=1)
    model = PPO("MlpPolicy", venv, gamma=TRAIN_GAMMA, n_steps=256, batch_size=256, seed=SEED, device="cpu")
    model.learn(total_timesteps=args.timesteps)
    seeds = {"train_seeds": list(range(SEED, SEED + N_ENVS))}
    sb3.export_actor(model, args.out, learned.EnvSpec("normalized", 1), venv, extra=seeds)

    scores = [
        run_episode("random_targets", f"learned:{args.out}", s).metrics["tracking_score_cm"]
        for s in range(args.eval_seeds)
    ]
    line = (
        f"PPO, {args.timesteps} hops: tracking score {statistics.mean(scores):.3f} cm on random_targets "
        f"seeds 0-{args.eval_seeds - 1}; wrote {args.out}"
    )
    finish("sb3_ppo.py", "Your own SB3 training code: PPO from scratch", line, scores, PACKAGES, args.md, argv)


if __name__ == "__main__":
    main()
