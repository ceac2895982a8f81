"""Tracking score, `score --baseline` and `compare`: verdicts, the paired test, exit codes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import bench
from hopper_env import PLANT_VERSION, PneumaticHopperEnv
from hopper_env.bench import compare, harness
from hopper_env.bench.cli import main

REPO = Path(__file__).resolve().parents[2]
WORSE = (
    "from hopper_env import baselines\n_b = baselines.make('paper_1d')\ndef policy(obs):\n    return _b(obs) + 0.02\n"
)
EQUAL = "from hopper_env import baselines\npolicy = baselines.make('paper_1d')\n"


@pytest.fixture(scope="module")
def baseline(paper_1d_run: Path) -> Path:
    return paper_1d_run


@pytest.fixture()
def ctrl(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "ci_worse_ctrl.py").write_text(WORSE)
    (tmp_path / "ci_equal_ctrl.py").write_text(EQUAL)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def row(err: float, failure: str = "") -> dict[str, Any]:
    return {
        "target_height": 0.5,
        "apex_height": 0.5 + err,
        "error": err,
        "target_speed": 0.0,
        "speed": 0.0,
        "failure": failure,
    }


# --- tracking score -------------------------------------------------------------------


def test_tracking_score_charges_every_lost_hop() -> None:
    # 6 scheduled hops, 1 skipped: 5 scored. Two flown, then a fall on the 4th hop:
    # the fall's hop and the two never flown are lost.
    rows = [row(0.3), row(0.01), row(-0.02), row(0.0, "bottom_out")]
    m = harness.compute_metrics(rows, skip=1, total_hops=6)
    assert m["hops_scored"] == 2 and m["hops_lost"] == 3
    assert m["mean_abs_error_cm"] == pytest.approx(1.5)
    assert m["tracking_score_cm"] == pytest.approx((1.0 + 2.0 + 3 * harness.LOST_HOP_CAP_CM) / 5)
    # Nothing lost: the tracking score is the mean absolute error, to the bit.
    ok = harness.compute_metrics([row(0.3), row(0.01), row(-0.02)], skip=1, total_hops=3)
    assert ok["hops_lost"] == 0 and ok["tracking_score_cm"] == ok["mean_abs_error_cm"]
    # A fall inside the skipped hops loses every scored hop.
    early = harness.compute_metrics([row(0.0, "slip")], skip=2, total_hops=6)
    assert early["hops_lost"] == 4 and early["tracking_score_cm"] == pytest.approx(harness.LOST_HOP_CAP_CM)


def test_a_flown_hop_never_costs_more_than_a_lost_one() -> None:
    # Issue 22 case 9: a 2.5 m target on a valid scenario; `fixed` flies every hop with
    # errors near 2 m, each capped at the lost-hop charge, so it cannot rank below a
    # policy that falls at once (which scores exactly the charge).
    sc = json.loads((REPO / "configs" / "vertical_short.json").read_text())
    sc["profile"] = [{"hops": 30, "y_d": 2.5, "xdot_d": 0.0}]
    flew = harness.run_episode(sc, "fixed", 0).metrics
    assert flew["falls"] == 0 and flew["max_abs_error_cm"] > harness.LOST_HOP_CAP_CM
    assert flew["tracking_score_cm"] <= harness.LOST_HOP_CAP_CM
    fell_at_once = harness.compute_metrics([row(0.0, "fall")], skip=0, total_hops=30)
    assert fell_at_once["tracking_score_cm"] == pytest.approx(harness.LOST_HOP_CAP_CM)


def test_a_run_that_falls_ranks_below_one_that_survives(ctrl: Path) -> None:
    # The paper's law for 8 hops, then a setting that bottoms out.
    (ctrl / "ci_late_fall.py").write_text(
        "from hopper_env import baselines\n"
        "class Late:\n"
        "    def __init__(self):\n        self.b, self.n = baselines.make('paper_1d'), 0\n"
        "    def reset(self):\n        self.n = 0\n"
        "    def __call__(self, obs):\n        self.n += 1\n        return self.b(obs) if self.n <= 8 else 0.15\n"
    )
    fell = harness.run_episode("vertical_short", "ci_late_fall:Late", 0).metrics
    flew = harness.run_episode("vertical_short", "ci_worse_ctrl:policy", 0).metrics
    assert fell["falls"] == 1 and fell["hops_lost"] > 0 and flew["falls"] == 0
    assert fell["tracking_score_cm"] > fell["mean_abs_error_cm"]
    assert fell["tracking_score_cm"] > flew["tracking_score_cm"]
    assert fell["tracking_score_cm"] >= harness.LOST_HOP_CAP_CM * fell["hops_lost"] / 17


@pytest.mark.parametrize("scenario", ["vertical_noisy", "vertical_mismatch"])
def test_the_cap_exceeds_every_flown_error(scenario: str) -> None:
    # The scenarios with the largest flown errors, over the whole leg-setting range.
    worst = 0.0
    for a in np.linspace(0.15, 0.285, 10):
        env = PneumaticHopperEnv(scenario=scenario)
        env.reset(seed=0)
        while True:
            _, _, term, trunc, info = env.step(float(a))
            if info["failure"]:
                break
            worst = max(worst, abs(info["error"]) * 100)
            if term or trunc:
                break
    assert 20.0 < worst < harness.LOST_HOP_CAP_CM


# --- score --baseline -----------------------------------------------------------------


def test_an_equal_controller_passes(baseline: Path, ctrl: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["score", "--policy", "ci_equal_ctrl:policy", "--baseline", str(baseline), "--workers", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("PASS vertical_short: tracking score 1.4681 -> 1.4681 cm, change +0.0000 cm")
    assert "over 3 seeds" in out[0] and out[-1].startswith("PASS: ci_equal_ctrl:policy against baseline")


def test_a_worse_controller_fails(baseline: Path, ctrl: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        [
            "score",
            "--policy",
            "ci_worse_ctrl:policy",
            "--baseline",
            str(baseline / "summary.json"),
            "--seeds",
            "0,2",
            "--workers",
            "1",
        ]
    )
    out = capsys.readouterr().out.splitlines()
    assert rc == 1
    assert out[0].startswith("FAIL vertical_short: tracking score 1.4681 -> 2.6757 cm, change +1.2075 cm")
    assert "2/2 cells worse" in out[0]
    # A tolerance wider than the change lets it pass.
    assert (
        main(
            [
                "score",
                "--policy",
                "ci_worse_ctrl:policy",
                "--baseline",
                str(baseline),
                "--tol-abs-cm",
                "1.3",
                "--workers",
                "1",
            ]
        )
        == 0
    )


def test_both_gates_must_pass(baseline: Path, ctrl: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Equal to the baseline, but above a fixed limit of 1 cm.
    rc = main(
        [
            "score",
            "--policy",
            "ci_equal_ctrl:policy",
            "--baseline",
            str(baseline),
            "--max-abs-error-cm",
            "1.0",
            "--workers",
            "1",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 1
    assert "FAIL: ci_equal_ctrl:policy on vertical_short seeds 0,1,2: mean abs error 1.468 cm (limit 1.0 cm)" in out
    assert "PASS vertical_short: tracking score" in out


def _edited(baseline: Path, tmp_path: Path, **fields: Any) -> Path:
    data = json.loads((baseline / "summary.json").read_text())
    for r in data["runs"]:
        r.update(fields)
    p = tmp_path / "edited.json"
    p.write_text(json.dumps(data))
    return p


def test_another_plant_is_a_usage_error(baseline: Path, tmp_path: Path) -> None:
    p = bench(
        "score", "--policy", "paper_1d", "--baseline", str(_edited(baseline, tmp_path, plant_version=PLANT_VERSION + 7))
    )
    assert p.returncode == 2, p.stdout + p.stderr
    (line,) = p.stderr.strip().splitlines()
    assert f"plant_version {PLANT_VERSION + 7}" in line and f"this hopper_env has {PLANT_VERSION}" in line


def test_another_scenario_is_a_usage_error(baseline: Path, tmp_path: Path) -> None:
    p = bench(
        "score",
        "--policy",
        "paper_1d",
        "--baseline",
        str(_edited(baseline, tmp_path, scenario_hash="0123456789abcdef")),
    )
    assert p.returncode == 2
    (line,) = p.stderr.strip().splitlines()
    assert "scenario 'vertical_short' differs" in line and "0123456789abcdef" in line
    # A scenario file under the same name but with other targets: both hashes named.
    sc = json.loads((REPO / "configs" / "vertical_short.json").read_text())
    sc["profile"][1]["y_d"] = 0.52
    (tmp_path / "vs.json").write_text(json.dumps(sc))
    q = bench("score", "--policy", "paper_1d", "--baseline", str(baseline), "--scenario", str(tmp_path / "vs.json"))
    assert q.returncode == 2
    want = json.loads((baseline / "summary.json").read_text())["runs"][0]["scenario_hash"]
    assert want in q.stderr and q.stderr.count("scenario_hash") == 1 and "here has" in q.stderr


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--seeds", "7"], "has no run of vertical_short seed(s) 7"),
        (["--scenario", "vertical"], "has no runs of scenario 'vertical'"),
        (["--tol-rel", "-1"], "--tol-rel"),
        (["--alpha", "1.5"], "--alpha"),
        (["--baseline-policy", "oracle"], "no runs of policy 'oracle'"),
    ],
)
def test_baseline_usage_errors_exit_2(
    baseline: Path, extra: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["score", "--policy", "paper_1d", "--baseline", str(baseline), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_score_needs_a_gate(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["score", "--scenario", "vertical_short", "--policy", "paper_1d"]) == 2
    assert "--max-abs-error-cm, --baseline or both" in capsys.readouterr().err


def test_a_summary_without_plant_version_is_refused(baseline: Path, tmp_path: Path) -> None:
    data = json.loads((baseline / "summary.json").read_text())
    for r in data["runs"]:
        del r["plant_version"]
    (tmp_path / "old.json").write_text(json.dumps(data))
    with pytest.raises(harness.HarnessError, match="records no plant_version"):
        compare.compare_runs(compare.load_run(tmp_path / "old.json"), compare.load_run(baseline))


# --- the paired test over seeds ---------------------------------------------------------


def records(scores: dict[int, float], policy: str = "p", scenario: str = "s") -> list[dict[str, Any]]:
    return [
        {
            "scenario": scenario,
            "scenario_hash": "h",
            "policy": policy,
            "seed": s,
            "plant_version": PLANT_VERSION,
            "metrics": {"tracking_score_cm": v, "hops_lost": 0},
        }
        for s, v in scores.items()
    ]


def judge(base: dict[int, float], cur: dict[int, float], **kw: Any) -> compare.Comparison:
    return compare.compare_runs(compare.Run("A", records(base)), compare.Run("B", records(cur)), **kw)


def test_a_consistent_rise_within_each_cells_tolerance_fails_the_paired_test() -> None:
    base = {s: 2.0 + 0.01 * s for s in range(6)}
    comp = judge(base, {s: v + 0.08 + 0.001 * s for s, v in base.items()})
    (sc,) = comp.scenarios
    assert not sc.failed_cells  # each +0.08 cm is within 0.05 cm + 5 % of ~2 cm
    assert sc.p_value is not None and sc.p_value < 0.05 and not comp.ok
    assert "paired Wilcoxon signed-rank over 6 seeds" in (sc.test_failure() or "")


def test_the_paired_test_needs_enough_seeds_and_a_rise_that_matters() -> None:
    assert compare.min_seeds(0.05) == 5 and compare.min_seeds(0.01) == 7
    few = judge({s: 2.0 for s in range(4)}, {s: 2.08 for s in range(4)})
    assert few.scenarios[0].p_value is None and "needs 5" in few.scenarios[0].test_note and few.ok
    tiny = judge({s: 2.0 + 0.1 * s for s in range(8)}, {s: 2.01 + 0.1 * s + 1e-4 * s for s in range(8)})
    assert tiny.scenarios[0].p_value is not None and tiny.scenarios[0].p_value < 0.05 and tiny.ok
    mixed = judge({s: 2.0 for s in range(8)}, {s: 2.0 + (0.08 if s % 2 else -0.08) for s in range(8)})
    assert mixed.scenarios[0].p_value is not None and mixed.scenarios[0].p_value > 0.3 and mixed.ok


def test_each_cells_tolerance_is_absolute_plus_relative() -> None:
    comp = judge({0: 10.0, 1: 1.0}, {0: 10.5, 1: 1.5}, tol_abs_cm=0.05, tol_rel=0.05)
    c0, c1 = comp.scenarios[0].cells
    assert c0.allowed_cm == pytest.approx(0.55) and c0.ok
    assert c1.allowed_cm == pytest.approx(0.10) and not c1.ok and not comp.ok


# --- compare A B ------------------------------------------------------------------------


def test_compare_prints_and_writes_the_same_comparison(
    baseline: Path, ctrl: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    worse = tmp_path / "worse"
    assert (
        main(
            [
                "run",
                "--scenario",
                "vertical_short",
                "--policy",
                "ci_worse_ctrl:policy",
                "--seeds",
                "0-2",
                "--out",
                str(worse),
                "--quiet",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["compare", str(baseline), str(baseline)]) == 0
    assert capsys.readouterr().out.startswith("PASS vertical_short: tracking score 1.4681 -> 1.4681 cm")
    out = tmp_path / "cmp"
    assert main(["compare", str(baseline), str(worse), "--out", str(out)]) == 1
    printed = capsys.readouterr().out
    assert printed.startswith("FAIL vertical_short: tracking score 1.4681 -> 2.6757 cm, change +1.2075 cm")
    md = (out / "comparison.md").read_text()
    assert "FAIL" in md and "| ❌ | vertical_short | 3 | 1.4681 | 2.6757 | +1.2075 |" in md
    data = json.loads((out / "comparison.json").read_text())
    assert data["ok"] is False and len(data["comparison"]["cells"]) == 3
    assert data["comparison"]["scenarios"][0]["interval"]["kind"] == "range of paired per-seed differences"
    assert (out / "comparison.png").read_bytes()[:4] == b"\x89PNG"


def test_compare_pairs_by_policy_when_runs_hold_several(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = records({0: 1.0, 1: 1.0}, "x") + records({0: 3.0, 1: 3.0}, "y")
    b = records({0: 1.0, 1: 1.0}, "x") + records({0: 4.0, 1: 4.0}, "y") + records({0: 1.0}, "z")
    (tmp_path / "a.json").write_text(json.dumps({"runs": a}))
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "one").mkdir()
    (tmp_path / "b" / "one" / "summary.json").write_text(json.dumps({"runs": b}))
    assert main(["compare", str(tmp_path / "a.json"), str(tmp_path / "b")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("PASS s [x]") and out[1].startswith("FAIL s [y]: tracking score 3.0000 -> 4.0000")
    assert any(ln.startswith("not compared: s z seed 0 only in") for ln in out)
    assert main(["compare", str(tmp_path / "a.json"), str(tmp_path / "b"), "--policy-a", "x", "--policy-b", "z"]) == 0


def test_compare_of_unrelated_files_is_a_usage_error(tmp_path: Path) -> None:
    (tmp_path / "a.json").write_text(json.dumps({"runs": records({0: 1.0}, scenario="s1")}))
    (tmp_path / "b.json").write_text(json.dumps({"runs": records({0: 1.0}, scenario="s2")}))
    (tmp_path / "bad.json").write_text('{"no": 1}')
    p = bench("compare", str(tmp_path / "a.json"), str(tmp_path / "b.json"))
    assert p.returncode == 2 and "no scenario x seed cell in common" in p.stderr
    q = bench("compare", str(tmp_path / "a.json"), str(tmp_path / "bad.json"))
    assert q.returncode == 2 and "not a hopper-bench summary" in q.stderr and "Traceback" not in q.stderr
