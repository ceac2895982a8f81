"""Outputs own only what they wrote (issue 22, case 6; docs/harness.md, Output files):
the manifest, the token of the work directories, symlinks written through, and
``score --out`` / ``tune --out`` under the same rules before any work."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from conftest import bench
from conftest import one_line_exit_2 as refused
from hopper_env.bench import output, sweep_results, tune
from hopper_env.bench.commands.common import check_out, check_score_out
from hopper_env.bench.errors import HarnessError

ROOT = Path(__file__).resolve().parents[2]
RUN = ("run", "--scenario", "vertical_short", "--policy", "paper_1d", "--seeds", "0", "--quiet")
TINY_SWEEP = {"name": "tiny", "scenarios": ["vertical_short"], "policies": ["paper_1d"], "seeds": [0], "axes": []}


def tree(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_run_keeps_a_users_csv_and_table_in_out(tmp_path: Path) -> None:
    data = tmp_path / "data"
    (data / "csv").mkdir(parents=True)
    (data / "csv" / "lab_measurements.csv").write_text("t,y\n0,1\n")
    (data / "table.md").write_text("| my | table |\n")
    before = tree(data)
    refused(bench(*RUN, "--out", str(data)), "lab_measurements.csv")
    assert tree(data) == before
    # Only the user's table.md: known name, but no harness summary.json, no manifest.
    (data / "csv" / "lab_measurements.csv").unlink()
    refused(bench(*RUN, "--out", str(data)), "no manifest")
    assert (data / "table.md").read_text() == "| my | table |\n"


def test_a_file_added_or_changed_after_the_run_makes_out_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert bench(*RUN, "--out", str(out)).returncode == 0
    assert output.read_manifest(out) is not None
    check_out(out)  # its own output: overwritable
    mine = out / "csv" / "vertical_short__paper_1d__seed7.csv"  # a harness-like name the harness did not write
    mine.write_text("hop\n")
    with pytest.raises(HarnessError, match="seed7.csv"):
        check_out(out)
    mine.unlink()
    (out / "table.md").write_text("edited by hand\n")
    refused(bench(*RUN, "--out", str(out)), "table.md")
    assert (out / "table.md").read_text() == "edited by hand\n"


def test_sweep_keeps_a_users_cell_and_a_score_baseline(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps(TINY_SWEEP))
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    (out / "cells" / "mine.json").write_text("{}")
    refused(bench("sweep", str(sweep), "--out", str(out), "--quiet"), "cells/mine.json")
    assert (out / "cells" / "mine.json").read_text() == "{}"
    base = tmp_path / "baseline"
    score = ("score", "--scenario", "vertical_short", "--policy", "paper_1d", "--max-abs-error-cm", "50")
    assert bench(*score, "--out", str(base)).returncode == 0
    before = tree(base)
    refused(bench("sweep", str(sweep), "--out", str(base), "--quiet"), "output of hopper-bench score")
    refused(bench(*RUN, "--out", str(base)), "output of hopper-bench score")
    assert tree(base) == before
    assert bench(*score, "--out", str(base)).returncode == 0  # score replaces its own


def test_clean_up_touches_only_the_harness_work_directories(tmp_path: Path) -> None:
    results = tmp_path / "results"
    users = {".results.old-2023": "a", ".results.new-draft": "b", ".results.old-2024": "c", ".results.new-77": "d"}
    for name, text in users.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "notes.txt").write_text(text)
    # With `results` missing, a killed fallback swap is undone only from the harness's own directory.
    assert bench(*RUN, "--out", str(results)).returncode == 0
    for name, text in users.items():
        assert (tmp_path / name / "notes.txt").read_text() == text
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*users, "results"])
    assert "summary.json" in tree(results)


def test_out_as_a_symlink_writes_through_the_link(tmp_path: Path) -> None:
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    for _ in range(2):  # a first write and a replacement
        assert bench(*RUN, "--out", str(link)).returncode == 0
        assert link.is_symlink() and os.readlink(link) == str(target)
        assert "summary.json" in tree(target)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]


def test_score_out_is_locked_and_checked_before_any_episode(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    (tmp_path / "marking.py").write_text(f"def policy(obs):\n    open({str(marker)!r}, 'w').close()\n    return 0.27\n")
    argv = ("score", "--scenario", "vertical_short", "--policy", "marking:policy", "--max-abs-error-cm", "50")
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"mine": 1}\n')
    refused(bench(*argv, "--out", str(out), path=tmp_path), "no manifest")
    assert not marker.exists() and (out / "summary.json").read_text() == '{"mine": 1}\n'
    with output.locked(tmp_path / "free", check_score_out):  # this process writes it
        refused(bench(*argv, "--out", str(tmp_path / "free"), path=tmp_path), f"pid {os.getpid()}")
    assert not marker.exists()


def test_tune_out_is_checked_before_the_search(tmp_path: Path) -> None:
    (tmp_path / "p.csv").write_text("my,data\n")
    argv = ("tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100")
    p = bench(*argv, "--generations", "50", "--popsize", "8", "--quiet", "--out", str(tmp_path / "p.json"))
    refused(p, "p.csv")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["p.csv"]


def test_committed_results_written_before_manifests_stay_writable(tmp_path: Path) -> None:
    """A directory without a manifest is accepted when it holds its writer's key file
    and nothing but names its writer writes (docs/harness.md, Output files)."""
    for name, owner in (("paper", check_out), ("leaderboard", check_out), ("robustness", sweep_results.check_ours)):
        copy = tmp_path / name
        shutil.copytree(ROOT / "results" / name, copy)
        (copy / output.MANIFEST).unlink(missing_ok=True)
        owner(copy)
        (copy / "notes.txt").write_text("mine")
        with pytest.raises(HarnessError, match="notes.txt"):
            owner(copy)
    tuned = tmp_path / "tuned"
    shutil.copytree(ROOT / "results" / "tuned", tuned)
    tune.OWNER(tuned / "apex_feedback.json")
    (tuned / "apex_feedback.json").write_text("[]")
    with pytest.raises(HarnessError, match="apex_feedback.csv"):
        tune.OWNER(tuned / "apex_feedback.json")


def test_the_research_outputs_beside_reproduces_survive_its_rewrite(tmp_path: Path) -> None:
    """``results/paper/`` also holds research outputs (``PAPER_COMPANIONS``): a writer of
    the directory accepts them whatever they hold and carries them over unchanged, with
    or without a manifest; any other added file is still refused."""
    from hopper_env.bench.commands.common import PAPER_COMPANIONS

    assert "plant_sensitivity.md" in PAPER_COMPANIONS and "convergence.json" in PAPER_COMPANIONS
    out = tmp_path / "paper"
    files = {"summary.json": json.dumps({"runs": []}), "table_iv.md": "# t\n"}
    output.publish(out, files, check_out)
    (out / "plant_sensitivity.md").write_text("figures\n")
    check_out(out)  # manifest present, companion unlisted: accepted
    output.publish(out, {**files, "table_iv.md": "# t2\n"}, check_out)
    assert (out / "plant_sensitivity.md").read_text() == "figures\n"
    assert (out / "table_iv.md").read_text() == "# t2\n"
    (out / "plant_sensitivity.md").write_text("figures, rewritten\n")
    output.publish(out, files, check_out)
    assert (out / "plant_sensitivity.md").read_text() == "figures, rewritten\n"
    # Without a manifest (the committed results/): the same.
    (out / output.MANIFEST).unlink()
    check_out(out)
    (out / "notes.md").write_text("mine")
    with pytest.raises(HarnessError, match="notes.md"):
        check_out(out)


def test_every_committed_file_of_results_paper_is_reproduces_or_a_companion() -> None:
    """`hopper-bench reproduce` (the README's main command) refuses an ``--out`` holding
    a file it did not write: every file a research script adds to results/paper/ must be
    one of the kept companions (commands/common.py, PAPER_COMPANIONS)."""
    from hopper_env.bench.commands.common import PAPER_COMPANIONS
    from hopper_env.bench.output import MANIFEST, read_manifest

    out = Path(__file__).resolve().parents[2] / "results" / "paper"
    found = read_manifest(out)
    assert found is not None
    listed = found[1]
    strays = [
        p.relative_to(out).as_posix()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name != MANIFEST and p.relative_to(out).as_posix() not in listed
    ]
    assert [s for s in strays if s not in PAPER_COMPANIONS] == []
