"""The hopper-bench harness: metrics, files, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import bench
from hopper_env.bench import harness
from hopper_env.bench.cli import main


def test_metrics_follow_their_definitions() -> None:
    rows = [
        {"target_height": 0.5, "apex_height": 0.52, "error": 0.02, "target_speed": 0.0, "speed": 0.1, "failure": ""},
        {"target_height": 0.5, "apex_height": 0.49, "error": -0.01, "target_speed": 0.0, "speed": -0.1, "failure": ""},
        {"target_height": 0.6, "apex_height": 0.55, "error": -0.05, "target_speed": 0.0, "speed": 0.0, "failure": ""},
        {"target_height": 0.6, "apex_height": 0.605, "error": 0.005, "target_speed": 0.0, "speed": 0.0, "failure": ""},
        {"target_height": 0.6, "apex_height": 0.601, "error": 0.001, "target_speed": 0.0, "speed": 0.0, "failure": ""},
        {"target_height": 0.6, "apex_height": 0.6, "error": 0.0, "target_speed": 0.0, "speed": 0.0, "failure": ""},
    ]
    m = harness.compute_metrics(rows, skip=1, total_hops=6)
    errs = [0.01, 0.05, 0.005, 0.001, 0.0]
    assert m["hops_scored"] == 5
    assert m["mean_abs_error_cm"] == pytest.approx(100 * sum(errs) / 5)
    assert m["mean_rel_error_pct"] == pytest.approx(100 * (0.01 / 0.5 + (0.05 + 0.005 + 0.001) / 0.6) / 5)
    assert m["max_abs_error_cm"] == pytest.approx(5.0)
    assert m["mean_abs_speed_error_mps"] == pytest.approx(0.02)
    # The target changes at hop index 2; within 1 cm from index 3 on for 3 hops.
    assert m["settle_hops"] == [2]
    assert m["completed"] and m["falls"] == 0


def test_run_writes_csv_and_summary(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                "--scenario",
                "vertical_short",
                "--policy",
                "paper_1d",
                "--seeds",
                "0,1",
                "--out",
                str(out),
                "--quiet",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert [r["seed"] for r in summary["runs"]] == [0, 1]
    rec = summary["runs"][0]
    for key in ("package_version", "git_commit", "scenario_hash", "seed", "metrics"):
        assert key in rec
    assert rec["metrics"]["hops"] == 20
    csv = (out / "csv" / "vertical_short__paper_1d__seed0.csv").read_text().splitlines()
    assert csv[0].startswith("hop,target_height,apex_height,error")
    assert len(csv) == 21
    assert not list(out.rglob("*.tmp"))


def test_custom_policy_from_module_callable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_ctrl.py").write_text("def policy(obs):\n    return 0.26\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    res = harness.run_episode("vertical_short", "my_ctrl:policy", 0)
    assert all(r["action"] == 0.26 for r in res.rows)


def test_score_gate_passes_and_fails_on_the_threshold() -> None:
    ok = bench("score", "--scenario", "vertical_short", "--policy", "oracle", "--max-abs-error-cm", "1.0")
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.startswith("PASS") and len(ok.stdout.strip().splitlines()) == 1
    bad = bench("score", "--scenario", "vertical_short", "--policy", "fixed", "--max-abs-error-cm", "0.01")
    assert bad.returncode == 1
    assert bad.stdout.startswith("FAIL")


@pytest.mark.parametrize(
    "args, needle",
    [
        (
            ["score", "--scenario", "vertical_short", "--policy", "nope", "--max-abs-error-cm", "1"],
            "unknown policy 'nope'",
        ),
        (["score", "--scenario", "nowhere", "--policy", "fixed", "--max-abs-error-cm", "1"], "unknown scenario"),
        (
            ["score", "--scenario", "vertical_short", "--policy", "no_such_module_xyz:f", "--max-abs-error-cm", "1"],
            "cannot import module",
        ),
        (
            ["score", "--scenario", "vertical_short", "--policy", "fixed", "--max-abs-error-cm", "-3"],
            "max-abs-error-cm",
        ),
        (["score", "--scenario", "vertical_short", "--policy", "fixed", "--max-abs-error-cm", "abc"], "invalid float"),
        (["run", "--scenario", "vertical_short", "--policy", "fixed", "--seeds", "x"], "seeds"),
    ],
)
def test_errors_are_one_line_with_exit_code_2(args: list[str], needle: str) -> None:
    p = bench(*args)
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "summary.json"
    harness.atomic_write(target, "old\n")

    with pytest.raises(TypeError):
        harness.atomic_write(target, 12345)  # type: ignore[arg-type]
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_the_example_controller_runs_through_the_harness() -> None:
    examples = Path(__file__).resolve().parents[2] / "python" / "examples"
    env = dict(__import__("os").environ, PYTHONPATH=str(examples))
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "hopper_env.bench.cli",
            "score",
            "--scenario",
            "vertical",
            "--policy",
            "apex_feedback:ApexFeedback",
            "--max-abs-error-cm",
            "5",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("PASS: apex_feedback:ApexFeedback on vertical")
