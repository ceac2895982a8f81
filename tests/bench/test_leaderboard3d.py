"""The leaderboard's 3-D section (bench/leaderboard3d.py; docs/harness.md, Leaderboard)."""

from __future__ import annotations

import json
from pathlib import Path

from hopper_env.bench.cli import main


def test_3d_scenarios_form_a_section_with_the_policies_that_run_there(tmp_path: Path) -> None:
    out = tmp_path / "board"
    argv = ["leaderboard", "--no-shipped", "--seeds", "0-4", "--workers", "1", "--quiet", "--out", str(out)]
    argv += ["--policy", "paper_1d", "--policy", "exact_td_1d", "--policy", "oracle_lookahead", "--policy", "oracle"]
    argv += ["--scenario", "vertical_short", "--scenario", "turn_3d", "--scenario", "push_recovery_3d"]
    assert main(argv) == 0
    doc = json.loads((out / "leaderboard.json").read_text())
    # The planar table has the planar scenario only; the section the 3-D ones.
    assert {c["scenario"] for c in doc["cells"]} == {"vertical_short"}
    sec = doc["section_3d"]
    assert sec["scenarios"] == ["turn_3d", "push_recovery_3d"]
    assert sec["not_on_3d"] == ["oracle_lookahead"]
    ranked = [(r["track"], r["rank"], r["policy"]) for r in sec["ranking"]]
    # The oracle reads the simulator: rank 1 of the privileged track, after the others.
    assert ranked[-1] == ("privileged", 1, "oracle")
    assert {p for t, _, p in ranked if t == "observation"} == {"exact_td_1d", "paper_1d"}
    assert all(len(c["seeds"]) == 5 and c["ci95_cm"][0] <= c["score_cm"] <= c["ci95_cm"][1] for c in sec["cells"])
    md = (out / "leaderboard.md").read_text()
    assert "## The 3-D plant" in md and "`oracle_lookahead`" in md.split("## The 3-D plant", 1)[1]
    summary = json.loads((out / "summary.json").read_text())
    assert {r["scenario"] for r in summary["runs"]} == {"vertical_short", "turn_3d", "push_recovery_3d"}


def test_a_board_of_3d_scenarios_only_is_refused_with_one_line(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    argv = ["leaderboard", "--no-shipped", "--policy", "fixed", "--seeds", "0-4", "--quiet"]
    code = main([*argv, "--scenario", "turn_3d", "--out", str(tmp_path / "b")])
    assert code == 2
    assert "needs a planar scenario" in capsys.readouterr().err


def test_a_tuned_file_made_on_3d_scenarios_is_in_the_section(tmp_path: Path) -> None:
    from hopper_env.bench import leaderboard3d as lb3d

    root = Path(__file__).resolve().parents[2]
    shipped = lb3d.shipped_policies_3d(root)
    assert sorted({s.split(":")[0] for s in shipped}) == ["learned", "tuned"] and all(
        lb3d.runs_on_3d(s) for s in shipped
    )
    assert not lb3d.runs_on_3d(f"tuned:{root / 'results/tuned/model_correction.json'}")
    assert not lb3d.runs_on_3d("tuned:does/not/exist.json")
    tuned = f"tuned:{root / 'results/tuned3d/model_correction_3d.json'}"
    out = tmp_path / "board"
    argv = ["leaderboard", "--no-shipped", "--seeds", "0-4", "--workers", "1", "--quiet", "--out", str(out)]
    argv += ["--policy", "exact_td_1d", "--policy", tuned, "--scenario", "vertical_short", "--scenario", "turn_3d"]
    assert main(argv) == 0
    sec = json.loads((out / "leaderboard.json").read_text())["section_3d"]
    assert {r["policy"] for r in sec["ranking"]} == {"exact_td_1d", tuned}
    # Its row says it is one tuning run, as on the planar board.
    section_md = (out / "leaderboard.md").read_text().split("## The 3-D plant", 1)[1]
    assert "`tuned:model_correction_3d (1 tuning run)`" in section_md
