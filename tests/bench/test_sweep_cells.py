"""Sweep cells keyed by what they are (issue 22, cases 7 and 8; docs/harness.md, Sweeps)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from hopper_env.bench import sweep as sweep_mod
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.seeds import TooManySeeds, parse_seeds

BASE: dict[str, Any] = {"scenarios": ["vertical_short"], "policies": ["paper_1d"], "seeds": [0]}
HUGE_AXES = [
    {"path": p, "range": {"start": 0.5, "stop": 1.5, "num": 10_000}, "scale": True}
    for p in ("plant.m_s", "plant.m_u", "plant.mu_k")
]


# Case 8: the grid's size is counted before anything is expanded.


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"axes": HUGE_AXES}, "has up to 1000000000000 cells; at most 1000000"),
        ({"seeds": "0-50000000"}, "seeds has 50000001 seeds; a sweep has at most 1000000 cells"),
        ({"seeds": "0-100000000000"}, "seeds has 100000000001 seeds"),
        (
            {"mode": "one_at_a_time", "axes": HUGE_AXES[:2], "seeds": "0-99"},
            "has up to 2000100 cells; at most 1000000",
        ),
    ],
)
def test_a_grid_too_big_is_refused_before_it_is_built(change: dict[str, Any], needle: str) -> None:
    with pytest.raises(HarnessError, match=needle.replace("(", r"\(")):
        sweep_mod.parse({**BASE, **change})


def test_a_huge_grid_is_one_line_and_exit_2(tmp_path: Path) -> None:
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps({**BASE, "axes": HUGE_AXES, "seeds": "0-50000000"}))
    p = subprocess.run(
        [sys.executable, "-m", "hopper_env.bench.cli", "sweep", str(path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(os.environ),
    )
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "seeds has 50000001 seeds" in lines[0] and "Traceback" not in p.stderr
    assert not (tmp_path / "o").exists()


def test_seed_ranges_are_counted_before_they_are_listed() -> None:
    assert parse_seeds("0-2,7", limit=4) == [0, 1, 2, 7]
    with pytest.raises(TooManySeeds) as e:
        parse_seeds("0-2,5-10**11".replace("10**11", str(10**11)), limit=4)
    assert e.value.count == 3 + 10**11 - 4


# Case 7: no two scenarios merged, no malformed record trusted.


def test_two_scenarios_sharing_a_name_are_refused(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[2]
    sc = json.loads((root / "configs" / "vertical_short.json").read_text())
    (tmp_path / "a.json").write_text(json.dumps(sc))
    (tmp_path / "b.json").write_text(json.dumps({**sc, "skip_hops": 4}))
    for doc in (
        {**BASE, "scenarios": [str(tmp_path / "a.json"), str(tmp_path / "b.json")]},
        {"grids": [{**BASE, "name": "g", "scenarios": [str(tmp_path / "b.json")]}, {**BASE, "name": "h"}]},
    ):
        with pytest.raises(HarnessError, match="both named 'vertical_short'; rename one"):
            sweep_mod.parse(doc)
    # The same scenario twice (by name and by file) is one scenario.
    (tmp_path / "same.json").write_text(json.dumps(sc))
    grids = {"grids": [{**BASE, "name": "g"}, {**BASE, "name": "h", "scenarios": [str(tmp_path / "same.json")]}]}
    assert len(sweep_mod.parse(grids).cells) == 1


@pytest.mark.parametrize(
    "spoil",
    [
        lambda r: {**r, "metrics": {**r["metrics"], "falls": "none"}},
        lambda r: {**r, "metrics": {k: v for k, v in r["metrics"].items() if k != "tracking_score_cm"}},
        lambda r: {**r, "metrics": [1, 2]},
        lambda r: {**r, "coords": {"plant.m_s": 2.0}},
        lambda r: {**r, "metrics": {**r["metrics"], "tracking_score_cm": True}},
    ],
)
def test_resume_runs_a_malformed_record_again(tmp_path: Path, spoil: Any) -> None:
    from hopper_env.bench.cli import main

    path = tmp_path / "sweep.json"
    path.write_text(json.dumps({**BASE, "seeds": [0, 1]}))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    fresh = (out / "cells.jsonl").read_text()
    recs = [json.loads(ln) for ln in fresh.splitlines()]
    recs[1] = spoil(recs[1])
    (out / "cells.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    # Written by the sweep's own writer, so the directory stays its own.
    from hopper_env.bench import output

    output.record(out, "sweep", "cells.jsonl", (out / "cells.jsonl").read_bytes())
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--resume", "--workers", "1"]) == 0
    assert (out / "cells.jsonl").read_text() == fresh


def test_resume_never_keeps_a_cell_of_an_older_tuned_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hopper_env import PLANT_VERSION
    from hopper_env.bench.cli import main

    root = Path(__file__).resolve().parents[2]
    tuned = tmp_path / "t.json"
    doc = json.loads((root / "results" / "tuned" / "apex_feedback.json").read_text())
    tuned.write_text(json.dumps(doc))
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps({**BASE, "policies": [f"tuned:{tuned}"]}))
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--quiet", "--workers", "1"]
    assert main(argv) == 0
    first = json.loads((out / "cells.jsonl").read_text())
    assert first["plant_version"] == PLANT_VERSION and len(first["key"]) == 16
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 0
    assert "1 of 1 cells already" in capsys.readouterr().out
    # Same path, new content: the cell is another cell.
    name = next(iter(doc["parameters"]))
    doc["parameters"][name] *= 1.5
    tuned.write_text(json.dumps(doc))
    assert main([*argv, "--resume"]) == 0
    assert "0 of 1 cells already" in capsys.readouterr().out
    again = json.loads((out / "cells.jsonl").read_text())
    assert again["key"] != first["key"]


def test_a_variant_shared_by_two_grids_is_summarised_per_grid(tmp_path: Path) -> None:
    from hopper_env.bench.cli import main

    doc = {"grids": [{**BASE, "name": "a", "seeds": "0-2"}, {**BASE, "name": "b", "seeds": "0-5"}]}
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    cells = [json.loads(ln) for ln in (out / "cells.jsonl").read_text().splitlines()]
    assert [c["seed"] for c in cells] == [0, 1, 2, 3, 4, 5]  # the shared cells run once
    score = {c["seed"]: c["metrics"]["tracking_score_cm"] for c in cells}
    rows = json.loads((out / "summary.json").read_text())["rows"]
    # Over different seeds, each grid's row names its grid.
    assert [(r.get("grid"), r["seeds"]) for r in rows] == [("a", [0, 1, 2]), ("b", [0, 1, 2, 3, 4, 5])]
    assert rows[0]["tracking_score_cm"] == pytest.approx(sum(score[s] for s in range(3)) / 3, rel=1e-12)
    assert rows[1]["tracking_score_cm"] == pytest.approx(sum(score.values()) / 6, rel=1e-12)
