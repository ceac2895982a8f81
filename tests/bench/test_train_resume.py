"""``hopper-bench train --resume`` (issue 24, item 8; docs/harness.md, Resuming a run):
a run stopped after a checkpoint and resumed ends with the bits of one never stopped,
for PPO and for the off-policy algorithms (their replay buffer and action noise); the
checkpoint is gone when the run ends; a checkpoint is never overwritten by a fresh run,
and a resume with other settings is refused in one line."""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from hopper_env.bench import checkpoint, output, train
from hopper_env.bench.cli import main

COMMON = ["--scenario", "vertical_short", "--n-envs", "2", "--eval-seeds", "90", "--quiet"]
RUNS = {
    # 128 steps x 2 envs a rollout: evaluations at 256, 512, 768, 1024 hops.
    "ppo": ["--algo", "ppo", "--timesteps", "1024", "--eval-every", "256", "--hyper", "n_steps=128"],
    "sac": ["--algo", "sac", "--action", "normalized", "--timesteps", "400", "--eval-every", "100"],
    "td3": ["--algo", "td3", "--action", "normalized", "--timesteps", "400", "--eval-every", "100"],
}
OFF_POLICY = ["--hyper", "learning_starts=60", "--hyper", "batch_size=32"]
#: train.json fields that record when and where, not what.
TIMING = ("wall_time_s", "eval_time_s", "steps_per_s", "machine", "resumed_at", "git_commit")


def _argv(algo: str, out: Path) -> list[str]:
    extra = OFF_POLICY if algo != "ppo" else ["--hyper", "batch_size=64"]
    return ["train", *RUNS[algo], *extra, *COMMON, "--out", str(out)]


def _interrupt_at_evaluation(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """Ctrl-C in the n-th evaluation: after the checkpoint of evaluation n - 1, with the
    process's state already moved past it."""
    real = train.evaluate
    calls = [0]

    def evaluate(*a: Any, **k: Any) -> Any:
        calls[0] += 1
        if calls[0] == n:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(train, "evaluate", evaluate)


def _scramble_global_generators() -> None:
    torch.manual_seed(12345)
    np.random.seed(54321)
    random.seed(999)


def _what(out: Path) -> tuple[dict[str, Any], list[list[str]], dict[str, np.ndarray]]:
    doc = json.loads((out / "train.json").read_text())
    for k in TIMING:
        doc.pop(k)
    rows = [line.split(",") for line in (out / "learning_curve.csv").read_text().splitlines()]
    curve = [r[:1] + r[2:] for r in rows]  # without wall_s
    with np.load(out / "actor.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "header"}
    return doc, curve, arrays


@pytest.mark.parametrize("algo", sorted(RUNS))
def test_a_stopped_run_resumed_ends_with_the_bits_of_one_never_stopped(
    algo: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(_argv(algo, whole)) == 0
    with monkeypatch.context() as m:
        _interrupt_at_evaluation(m, 3)
        assert main(_argv(algo, parts)) == 130
    assert "--resume" in capsys.readouterr().err
    assert (parts / checkpoint.FILE).is_file() and not (parts / "train.json").exists()
    _scramble_global_generators()
    assert main([*_argv(algo, parts), "--resume"]) == 0
    assert not (parts / checkpoint.FILE).exists()
    resumed = json.loads((parts / "train.json").read_text())["resumed_at"]
    assert resumed == [int(RUNS[algo][RUNS[algo].index("--eval-every") + 1]) * 2]
    a, b = _what(whole), _what(parts)
    assert a[0] == b[0]
    assert a[1] == b[1] and len(a[1]) == 5  # header + 4 evaluations
    assert a[2].keys() == b[2].keys()
    for k in a[2]:
        np.testing.assert_array_equal(a[2][k], b[2][k])


def test_a_checkpoint_is_neither_overwritten_nor_resumed_with_other_settings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    with monkeypatch.context() as m:
        _interrupt_at_evaluation(m, 2)
        assert main(_argv("ppo", out)) == 130
    saved = (out / checkpoint.FILE).read_bytes()
    capsys.readouterr()
    assert main(_argv("ppo", out)) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--resume" in err and checkpoint.FILE in err
    argv = _argv("ppo", out)
    argv[argv.index("1024")] = "2048"
    assert main([*argv, "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "timesteps=1024" in err and "not 2048" in err
    assert (out / checkpoint.FILE).read_bytes() == saved
    (out / checkpoint.FILE).write_bytes(b"not a zip")
    assert main([*_argv("ppo", out), "--resume"]) == 2
    assert "which hopper-bench did not write" in capsys.readouterr().err  # changed since: not ours
    output.record(out, checkpoint.FAMILY, checkpoint.FILE, b"not a zip")  # as if it had been
    assert main([*_argv("ppo", out), "--resume"]) == 2
    assert "not a readable checkpoint" in capsys.readouterr().err
