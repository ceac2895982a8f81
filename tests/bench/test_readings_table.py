"""The readings tables of ``hopper-bench reproduce`` (bench/readings.py) and its file list."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import pytest

from hopper_env.bench import readings
from hopper_env.bench.cli import main
from hopper_env.bench.commands.common import MANAGED_FILES
from hopper_env.bench.engine import run_many
from hopper_env.bench.episode import RunResult
from hopper_env.bench.paper import READINGS_FILES


def _run(policy: str, scenario: str, abs_cm: float, fell: str | None = None, plant: Any = None) -> RunResult:
    m = {
        "mean_abs_error_cm": abs_cm,
        "mean_rel_error_pct": abs_cm * 2,
        "falls": int(fell is not None),
        "failure": fell,
        "hops": 40 if fell else 150,
        "hops_scored": 35 if fell else 145,
    }
    return RunResult(scenario, "h", policy, 0, [], 5, m, model_plant=plant)


TINY = dict(
    rows=("paper_1d", "paper_1d_fixed_point"),
    scenarios=("lateral_050",),
    plant_policies=("paper_1d",),
    readings=("gauge",),
    bases=("lateral_050",),
)


def test_tables_carry_the_runs_numbers_and_the_papers_figure() -> None:
    nominal = [_run("paper_1d", "lateral_050", 2.25), _run("paper_1d_fixed_point", "lateral_050", 0.75, "slip")]
    plant = [_run("paper_1d", "lateral_050_gauge", 1.125, plant={"p_0": 501e3})]
    t = readings.build(nominal, plant, **TINY)  # type: ignore[arg-type]
    assert [(r["policy"], r["mean_abs_error_cm"], r["paper_abs_cm"]) for r in t["readings"]] == [
        ("paper_1d", 2.25, 0.21),
        ("paper_1d_fixed_point", 0.75, None),
    ]
    assert t["readings"][1]["failure_hop"] == 40
    assert [(r["plant_reading"], r["scenario"], r["mean_abs_error_cm"]) for r in t["plant_readings"]] == [
        ("nominal", "lateral_050", 2.25),
        ("gauge", "lateral_050_gauge", 1.125),
    ]
    md = readings.readings_md(t)
    assert "| `paper_1d` | literal Eq. 4 | 2.25 | 4.50 | 0 | 0.21 |" in md
    assert "| `paper_1d_fixed_point` | fixed point | 0.75 | 1.50 | slip at hop 40 | – |" in md
    assert "| `gauge`: P_0 read as gauge" in md and "| 1.12 | 2.25 | 0 |" in md
    rows = list(csv.DictReader(io.StringIO(readings.readings_csv(t))))
    assert len(rows) == 4 and rows[0]["paper_abs_cm"] == "0.21" and rows[1]["failure_hop"] == "40"
    assert (
        json.loads(readings.readings_json(t, {"plant_version": 2}))["plant_readings"][1]["mean_abs_error_cm"] == 1.125
    )


def test_a_missing_run_or_an_overridden_nominal_plant_is_refused() -> None:
    nominal = [_run("paper_1d", "lateral_050", 2.0)]
    with pytest.raises(KeyError, match="paper_1d_fixed_point on lateral_050"):
        readings.build(nominal, [], **TINY)  # type: ignore[arg-type]
    bad = [_run("paper_1d", "lateral_050", 2.0, plant={"p_0": 5e5}), _run("paper_1d_fixed_point", "lateral_050", 1)]
    with pytest.raises(ValueError, match="overrides the plant"):
        readings.build(bad, [_run("paper_1d", "lateral_050_gauge", 1.0)], **TINY)  # type: ignore[arg-type]


def test_a_real_short_run_goes_into_the_table_unchanged() -> None:
    res = run_many([("vertical_short", "paper_1d", 0)], workers=1, progress=False)
    t = readings.build(
        res, [], rows=("paper_1d",), scenarios=("vertical_short",), plant_policies=(), readings=(), bases=()
    )
    (rec,) = t["readings"]
    assert rec["mean_abs_error_cm"] == res[0].metrics["mean_abs_error_cm"] > 0
    assert rec["paper_abs_cm"] is None


def test_plant_jobs_name_the_configs_scenarios() -> None:
    root = Path(__file__).resolve().parents[2] / "configs"
    for sc, _, _ in readings.plant_jobs():
        assert (root / f"{sc}.json").is_file(), sc


def test_reproduce_writes_and_manages_the_new_files(tmp_path: Path) -> None:
    assert set(READINGS_FILES) <= MANAGED_FILES
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--quiet"]) == 0
    for name in (*READINGS_FILES, "table_iv.md", "summary.json"):
        assert (out / name).is_file(), name
    summary = {
        (r["policy"], r["scenario"]): r["metrics"] for r in json.loads((out / "summary.json").read_text())["runs"]
    }
    data = json.loads((out / "readings.json").read_text())
    rec = next(r for r in data["readings"] if r["policy"] == "paper_1d" and r["scenario"] == "lateral_050")
    assert rec["mean_abs_error_cm"] == summary[("paper_1d", "lateral_050")]["mean_abs_error_cm"]
    gauge = [r for r in data["plant_readings"] if r["scenario"] == "lateral_050_gauge" and r["policy"] == "paper_1d"]
    assert len(gauge) == 1 and gauge[0]["model_knows_plant"] is True
    assert (out / "csv" / "lateral_050_gauge__paper_1d__seed0.csv").is_file()
    assert "paper_1d: eigenvalues at 400 kPa" in (out / "stability.md").read_text()
    why = (out / "table_iv.md").read_text().split("## Why our Table IV differs")[1]
    assert f"`paper_1d` scores {rec['mean_abs_error_cm']:.2f} / " in why
    # A second run replaces the output: the new files count as the harness's own.
    assert main(["reproduce", "--out", str(out), "--quiet"]) == 0
