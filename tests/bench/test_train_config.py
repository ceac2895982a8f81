"""Hyperparameter files (configs/rl/, docs/harness.md, Hyperparameter files) and TD3
(issue 24, item 1): every shipped file is valid and gives a reason for each value, flags
given override it, a bad file is one line and exit 2, and a TD3 actor exports exactly."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from hopper_env import learned
from hopper_env.bench import train
from hopper_env.bench.cli import build_parser, main
from hopper_env.bench.commands.train import settings
from hopper_env.bench.policies import resolve_policy

CONFIGS = sorted((Path(__file__).resolve().parents[2] / "configs" / "rl").glob("*.json"))


def test_three_algorithms_in_two_action_modes_are_shipped() -> None:
    pairs = {(json.loads(p.read_text())["algo"], json.loads(p.read_text())["action"]) for p in CONFIGS}
    assert pairs == {(a, m) for a in ("ppo", "sac", "td3") for m in ("normalized", "residual")}


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_each_shipped_file_is_valid_and_says_why(path: Path) -> None:
    fields = train.load_config(path)
    cfg = train.TrainConfig(**fields)
    train.check(cfg)
    doc = json.loads(path.read_text())
    assert set(doc["why"]) >= {"timesteps", *doc["hyper"]}
    assert path.stem == f"{cfg.algo}_{cfg.action}"


def args_of(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(["train", "--out", "o", *argv])


def test_flags_given_override_the_file_and_the_file_overrides_the_defaults() -> None:
    cfg = CONFIGS[0]
    doc = json.loads(cfg.read_text())
    s = settings(args_of("--config", str(cfg)))
    assert s["algo"] == doc["algo"] and s["timesteps"] == doc["timesteps"] and s["overrides"] == doc["hyper"]
    s = settings(args_of("--config", str(cfg), "--timesteps", "512", "--hyper", "gamma=0.9"))
    assert s["timesteps"] == 512 and s["overrides"]["gamma"] == 0.9 and s["eval_every"] == 51
    assert settings(args_of())["overrides"] == {} and "algo" not in settings(args_of())
    # Every flag reaches the run (a dropped --seed trained on seed 100 instead).
    s = settings(args_of("--seed", "105", "--eval-seeds", "90,91", "--keep", "last", "--torch-threads", "2"))
    assert (s["seed"], s["eval_seeds"], s["keep"], s["torch_threads"]) == (105, [90, 91], "last", 2)
    # run_key is the zoo's (bench/zoo.py), never a flag of train.
    from_file = {"algo", "scenarios", "timesteps", "n_envs", "action", "residual_scale", "reward_scale"}
    assert set(s) | from_file | {"run_key"} == {f.name for f in dataclasses.fields(train.TrainConfig)}


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"color": 1}, "unknown key 'color'"),
        ({"format": "x"}, "field 'format'"),
        ({"why": {}}, "reason for 'timesteps'"),
        ({"hyper": {"gamma": 0.9}, "why": {"timesteps": "t"}}, "reason for 'gamma'"),
        ({"timesteps": 0}, "field 'timesteps'"),
        ({"timesteps": True}, "field 'timesteps'"),
    ],
)
def test_a_bad_file_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict[str, object], needle: str
) -> None:
    doc = {"format": train.CONFIG_FORMAT, "algo": "ppo", "action": "normalized", "timesteps": 10,
           "hyper": {}, "why": {"timesteps": "a test"}}  # fmt: skip
    path = tmp_path / "c.json"
    path.write_text(json.dumps({**doc, **change}))
    assert main(["train", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not (tmp_path / "o").exists()


def test_td3_trains_from_its_file_and_exports_its_exact_actor(tmp_path: Path) -> None:
    cfg = next(p for p in CONFIGS if p.stem == "td3_normalized")
    out = tmp_path / "td3"
    argv = ["train", "--config", str(cfg), "--scenario", "vertical_short", "--timesteps", "300", "--n-envs", "2"]
    argv += ["--eval-every", "300", "--eval-seeds", "90", "--hyper", "learning_starts=100", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "train.json").read_text())
    assert doc["algorithm"] == "TD3" and doc["config"] == str(cfg)
    assert doc["hyperparameters"]["action_noise_std"] == 0.1 and doc["hyperparameters"]["learning_starts"] == 100
    actor = learned.load(out / "actor.npz")
    model = resolve_policy(f"sb3:{out / 'model.zip'}")
    assert actor.action_mode == model.action_mode == "normalized"  # type: ignore[attr-defined]
    rng = np.random.default_rng(1)
    obs = rng.normal(0.3, 0.2, size=(200, 16)).astype(np.float32)
    np.testing.assert_allclose([actor(o) for o in obs], [model(o) for o in obs], rtol=0, atol=1e-6)
