"""The harness under hostile policies and interrupted or concurrent writers (issue 8)."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import bench, one_line_exit_2, policy_module
from hopper_env.bench import cli, output, provenance
from hopper_env.bench.cli import main
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.referee import run_episode

ROOT = Path(__file__).resolve().parents[2]


SCORE = ("score", "--scenario", "vertical_short", "--max-abs-error-cm", "5")


# Issue 8, item 1: SystemExit and other BaseExceptions from a policy.


def test_policy_exiting_at_import_is_a_usage_error(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "exits_on_import", "import sys\nsys.exit(0)\ndef policy(obs):\n    return 0.27\n")
    one_line_exit_2(bench(*SCORE, "--policy", pol, path=tmp_path), "cannot import module 'exits_on_import'")


@pytest.mark.parametrize("exc", ["SystemExit(0)", "GeneratorExit()", "BaseException('odd')"])
def test_policy_raising_a_base_exception_is_a_usage_error(tmp_path: Path, exc: str) -> None:
    pol = policy_module(tmp_path, "raises_base", f"def policy(obs):\n    raise {exc}\n")
    one_line_exit_2(bench(*SCORE, "--policy", pol, path=tmp_path), "policy raises_base:policy failed at hop 0")


def test_run_with_an_exiting_policy_writes_nothing_and_exits_2(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "exits_in_call", "import sys\ndef policy(obs):\n    sys.exit(0)\n")
    out = tmp_path / "out"
    p = bench("run", "--scenario", "vertical_short", "--policy", pol, "--out", str(out), "--quiet", path=tmp_path)
    one_line_exit_2(p, "SystemExit")
    assert not out.exists()
    assert not [q.name for q in tmp_path.iterdir() if q.name.startswith(".out")]


def test_exiting_policy_in_a_pool_does_not_hang(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "exits_in_pool", "import sys\ndef policy(obs):\n    sys.exit(0)\n")
    p = bench(*SCORE, "--policy", pol, "--seeds", "0-1", "--workers", "2", path=tmp_path, timeout=60)
    one_line_exit_2(p, "SystemExit")


def test_a_dead_worker_process_does_not_hang_the_pool(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "kills_worker", "import os\ndef policy(obs):\n    os._exit(3)\n")
    p = bench(*SCORE, "--policy", pol, "--seeds", "0-1", "--workers", "2", path=tmp_path, timeout=60)
    one_line_exit_2(p, "process died without a result")


# Issue 8: --timeout-s per episode.


def test_a_hanging_policy_ends_at_the_timeout(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "hangs", "def policy(obs):\n    while True:\n        pass\n")
    for extra in ((), ("--seeds", "0-1", "--workers", "2")):
        p = bench(*SCORE, "--policy", pol, "--timeout-s", "1", *extra, path=tmp_path, timeout=60)
        one_line_exit_2(p, "did not finish the episode within 1.0 s")


def test_timeout_is_off_for_run_and_on_for_score() -> None:
    parser = cli.build_parser()
    run = parser.parse_args(["run", "--scenario", "vertical", "--policy", "fixed"])
    score = parser.parse_args(["score", "--scenario", "vertical", "--policy", "fixed", "--max-abs-error-cm", "1"])
    assert run.timeout_s is None
    assert score.timeout_s is not None and score.timeout_s >= 60
    for bad in ("0", "-1", "nan", "inf", "x"):
        p = bench("run", "--scenario", "vertical_short", "--policy", "fixed", "--timeout-s", bad)
        one_line_exit_2(p, "--timeout-s")


# Issue 8, item 15: only real numbers are settings.


@pytest.mark.parametrize("value", ['"0.27"', "True", "np.bool_(True)", "0.27j", "None", "np.array([0.27, 0.28])"])
def test_a_setting_that_is_not_a_real_number_is_rejected(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, value: str
) -> None:
    pol = policy_module(tmp_path, "odd_return", f"import numpy as np\ndef policy(obs):\n    return {value}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "odd_return", raising=False)
    with pytest.raises(HarnessError, match=r"policy odd_return:policy returned .* at hop 0; a policy returns a real"):
        run_episode("vertical_short", pol, 0)


@pytest.mark.parametrize(
    "value", ["0.27", "np.float32(0.27)", "np.float64(0.27)", "np.array([0.27])", "np.array(0.27)"]
)
def test_real_numbers_numpy_scalars_and_size_1_arrays_are_settings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, value: str
) -> None:
    pol = policy_module(tmp_path, "good_return", f"import numpy as np\ndef policy(obs):\n    return {value}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "good_return", raising=False)
    res = run_episode("vertical_short", pol, 0)
    expected = float(np.float32(0.27)) if "float32" in value else 0.27
    assert all(r["action"] == expected and type(r["action"]) is float for r in res.rows)


def test_an_integer_setting_is_a_real_number(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pol = policy_module(tmp_path, "int_return", "def policy(obs):\n    return 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    res = run_episode("vertical_short", pol, 0)
    assert res.rows[0]["action"] == 0.0 and res.rows[0]["action_applied"] > 0


# Issue 8, item 6: a run's output appears all at once.


def run(out: Path, seeds: str, policy: str = "paper_1d", scenario: str = "vertical_short") -> int:
    return main(["run", "--scenario", scenario, "--policy", policy, "--seeds", seeds, "--out", str(out), "--quiet"])


def test_a_new_run_replaces_the_old_output_as_a_whole(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert run(out, "0,1") == 0
    assert run(out, "2") == 0
    assert sorted(p.name for p in (out / "csv").iterdir()) == ["vertical_short__paper_1d__seed2.csv"]
    assert [r["seed"] for r in json.loads((out / "summary.json").read_text())["runs"]] == [2]
    # Nothing temporary survives: no temp file inside, no sibling directory or lock beside.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    hidden = [p for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]
    assert hidden == [out / output.MANIFEST]


def test_a_write_that_fails_half_way_leaves_the_old_output_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    assert run(out, "0,1") == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    calls = []
    real = output.rows_to_csv

    def failing(rows: Any) -> str:
        calls.append(1)
        if len(calls) == 2:
            raise OSError("disk full")
        return real(rows)

    monkeypatch.setattr(output, "rows_to_csv", failing)
    # Different results (paper_2d_theta_behind, another scenario hash would do too) for the same files.
    assert run(out, "0,1", policy="fixed") == 2
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_the_leftovers_of_a_killed_writer_are_recovered(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert run(out, "0") == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    # Killed while writing: a half-filled work directory beside the intact output.
    half = tmp_path / ".out.hopper-bench-new-999999"
    (half / "csv").mkdir(parents=True)
    (half / output.MANIFEST).write_text(output.manifest_header("run"))
    (half / "csv" / "vertical_short__paper_1d__seed5.csv").write_text("hop\n")
    with output.locked(out):
        assert not half.exists()
        assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    # Killed between the two renames of the fallback swap: the old output is put back.
    out.rename(tmp_path / ".out.hopper-bench-old-999999")
    (tmp_path / ".out.hopper-bench-new-999999").mkdir()
    (tmp_path / ".out.hopper-bench-new-999999" / output.MANIFEST).write_text(output.manifest_header("run"))
    with output.locked(out):
        assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_the_fallback_swap_without_an_exchange_publishes_whole(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(output, "_exchange", lambda a, b: False)
    out = tmp_path / "out"
    assert run(out, "0,1") == 0
    assert run(out, "2") == 0
    assert sorted(p.name for p in (out / "csv").iterdir()) == ["vertical_short__paper_1d__seed2.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_temp_files_of_an_older_killed_run_are_swept_away(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "csv").mkdir(parents=True)
    (out / "summary.json").write_text('{"runs": []}\n')  # written before manifests existed
    (out / ".summary.json.k2j3h4.tmp").write_text("{")
    (out / "csv" / ".vertical_short__fixed__seed0.csv.abc123.tmp").write_text("hop")
    assert run(out, "0") == 0
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == [
        output.MANIFEST,
        "csv",
        "csv/vertical_short__paper_1d__seed0.csv",
        "summary.json",
        "table.md",
    ]


def test_out_holding_foreign_files_is_refused_and_kept(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert run(out, "0") == 2
    assert "notes.txt" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


# Issue 8, item 7: the scenario name cannot choose the output path.


@pytest.mark.parametrize("name", ["../../escaped", "a/b", "..", "c:\\d"])
def test_the_scenario_name_is_sanitised_in_output_paths(tmp_path: Path, name: str) -> None:
    sc = json.loads((ROOT / "configs" / "vertical_short.json").read_text())
    sc["name"] = name
    path = tmp_path / "sc.json"
    path.write_text(json.dumps(sc))
    out = tmp_path / "deep" / "er" / "out"
    assert run(out, "0", scenario=str(path)) == 0
    files = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    csvs = [f for f in files if f.suffix == ".csv"]
    assert len(csvs) == 1 and csvs[0].parent == Path("deep/er/out/csv"), files
    assert csvs[0].name.endswith("__paper_1d__seed0.csv") and "/" not in csvs[0].name
    assert json.loads((out / "summary.json").read_text())["runs"][0]["scenario"] == name


# Issue 8, item 8: one writer an out directory.


def test_a_second_writer_is_refused_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with output.locked(out):  # this process is the first writer
        p = bench("run", "--scenario", "vertical_short", "--policy", "fixed", "--out", str(out), "--quiet")
        one_line_exit_2(p, f"pid {os.getpid()}")
        assert output.lock_path(out).read_text() == f"{os.getpid()}\n"
    assert not out.exists() and not output.lock_path(out).exists()


def test_a_stale_lock_of_a_dead_process_is_taken_over(tmp_path: Path) -> None:
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out = tmp_path / "out"
    output.lock_path(out).write_text(f"{dead.pid}\n")
    assert run(out, "0") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# Issue 8, item 9: result files get the umask's mode.


def test_result_files_have_the_umasks_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        out = tmp_path / "out"
        assert run(out, "0") == 0
        single = tmp_path / "single.txt"
        output.atomic_write(single, "x\n")
    finally:
        os.umask(old)
    for p in [*out.rglob("*"), single]:
        want = 0o755 if p.is_dir() else 0o644
        assert stat.S_IMODE(p.stat().st_mode) == want, p
    assert stat.S_IMODE(out.stat().st_mode) == 0o755


# Issue 8, item 10: strict JSON.


def test_a_run_with_nothing_scored_writes_strict_json(tmp_path: Path) -> None:
    pol = policy_module(tmp_path, "bottoms_out", "def policy(obs):\n    return 0.15\n")
    out = tmp_path / "out"
    p = bench("run", "--scenario", "vertical_short", "--policy", pol, "--out", str(out), "--quiet", path=tmp_path)
    assert p.returncode == 0, p.stderr

    def no_constants(c: str) -> None:
        raise AssertionError(f"non-standard JSON constant {c}")

    m = json.loads((out / "summary.json").read_text(), parse_constant=no_constants)["runs"][0]["metrics"]
    assert m["hops_scored"] == 0 and m["falls"] == 1
    for key in ("mean_abs_error_cm", "mean_rel_error_pct", "rms_error_cm", "max_abs_error_cm"):
        assert m[key] is None
    assert "no hop scored" in m["not_scored"] and "skip_hops" in m["not_scored"]
    # Issue 22, case 18: a fall before the scored hops fails the gate (exit 1), no usage error.
    p = bench(*SCORE, "--policy", pol, path=tmp_path)
    assert p.returncode == 1 and "FAIL" in p.stdout and "falls 1" in p.stdout, (p.returncode, p.stdout, p.stderr)


# Issue 8, item 11: the commit recorded is this project's, or none.


def git(cwd: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()


def test_git_commit_is_only_this_projects(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    other = tmp_path / "other"
    other.mkdir()
    git(other, "init", "-q")
    (other / "f").write_text("x")
    git(other, "add", "f")
    git(other, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    nowhere = tmp_path / "nowhere"
    nowhere.mkdir()
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    # Without a build commit: only a repository that is this project counts.
    assert provenance.git_commit(package_dir=other, cwd=other, build_commit=None) is None
    assert provenance.git_commit(package_dir=nowhere, cwd=nowhere, build_commit=None) is None
    # A build commit wins over any working directory.
    assert provenance.git_commit(package_dir=other, cwd=other, build_commit="a" * 40) == "a" * 40
    if (ROOT / ".git").exists():
        head = git(ROOT, "rev-parse", "HEAD")
        assert provenance.git_commit(package_dir=other, cwd=ROOT, build_commit=None) == head
        assert provenance.git_commit(package_dir=ROOT / "python" / "hopper_env", cwd=other, build_commit=None) == head


def test_the_build_records_its_commit() -> None:
    """The extension built from this checkout knows its commit (python/build.rs): HEAD
    or an ancestor of it (a commit made since the last build)."""
    from hopper_env import _core

    if not (ROOT / ".git").exists():
        assert _core.BUILD_COMMIT is None or len(_core.BUILD_COMMIT) == 40
        return
    commit = _core.BUILD_COMMIT
    assert commit is not None and len(commit) == 40 and int(commit, 16) >= 0
    ok = subprocess.run(["git", "merge-base", "--is-ancestor", commit, "HEAD"], cwd=ROOT).returncode == 0
    assert ok, f"BUILD_COMMIT {commit} is not in this checkout's history"
    assert provenance.git_commit() == commit
