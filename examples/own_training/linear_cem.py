"""Your own training loop on plain Gymnasium, no RL library (docs/harness.md, Your own
training code): the cross-entropy method over a linear policy a = tanh(w . z + b) on the
observations z that ``hopper_env.wrappers.for_training`` normalises, in the normalized
action mode on `random_targets`; then scored by the harness as ``linear_cem:policy``.

    python examples/own_training/linear_cem.py [--iterations 30] [--out linear_policy.json]

Needs only the default install.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
from typing import Any

import gymnasium as gym
import numpy as np
from report import finish

import hopper_env
from hopper_env.wrappers import for_training, normalize

TRAIN_SEEDS = range(100, 104)  # never the scored 0-99
POLICY_FILE = os.environ.get("LINEAR_POLICY", "linear_policy.json")

PACKAGES = ("numpy", "gymnasium")


class LinearPolicy:
    """a = tanh(w . z + b), z the observation normalised with frozen statistics."""

    action_mode = "normalized"
    env_version = 1
    train_seeds = frozenset(TRAIN_SEEDS)

    def __init__(self, w: Any, b: float, mean: Any, var: Any) -> None:
        self.w, self.b = np.asarray(w, dtype=np.float64), float(b)
        self.stats = type("Stats", (), {"mean": np.asarray(mean), "var": np.asarray(var)})

    def __call__(self, obs: Any) -> float:
        return float(np.tanh(self.w @ normalize(obs, self.stats) + self.b))


def episode_return(env: gym.Env[Any, Any], theta: Any, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(np.array([np.tanh(theta[:-1] @ obs + theta[-1])], dtype=np.float32))
        total, done = total + float(r), term or trunc
    return total


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=30, help="CEM iterations (30)")
    ap.add_argument("--population", type=int, default=24, help="candidates per iteration (24)")
    ap.add_argument("--out", default=POLICY_FILE, help="the policy's weights (linear_policy.json)")
    ap.add_argument("--eval-seeds", type=int, default=10, help="score on seeds 0..N-1 (10)")
    ap.add_argument("--md", help="also write the result as Markdown to this file")
    args = ap.parse_args(argv)

    env = for_training(gym.make(hopper_env.ENV_ID_V1, scenario="random_targets", action_mode="normalized"))
    rng = np.random.default_rng(0)
    dim = env.observation_space.shape[0] + 1
    mu, sigma = np.zeros(dim), np.full(dim, 0.5)
    for it in range(args.iterations):
        cands = mu + sigma * rng.standard_normal((args.population, dim))
        seed = TRAIN_SEEDS[it % len(TRAIN_SEEDS)]
        returns = np.array([episode_return(env, c, seed) for c in cands])
        elite = cands[np.argsort(returns)[-max(2, args.population // 5) :]]
        mu, sigma = elite.mean(axis=0), elite.std(axis=0) + 0.02
    rms = env.get_wrapper_attr("obs_rms")
    doc = {"w": mu[:-1].tolist(), "b": float(mu[-1]), "mean": rms.mean.tolist(), "var": rms.var.tolist()}
    with open(args.out, "w") as f:
        json.dump(doc, f)

    os.environ["LINEAR_POLICY"] = args.out
    from hopper_env.bench.referee import run_episode

    scores = [
        run_episode("random_targets", "linear_cem:policy", s).metrics["tracking_score_cm"]
        for s in range(args.eval_seeds)
    ]
    line = (
        f"CEM, {args.iterations} x {args.population} episodes: tracking score {statistics.mean(scores):.3f} cm "
        f"on random_targets seeds 0-{args.eval_seeds - 1}; wrote {args.out}"
    )
    finish(
        "linear_cem.py",
        "Your own training loop: the cross-entropy method over a linear policy",
        line,
        scores,
        PACKAGES,
        args.md,
        argv,
    )


def __getattr__(name: str) -> Any:
    # ``--policy linear_cem:policy``: the weights the script wrote, read when asked for.
    if name != "policy":
        raise AttributeError(name)
    with open(os.environ.get("LINEAR_POLICY", "linear_policy.json")) as f:
        return LinearPolicy(**json.load(f))


if __name__ == "__main__":
    main()
