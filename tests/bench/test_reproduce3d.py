"""``hopper-bench reproduce --3d`` (bench/paper3d.py): every baseline on every 3-D
scenario, and the planar special case in closed loop, into one managed directory."""

from __future__ import annotations

import json
import re
from pathlib import Path

from hopper_env.bench import paper3d
from hopper_env.bench.cli import main
from hopper_env.bench.commands.common import MANAGED_FILES


def test_reproduce_3d_writes_the_table_and_the_twins_agree_at_tight_tolerances(tmp_path: Path) -> None:
    out = tmp_path / "paper3d"
    assert main(["reproduce", "--3d", "--out", str(out), "--quiet", "--workers", "2"]) == 0
    assert set(paper3d.FILES_3D) <= MANAGED_FILES
    for name in paper3d.FILES_3D:
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    cells = {(r["scenario"], r["policy"]) for r in summary["runs"]}
    for sc in paper3d.SCENARIOS_3D:
        for p in paper3d.POLICIES_3D:
            assert (sc, p) in cells
    table = (out / "table3d.md").read_text()
    # The twins' tight columns (2nd and 4th): every baseline within 1e-9 m of the planar plant.
    section = table.split("## The planar special case, closed loop", 1)[1]
    for line in section.splitlines():
        if line.startswith("| `"):
            gaps = [float(g) for g in re.findall(r"([0-9.]+e[-+][0-9]+) m", line)]
            assert len(gaps) == 4, line
            assert gaps[1] <= 1e-9 and gaps[3] <= 1e-9, line
    # The oracle, an upper bound, falls nowhere on the 3-D plant.
    assert not [r for r in summary["runs"] if r["policy"] == "oracle" and r["metrics"]["falls"]]
    # A second run replaces only what the first wrote.
    (out / "mine.txt").write_text("user file")
    assert main(["reproduce", "--3d", "--out", str(out), "--quiet"]) == 2


def test_run_score_and_sweep_take_a_3d_scenario(tmp_path: Path) -> None:
    assert (
        main(["run", "--scenario", "side_step_3d", "--policy", "exact_td_1d", "--out", str(tmp_path / "r"), "--quiet"])
        == 0
    )
    run = json.loads((tmp_path / "r" / "summary.json").read_text())["runs"][0]
    assert run["scenario"] == "side_step_3d" and run["metrics"]["falls"] == 0
    assert main(["score", "--scenario", "turn_3d", "--policy", "oracle", "--max-abs-error-cm", "0.01"]) == 0
    assert main(["score", "--scenario", "turn_3d", "--policy", "paper_1d", "--max-abs-error-cm", "0.5"]) == 1
    sweep = {
        "format": "hopper_env.sweep/1",
        "name": "t3",
        "seeds": "0-1",
        "mode": "one_at_a_time",
        "policies": ["paper_1d"],
        "axes": [{"path": "plant.m_s", "scale": True, "values": [0.9, 1.1]}],
        "grids": [{"name": "turn", "scenarios": ["turn_3d"]}],
    }
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(sweep))
    assert main(["sweep", str(path), "--out", str(tmp_path / "s"), "--quiet"]) == 0
    cells = (tmp_path / "s" / "cells.jsonl").read_text().splitlines()
    assert len(cells) == 6  # the nominal plant and two variants, two seeds each
