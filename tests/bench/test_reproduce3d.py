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
