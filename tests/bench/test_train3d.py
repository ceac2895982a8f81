"""Training on the 3-D plant (docs/environment3d.md, Baselines on the 3-D plant): the
SB3 vector env flies 3-D scenarios on the 3-D vector environment, the exported actor
takes the 23-entry observation, the harness scores it there and refuses it on the planar
plant with one line, and the leaderboard's 3-D section takes it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hopper_env import learned
from hopper_env.bench import leaderboard3d as lb3d
from hopper_env.bench.cli import main

TINY = ["--timesteps", "300", "--n-envs", "2", "--eval-seeds", "90", "--eval-every", "256"]
TINY += ["--hyper", "n_steps=64", "--hyper", "batch_size=64", "--quiet", "--action", "normalized"]


def test_an_actor_trained_on_3d_scenarios_is_scored_on_the_3d_plant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ppo3d"
    assert main(["train", "--scenario", "turn_3d", "--scenario", "push_recovery_3d", *TINY, "--out", str(out)]) == 0
    actor = learned.load(out / "actor.npz")
    assert actor.obs_dim == 23 and actor.header["layer_sizes"][0] == 23
    doc = json.loads((out / "train.json").read_text())
    assert doc["scenarios"] == doc["eval_scenarios"] == ["turn_3d", "push_recovery_3d"]
    assert len(doc["obs_norm"]["mean"]) == 23
    spec = f"learned:{out / 'actor.npz'}"
    assert lb3d.runs_on_3d(spec)
    assert main(["score", "--scenario", "turn_3d", "--policy", spec, "--max-abs-error-cm", "100"]) == 0
    capsys.readouterr()
    assert main(["score", "--scenario", "vertical_short", "--policy", spec, "--max-abs-error-cm", "100"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "takes 23 observation entries" in err[0]


def test_planar_and_3d_scenarios_do_not_train_together(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["train", "--scenario", "turn_3d", "--scenario", "vertical_short", *TINY, "--out", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "planar and 3-D" in err[0], err
