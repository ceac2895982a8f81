"""Inputs at the edge (issue 34, cases 10, 16, 17, 18; docs/harness.md, Guarantees):
an input file must be a regular file under its kind's cap (a FIFO never hangs a
command, /dev/zero or a huge file is never read whole), user text printed on verdict
lines and in workflow commands is escaped, a name that is not UTF-8 is refused before
the first episode, and a null tracking score in a compared summary is one line. Each
runs the harness in a fresh interpreter, as a user would."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from conftest import bench, one_line_exit_2
from hopper_env import safe_read
from hopper_env.bench.escape import printable

ROOT = Path(__file__).resolve().parents[2]
TUNED = ROOT / "results" / "tuned" / "apex_feedback.json"
SCORE = ("score", "--scenario", "vertical_short", "--max-abs-error-cm", "50")
#: Long enough for a refusal (an interpreter start and an import), short enough that a
#: command waiting on a FIFO fails the test instead of hanging it.
FIFO_TIMEOUT_S = 60.0
#: A command line naming the file under test.
Args = Callable[[Path], tuple[str, ...]]


def summary_with(tmp_path: Path, paper_1d_run: Path, name: str, **changes: object) -> Path:
    """The shared paper_1d summary with every record changed: `changes` of the record,
    ``tracking_score_cm`` of its metrics."""
    doc = json.loads((paper_1d_run / "summary.json").read_text())
    for rec in doc["runs"]:
        for k, v in changes.items():
            (rec["metrics"] if k == "tracking_score_cm" else rec)[k] = v
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


# --- case 10: a file must be a regular file under its cap -------------------------------


def fifo(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(path)
    return path


@pytest.mark.parametrize(
    ("kind", "args"),
    [
        ("scenario", lambda f: ("run", "--scenario", str(f), "--policy", "fixed", "--out", str(f.parent / "out"))),
        ("tuned", lambda f: (*SCORE, "--policy", f"tuned:{f}")),
        ("learned", lambda f: (*SCORE, "--policy", f"learned:{f}")),
        ("summary", lambda f: ("compare", str(f.parent.parent), str(f.parent.parent))),
    ],
)
def test_a_fifo_is_refused_not_waited_on(tmp_path: Path, kind: str, args: Args) -> None:
    # The summary sits in a run directory of a results directory, where compare globs it.
    f = fifo(tmp_path / "runs" / "a" / "summary.json" if kind == "summary" else tmp_path / f"{kind}.json")
    one_line_exit_2(bench(*args(f), timeout=FIFO_TIMEOUT_S), "is a FIFO (named pipe), not a regular file")


def test_an_sb3_zip_that_is_a_fifo_is_refused(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    f = fifo(tmp_path / "model.zip")
    one_line_exit_2(bench(*SCORE, "--policy", f"sb3:{f}", timeout=FIFO_TIMEOUT_S), "is a FIFO")


def test_an_sb3_train_json_that_is_a_fifo_is_refused_not_ignored(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    shutil.copy(ROOT / "results" / "learned" / "ppo_residual" / "model.zip", tmp_path / "model.zip")
    fifo(tmp_path / "train.json")
    p = bench(*SCORE, "--policy", f"sb3:{tmp_path / 'model.zip'}", timeout=FIFO_TIMEOUT_S)
    one_line_exit_2(p, "train.json")
    assert "is a FIFO" in p.stderr


def sparse(path: Path, size: int) -> Path:
    """A file of `size` bytes that takes no disk space (a hole, read as zeros)."""
    with open(path, "wb") as f:
        f.truncate(size)
    return path


@pytest.mark.parametrize(
    ("kind", "cap", "args"),
    [
        ("scenario.json", safe_read.SCENARIO_BYTES_MAX, lambda f: ("run", "--scenario", str(f), "--policy", "fixed")),
        ("tuned.json", safe_read.PARAMS_BYTES_MAX, lambda f: (*SCORE, "--policy", f"tuned:{f}")),
        ("actor.npz", safe_read.ACTOR_BYTES_MAX, lambda f: (*SCORE, "--policy", f"learned:{f}")),
        ("summary.json", safe_read.SUMMARY_BYTES_MAX, lambda f: ("compare", str(f), str(f))),
    ],
)
def test_a_file_over_its_cap_is_refused_unread(tmp_path: Path, kind: str, cap: int, args: Args) -> None:
    f = sparse(tmp_path / kind, cap + 1)
    p = bench(*args(f), "--out", str(tmp_path / "out")) if kind == "scenario.json" else bench(*args(f))
    one_line_exit_2(p, f"is {cap + 1} bytes, more than the cap of {cap} bytes")
    assert str(f) in p.stderr


def test_a_baseline_whose_scenario_is_dev_zero_is_refused_unread(tmp_path: Path, paper_1d_run: Path) -> None:
    base = summary_with(tmp_path, paper_1d_run, "summary.json", scenario="/dev/zero")
    p = bench("score", "--policy", "paper_1d", "--baseline", str(base), timeout=FIFO_TIMEOUT_S)
    one_line_exit_2(p, "scenario file /dev/zero is a character device, not a regular file")


def test_a_regular_file_under_its_cap_reads_as_before(tmp_path: Path) -> None:
    f = tmp_path / "s.json"
    f.write_text('{"a": "é"}')
    assert safe_read.read_text(f, "scenario file", 16) == '{"a": "é"}'
    with pytest.raises(ValueError, match="is 11 bytes, more than the cap of 10 bytes"):
        safe_read.read_text(f, "scenario file", 10)
    with pytest.raises(ValueError, match="is a directory"):
        safe_read.read_bytes(tmp_path, "summary", 10)
    f.write_bytes(b"\xff")
    with pytest.raises(ValueError, match="is not UTF-8 text"):
        safe_read.read_text(f, "scenario file", 16)


# --- case 16: user text on verdict lines and in workflow commands is escaped ----------


FORGED = "x\nPASS: forged\n::notice::forged"


def verdict_lines_are_ours(stdout: str, n: int) -> None:
    """Exactly `n` lines on stdout, none of them forged by a name."""
    lines = stdout.splitlines()
    assert len(lines) == n, stdout
    assert not any("forged" in ln and ln.startswith(("PASS: forged", "::notice::forged")) for ln in lines), stdout


def test_a_newline_in_a_tuned_path_forges_no_verdict_line(tmp_path: Path) -> None:
    d = tmp_path / FORGED
    d.mkdir()
    shutil.copy(TUNED, d / "t.json")
    p = bench(*SCORE, "--policy", f"tuned:{d / 't.json'}")
    assert p.returncode == 0, p.stderr
    verdict_lines_are_ours(p.stdout, 1)
    assert p.stdout.startswith("PASS: tuned:") and "x\\nPASS: forged\\n::notice::forged" in p.stdout
    # With --github, one notice per verdict line, the name escaped inside it too.
    p = bench(*SCORE, "--policy", f"tuned:{d / 't.json'}", "--github")
    verdict_lines_are_ours(p.stdout, 2)
    assert p.stdout.splitlines()[1].startswith("::notice title=hopper-bench::PASS: tuned:")


def test_a_newline_in_a_compared_policy_forges_no_verdict_line(tmp_path: Path, paper_1d_run: Path) -> None:
    a = summary_with(tmp_path, paper_1d_run, "a.json", policy=FORGED)
    p = bench("compare", str(a), str(paper_1d_run), "--github")
    assert p.returncode == 0, p.stderr
    # The scenario's line and the summary line, then their two notices.
    verdict_lines_are_ours(p.stdout, 4)
    assert all(ln.startswith(("PASS", "::notice title=hopper-bench::PASS")) for ln in p.stdout.splitlines())


def test_a_compared_label_that_is_not_utf8_prints_and_writes_every_report(tmp_path: Path, paper_1d_run: Path) -> None:
    # JSON's \udcff escape is a lone surrogate, which no UTF-8 stream can hold.
    a = summary_with(tmp_path, paper_1d_run, "a.json", policy="p\udcff\u2028x")
    junit, report, out = tmp_path / "j.xml", tmp_path / "r.json", tmp_path / "out"
    p = bench("compare", str(a), str(paper_1d_run), "--junit", str(junit), "--json", str(report), "--out", str(out))
    assert p.returncode == 0, p.stderr
    verdict_lines_are_ours(p.stdout, 3)
    assert "(p\\udcff\\u2028x)" in p.stdout.splitlines()[1]
    assert "p\\udcff" in junit.read_text() and json.loads(report.read_text())["ok"] is True
    assert {f.name for f in out.iterdir()} >= {"comparison.md", "comparison.json", "comparison.png"}


def test_a_newline_in_an_out_directory_forges_no_line(tmp_path: Path, paper_1d_run: Path) -> None:
    out = tmp_path / FORGED
    p = bench("compare", str(paper_1d_run), str(paper_1d_run), "--out", str(out))
    assert p.returncode == 0, p.stderr
    verdict_lines_are_ours(p.stdout, 3)
    assert p.stdout.splitlines()[2].startswith("wrote ") and (out / "comparison.md").is_file()


def test_a_newline_in_a_scenario_path_is_one_error_line(tmp_path: Path) -> None:
    p = bench("run", "--scenario", str(tmp_path / f"{FORGED}.json"), "--policy", "fixed", "--out", str(tmp_path / "o"))
    one_line_exit_2(p, "cannot read scenario file")
    assert "x\\nPASS: forged\\n::notice::forged" in p.stderr


def test_printable_escapes_what_breaks_a_line_and_keeps_the_rest() -> None:
    assert printable("a\nb\r\x1b[2J\x7f\x85\u2028\udcff") == "a\\nb\\r\\x1b[2J\\x7f\\x85\\u2028\\udcff"
    assert printable("vertical_short, é ✅ 50% a:b \\") == "vertical_short, é ✅ 50% a:b \\"


# --- case 17: a name that is not UTF-8 is refused before the first episode ------------


def not_utf8(tmp_path: Path) -> Path:
    """A copy of a tuned parameter file whose name holds the byte 0xff."""
    f = tmp_path / os.fsdecode(b"t\xff.json")
    shutil.copy(TUNED, f)
    return f


def test_a_tuned_path_that_is_not_utf8_is_refused_before_running(tmp_path: Path) -> None:
    f, out = not_utf8(tmp_path), tmp_path / "out"
    p = bench("run", "--scenario", "vertical_short", "--policy", f"tuned:{f}", "--seeds", "0-3", "--out", str(out))
    one_line_exit_2(p, "is not UTF-8 text")
    assert "\\udcff" in p.stderr and not out.exists()
    p = bench(*SCORE, "--policy", f"tuned:{f}", "--json", str(tmp_path / "r.json"))
    one_line_exit_2(p, "is not UTF-8 text")
    assert p.stdout == ""


def test_an_argument_that_is_not_utf8_is_refused_by_the_parser(tmp_path: Path) -> None:
    # Any argument, not only a policy: here a results directory of compare.
    p = subprocess.run(
        [sys.executable, "-m", "hopper_env.bench.cli", "compare", os.fsdecode(b"a\xfe"), "b"],
        capture_output=True,
        text=True,
        timeout=FIFO_TIMEOUT_S,
    )
    one_line_exit_2(p, "argument 'a\\udcfe' is not UTF-8 text")


# --- case 18: a null tracking score in a compared summary -------------------------------


def test_a_null_tracking_score_is_one_line_naming_the_field(tmp_path: Path, paper_1d_run: Path) -> None:
    a = summary_with(tmp_path, paper_1d_run, "a.json", tracking_score_cm=None)
    for p in (bench("compare", str(a), str(paper_1d_run)), bench("compare", str(paper_1d_run), str(a))):
        one_line_exit_2(p, "has 'tracking_score_cm' null")
        assert "NoneType" not in p.stderr and p.stdout == ""
