"""Reports of score and compare: JUnit XML structure, JSON, GitHub annotations and job
summary, and the CI examples running the same command as scripts/check.sh."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from hopper_env import PLANT_VERSION
from hopper_env.bench import compare, reports
from hopper_env.bench.cli import main

REPO = Path(__file__).resolve().parents[2]
WORSE = (
    "from hopper_env import baselines\n_b = baselines.make('paper_1d')\ndef policy(obs):\n    return _b(obs) + 0.02\n"
)


@pytest.fixture(scope="module")
def baseline(paper_1d_run: Path) -> Path:
    return paper_1d_run / "summary.json"


@pytest.fixture()
def worse(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    (tmp_path / "rep_worse_ctrl.py").write_text(WORSE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "rep_worse_ctrl:policy"


def check_junit(path: Path) -> tuple[int, int]:
    """Counts declared on <testsuites> and each <testsuite> agree with the elements."""
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites"
    cases = failures = 0
    for ts in root:
        assert ts.tag == "testsuite" and ts.get("name")
        tcs = ts.findall("testcase")
        assert all(child.tag in ("failure", "system-out") for tc in tcs for child in tc)
        fails = [tc for tc in tcs if tc.find("failure") is not None]
        assert int(ts.get("tests", "-1")) == len(tcs) and int(ts.get("failures", "-1")) == len(fails)
        assert ts.get("errors") == "0" and ts.get("skipped") == "0"
        for tc in tcs:
            assert tc.get("classname") and tc.get("name")
        cases += len(tcs)
        failures += len(fails)
    assert int(root.get("tests", "-1")) == cases and int(root.get("failures", "-1")) == failures
    return cases, failures


def test_junit_has_one_testcase_per_cell_and_the_numbers_of_each_failure(
    baseline: Path, worse: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.xml"
    assert (
        main(
            [
                "score",
                "--policy",
                worse,
                "--baseline",
                str(baseline),
                "--max-abs-error-cm",
                "2.0",
                "--junit",
                str(bad),
                "--workers",
                "1",
            ]
        )
        == 1
    )
    assert check_junit(bad) == (3, 3)
    tc = ET.parse(bad).getroot().find("testsuite/testcase")
    assert tc is not None and tc.get("name") == "seed 0"
    text = tc.findtext("failure") or ""
    # Both gates' failures, with their numbers.
    assert "mean abs error 2.6757 cm exceeds the limit 2.0 cm" in text
    assert "tracking score 1.4681 -> 2.6757 cm (+1.2075 cm, allowed +0.1234 cm)" in text
    good = tmp_path / "good.xml"
    assert (
        main(["score", "--policy", "paper_1d", "--baseline", str(baseline), "--junit", str(good), "--workers", "1"])
        == 0
    )
    assert check_junit(good) == (3, 0)
    only_limit = tmp_path / "limit.xml"
    assert (
        main(
            [
                "score",
                "--scenario",
                "vertical_short",
                "--policy",
                "paper_1d",
                "--seeds",
                "0,1",
                "--max-abs-error-cm",
                "3",
                "--junit",
                str(only_limit),
                "--workers",
                "1",
            ]
        )
        == 0
    )
    assert check_junit(only_limit) == (2, 0)
    capsys.readouterr()


def test_junit_carries_the_paired_test_as_its_own_testcase(tmp_path: Path) -> None:
    def recs(d: float) -> list[dict[str, object]]:
        return [
            {
                "scenario": "s",
                "scenario_hash": "h",
                "policy": "p",
                "seed": s,
                "plant_version": PLANT_VERSION,
                "metrics": {"tracking_score_cm": 2.0 + 0.01 * s + d * (1 + 0.01 * s)},
            }
            for s in range(6)
        ]

    comp = compare.compare_runs(compare.Run("A", recs(0.0)), compare.Run("B", recs(0.08)))
    path = tmp_path / "j.xml"
    path.write_text(reports.junit_xml(reports.comparison_cases(comp)))
    assert check_junit(path) == (7, 1)
    names = [tc.get("name") for tc in ET.parse(path).getroot().iter("testcase")]
    assert names[-1] == "paired Wilcoxon over 6 seeds"


def test_json_report_of_score_and_compare(
    baseline: Path, worse: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.json"
    assert main(["score", "--policy", worse, "--baseline", str(baseline), "--json", str(out), "--workers", "1"]) == 1
    data = json.loads(out.read_text())
    assert data["command"] == "score" and data["ok"] is False
    comp = data["comparison"]
    assert comp["metric"] == "tracking_score_cm" and comp["settings"]["min_seeds_for_test"] == 5
    assert [c["seed"] for c in comp["cells"]] == [0, 1, 2]
    assert all(c["change_cm"] == pytest.approx(1.2075, abs=1e-4) and not c["ok"] for c in comp["cells"])
    assert len(data["cases"]) == 3 and all(not c["ok"] for c in data["cases"])
    out2 = tmp_path / "c.json"
    assert main(["compare", str(baseline), str(baseline), "--json", str(out2)]) == 0
    d2 = json.loads(out2.read_text())
    assert d2["command"] == "compare" and d2["ok"] is True and d2["comparison"]["scenarios"][0]["mean_change_cm"] == 0
    capsys.readouterr()


def test_github_annotations_and_job_summary(
    baseline: Path, worse: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    summary = tmp_path / "step_summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    assert main(["score", "--policy", worse, "--baseline", str(baseline), "--github", "--workers", "1"]) == 1
    lines = capsys.readouterr().out.splitlines()
    errors = [ln for ln in lines if ln.startswith("::error ")]
    assert len(errors) == 3
    assert re.fullmatch(
        r"::error title=hopper-bench vertical_short seed \d::tracking score 1\.4681 -> 2\.6757 cm .*", errors[0]
    )
    assert any(ln.startswith("::notice title=hopper-bench::FAIL vertical_short") for ln in lines)
    md = summary.read_text()
    assert md.startswith("earlier step\n## hopper-bench score rep_worse_ctrl:policy: FAIL")
    assert "| ❌ | vertical_short | 3 | 1.4681 | 2.6757 | +1.2075 |" in md and "### Failures" in md


def test_annotations_are_escaped() -> None:
    case = reports.Case("s", "a:b,c", ["50% worse\nsecond line"], "")
    (line,) = reports.github_annotations([case], []).splitlines()
    assert line == "::error title=hopper-bench s a%3Ab%2Cc::50%25 worse%0Asecond line"


def test_the_ci_examples_run_the_command_check_sh_runs() -> None:
    cmd = (
        "PYTHONPATH=examples/ci hopper-bench score --policy controller:policy "
        "--baseline examples/ci/baseline/summary.json --junit hopper-bench.xml --json hopper-bench.json"
    )
    check = (REPO / "scripts" / "check.sh").read_text()
    gh = (REPO / "examples" / "ci" / "github-actions.yml").read_text()
    gl = (REPO / "examples" / "ci" / "gitlab-ci.yml").read_text()
    assert f"run: {cmd} --github\n" in gh and f"- {cmd}\n" in gl
    assert f"{cmd} --github\n" in check
    assert "report_paths: hopper-bench.xml" in gh and "junit: hopper-bench.xml" in gl
    for text in (gh, gl):
        assert 'pip install ".[ci]"' in text


def test_the_shipped_baseline_passes_and_matches_this_plant(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.syspath_prepend(str(REPO / "examples" / "ci"))
    base = REPO / "examples" / "ci" / "baseline" / "summary.json"
    runs = json.loads(base.read_text())["runs"]
    assert {r["plant_version"] for r in runs} == {PLANT_VERSION}
    assert main(["score", "--policy", "controller:policy", "--baseline", str(base), "--workers", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [ln.split(":")[0] for ln in out[:2]] == ["PASS vertical_short", "PASS vertical_noisy"]
