"""``hopper-bench tune`` and ``--policy tuned:PATH`` (docs/harness.md, Tuned controllers)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from hopper_env import PneumaticHopperEnv, tuned
from hopper_env.bench.cli import main
from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.referee import run_episode


@pytest.fixture(scope="module")
def tuned_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tune") / "af.json"
    argv = ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100-101"]
    assert main([*argv, "--generations", "2", "--popsize", "4", "--quiet", "--out", str(out)]) == 0
    return out


def test_tune_writes_a_valid_parameter_file_and_curve(tuned_file: Path) -> None:
    doc = json.loads(tuned_file.read_text())
    assert doc["format"] == tuned.FILE_FORMAT
    assert doc["family"] == "apex_feedback"
    assert list(doc["parameters"]) == list(tuned.FAMILIES["apex_feedback"].params)
    assert doc["scenarios"] == ["vertical_short"] and doc["train_seeds"] == [100, 101]
    assert (doc["generations"], doc["popsize"], doc["cma_seed"]) == (2, 4, 1)
    assert len(doc["best_per_generation_cm"]) == 2
    assert doc["best_score_cm"] == min(doc["best_per_generation_cm"])
    assert doc["wall_time_s"] > 0 and doc["versions"]["cma"] and doc["versions"]["hopper_env"]
    with tuned_file.with_suffix(".csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["generation"]) for r in rows] == [1, 2]
    assert [float(r["best_cm"]) for r in rows] == doc["best_per_generation_cm"]
    assert tuned_file.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_tuned_file_runs_through_the_harness(tuned_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    spec = f"tuned:{tuned_file}"
    assert main(["run", "--scenario", "vertical_short", "--policy", spec, "--seeds", "0-1", "--out", str(out)]) == 0
    runs = json.loads((out / "summary.json").read_text())["runs"]
    assert [r["seed"] for r in runs] == [0, 1]
    assert all(r["metrics"]["clipped_actions"] == 0 and r["action_mode"] == "metres" for r in runs)


def _single_env_score(policy: tuned.TunedPolicy, seed: int) -> float:
    env = PneumaticHopperEnv(scenario="vertical_short")
    obs, _ = env.reset(seed=seed)
    policy.reset()
    rows = []
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        rows.append({**info, "failure": info["failure"] or ""})
        if term or trunc:
            break
    score: float = compute_metrics(rows, 3, total_hops=20)["tracking_score_cm"]
    return score


def test_the_tuned_score_is_the_harness_score_on_the_training_seeds(tuned_file: Path) -> None:
    # The vector rollout of tuning and one environment stepped by the loaded policy
    # give the same tracking score: the same law, the same bits.
    doc = json.loads(tuned_file.read_text())
    policy = tuned.load(tuned_file)
    scores = [_single_env_score(policy, seed) for seed in doc["train_seeds"]]
    assert scores == [doc["best_cells_cm"]["vertical_short"][str(s)] for s in doc["train_seeds"]]
    assert float(np.mean(scores)) == pytest.approx(doc["best_score_cm"], rel=1e-12)


def test_model_correction_tunes_and_scores_the_same_bits(tmp_path: Path) -> None:
    out = tmp_path / "mc.json"
    argv = ["tune", "--family", "model_correction", "--scenario", "vertical_short", "--train-seeds", "100,102"]
    assert main([*argv, "--generations", "1", "--popsize", "3", "--quiet", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["base"] == "exact_td_1d"
    policy = tuned.load(out)
    for seed in (100, 102):
        assert _single_env_score(policy, seed) == doc["best_cells_cm"]["vertical_short"][str(seed)]


def test_a_tuned_policy_is_never_scored_on_its_training_seeds(
    tuned_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        [
            "score",
            "--scenario",
            "vertical_short",
            "--policy",
            f"tuned:{tuned_file}",
            "--seeds",
            "101",
            "--max-abs-error-cm",
            "5",
        ]
    )
    assert code == 2
    assert "was tuned or trained on seed 101" in capsys.readouterr().err


@pytest.mark.parametrize("seeds", ["0-3", "99", "100,5"])
def test_tune_refuses_scored_seeds(seeds: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.json"
    argv = ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", seeds]
    assert main([*argv, "--generations", "1", "--popsize", "2", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--train-seeds must be >= 100" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_model_correction_with_zero_corrections_is_its_baseline() -> None:
    from hopper_env import baselines

    policy = tuned.TunedPolicy("model_correction", dict.fromkeys(tuned.FAMILIES["model_correction"].params, 0.0))
    base = baselines.make("exact_td_1d")
    a = run_episode("vertical_short", "exact_td_1d", 0).rows
    env = PneumaticHopperEnv(scenario="vertical_short")
    obs, _ = env.reset(seed=0)
    policy.reset()
    base.reset()
    for row in a:
        assert policy(obs) == base(obs) == row["action"]
        obs, *_ = env.step(row["action"])


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ("not json", "is not JSON"),
        ('{"format": "other"}', "field 'format' must be"),
        ('{"format": "hopper_env.tuned/1", "family": "apex_feedback", "train_seeds": []}', "field 'parameters'"),
        (
            '{"format": "hopper_env.tuned/1", "family": "nope", "parameters": {}, "train_seeds": []}',
            "unknown controller family 'nope'",
        ),
        (
            '{"format": "hopper_env.tuned/1", "family": "apex_feedback", "parameters": {"a": 0.27}, "train_seeds": []}',
            "missing: b, c, d, e",
        ),
    ],
)
def test_bad_tuned_files_are_one_line_errors(
    doc: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(doc)
    assert main(["run", "--scenario", "vertical_short", "--policy", f"tuned:{path}", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_tune_is_deterministic_for_a_cma_seed(tuned_file: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.json"
    argv = ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100-101"]
    assert main([*argv, "--generations", "2", "--popsize", "4", "--quiet", "--out", str(again)]) == 0
    a, b = json.loads(tuned_file.read_text()), json.loads(again.read_text())
    assert a["parameters"] == b["parameters"] and a["best_per_generation_cm"] == b["best_per_generation_cm"]
    assert tuned_file.with_suffix(".csv").read_text() == again.with_suffix(".csv").read_text()


def test_tune_out_must_be_a_json_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["tune", "--family", "model_correction", "--scenario", "vertical_short", "--train-seeds", "100"]
    assert main([*argv, "--generations", "1", "--popsize", "2", "--quiet", "--out", str(tmp_path / "p.txt")]) == 2
    assert "--out must name a .json file" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
