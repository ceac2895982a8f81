"""Inputs validated at the edge (issue 22, cases 10-14, 16-18): every malformed file or
flag is one line and exit 2, never a traceback or exit 1; hostile cases run the
harness in a fresh interpreter, as a user would (docs/harness.md, Guarantees)."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import bench, one_line_exit_2
from hopper_env import PneumaticHopperEnv, learned, strict_json, tuned
from hopper_env._core import OBS_DIM
from hopper_env.bench import reports
from hopper_env.bench.compare import load_run
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.seeds import SEEDS_MAX, parse_seeds

ROOT = Path(__file__).resolve().parents[2]
ACTOR = ROOT / "results" / "learned" / "ppo_residual" / "actor.npz"
TUNED = ROOT / "results" / "tuned" / "apex_feedback.json"
SCORE = ("score", "--scenario", "vertical_short", "--max-abs-error-cm", "5")


def write(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


def baseline(tmp_path: Path, paper_1d_run: Path, **changes: Any) -> str:
    """The shared paper_1d baseline with its first record changed."""
    doc = json.loads((paper_1d_run / "summary.json").read_text())
    rec = doc["runs"][0]
    for k, v in changes.items():
        if k == "tracking_score_cm":
            rec["metrics"][k] = v
        else:
            rec[k] = v
    text = json.dumps(doc).replace('"__1e400__"', "1e400")
    return write(tmp_path / "summary.json", text)


# --- case 12: hostile input files -------------------------------------------------


def test_strict_json_refuses_what_would_overflow_recurse_or_mislead() -> None:
    for text, needle in [
        ("[" + "1" + "0" * 400 + "]", "out of range"),
        ('{"v": 1e400}', "float range"),
        ("[" * 100_000 + "]" * 100_000, "nested"),
        ("[" * 70 + "]" * 70, "nested"),
        ('{"a": 1, "a": 2}', "duplicate"),
        ("[NaN]", "NaN"),
    ]:
        with pytest.raises(ValueError, match=needle):
            strict_json.loads(text)
    assert strict_json.loads('{"s": [18446744073709551615, -1.5e300]}') == {"s": [2**64 - 1, -1.5e300]}
    assert not strict_json.is_finite_number(10**400) and not strict_json.is_finite_number(True)


@pytest.mark.parametrize(
    ("values", "needle"),
    [("[1" + "0" * 400 + "]", "out of range"), ("[1e400]", "float range")],
)
def test_a_sweep_value_out_of_range_is_one_line(tmp_path: Path, values: str, needle: str) -> None:
    text = (
        '{"format": "hopper_env.sweep/1", "name": "s", "seeds": "0", "policies": ["fixed"], '
        f'"axes": [{{"path": "plant.m_s", "values": {values}}}], '
        '"grids": [{"name": "g", "scenarios": ["vertical_short"]}]}'
    )
    p = bench("sweep", write(tmp_path / "s.json", text), "--out", str(tmp_path / "out"))
    one_line_exit_2(p, needle)


def test_a_sweep_file_nested_100000_deep_is_one_line(tmp_path: Path) -> None:
    p = bench("sweep", write(tmp_path / "s.json", "[" * 100_000 + "]" * 100_000), "--out", str(tmp_path / "o"))
    one_line_exit_2(p, "nested more than")


@pytest.mark.parametrize("seed", ["__1e400__", -1, True, 2**64])
def test_a_baseline_seed_out_of_range_is_one_line(tmp_path: Path, paper_1d_run: Path, seed: Any) -> None:
    base = baseline(tmp_path, paper_1d_run, seed=seed)
    needle = {"__1e400__": "out of the float range", 2**64: "is out of range"}.get(seed, "'seed' must be an integer in")
    one_line_exit_2(bench("score", "--policy", "paper_1d", "--baseline", base), needle)
    one_line_exit_2(bench("compare", base, str(paper_1d_run)), needle)


def test_a_tuned_parameter_of_10_400_is_one_line(tmp_path: Path) -> None:
    doc = json.loads(TUNED.read_text())
    text = json.dumps({**doc, "parameters": {**doc["parameters"], "a": "__a__"}}).replace('"__a__"', "1" + "0" * 400)
    p = bench(*SCORE, "--policy", f"tuned:{write(tmp_path / 't.json', text)}")
    one_line_exit_2(p, "out of range")
    # Built in Python, the same number is a ValueError, not an OverflowError.
    with pytest.raises(ValueError, match="finite number"):
        tuned.TunedPolicy(doc["family"], {**doc["parameters"], "a": 10**400}, [100])


def test_a_learned_file_that_is_not_a_zip_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "actor.npz"
    bad.write_bytes(b"\x93NUMPY not a zip at all")
    p = bench(*SCORE, "--policy", f"learned:{bad}")
    one_line_exit_2(p, "not a zip archive")


@pytest.mark.parametrize("seeds", ["0-100000000000", "0-18446744073709551616", "1" + "0" * 5000, "-1"])
def test_huge_or_negative_seed_ranges_are_one_line(seeds: str) -> None:
    p = bench(*SCORE, "--policy", "paper_1d", "--seeds", seeds)
    one_line_exit_2(p, "seeds must be integers in [0, 2^64 - 1]")


def test_seed_ranges_are_counted_before_they_are_expanded() -> None:
    assert parse_seeds(f"0-{SEEDS_MAX - 1}") == list(range(SEEDS_MAX))
    with pytest.raises(ValueError, match=f"more than {SEEDS_MAX}"):
        parse_seeds(f"5,0-{SEEDS_MAX - 1}")
    assert parse_seeds(f"{2**64 - 1}") == [2**64 - 1]


@pytest.mark.parametrize(
    ("hyper", "needle"),
    [
        ("n_steps=0", "n_steps must be an integer"),
        ("gamma=1.5", "gamma must be a number"),
        ("n_epochs=true", "n_epochs"),
    ],
)
def test_train_hyperparameters_out_of_range_are_one_line(tmp_path: Path, hyper: str, needle: str) -> None:
    p = bench("train", "--algo", "ppo", "--timesteps", "10", "--hyper", hyper, "--out", str(tmp_path / "t"))
    one_line_exit_2(p, needle)


# --- case 13: a baseline with impossible scores ---------------------------------------


@pytest.mark.parametrize("score", [1e300, "0.5", -1.0, True, 100.5])
def test_a_baseline_with_impossible_scores_is_refused(tmp_path: Path, paper_1d_run: Path, score: Any) -> None:
    base = baseline(tmp_path, paper_1d_run, tracking_score_cm=score)
    one_line_exit_2(bench("score", "--policy", "fixed", "--baseline", base), "tracking_score_cm' must be null or")
    with pytest.raises(HarnessError, match=r"in \[0, 100\]"):
        load_run(base)


# --- case 14: a learned file read entry by entry, bounded ------------------------------


def actor_with(tmp_path: Path, **extra: np.ndarray) -> Path:
    with np.load(ACTOR) as z:
        arrays = {k: z[k] for k in z.files}
    out = tmp_path / "actor.npz"
    np.savez_compressed(out, **arrays, **extra)  # type: ignore[arg-type]
    return out


def test_an_unused_array_is_never_decompressed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = actor_with(tmp_path, unused=np.zeros(10_000))
    read: list[str] = []
    real = zipfile.ZipFile.read

    def spy(self: zipfile.ZipFile, name: Any, pwd: Any = None) -> bytes:
        read.append(name if isinstance(name, str) else name.filename)
        return real(self, name, pwd)

    monkeypatch.setattr(zipfile.ZipFile, "read", spy)
    actor = learned.load(path)
    assert "unused.npy" not in read and "header.npy" in read and "w0.npy" in read
    ref = learned.load(ACTOR)
    obs = np.linspace(-1, 1, OBS_DIM).astype(np.float32)
    assert actor(obs) == ref(obs)


def test_an_entry_over_the_size_bound_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = actor_with(tmp_path)
    monkeypatch.setattr(learned, "ENTRY_BYTES_MAX", 64)
    with pytest.raises(ValueError, match="more than 64"):
        learned.load(path)


def test_an_npy_header_larger_than_its_data_is_refused_before_allocating(tmp_path: Path) -> None:
    # A w0 entry whose .npy header claims 10^12 float32 values in a few bytes.
    with np.load(ACTOR) as z:
        arrays = {k: z[k] for k in z.files}
    path = tmp_path / "actor.npz"
    np.savez(path, **arrays)  # type: ignore[arg-type]
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(head, {"descr": "<f4", "fortran_order": False, "shape": (10**6, 10**6)})
    entries["w0.npy"] = head.getvalue() + b"\0" * 64
    with zipfile.ZipFile(path, "w") as z:
        for n, data in entries.items():
            z.writestr(n, data)
    with pytest.raises(ValueError, match="malformed header"):
        learned.load(path)


# --- case 16: control characters in a scenario name -----------------------------------


@pytest.mark.parametrize("name", ["bell\u0007", "nul\u0000", "esc\u001b[31m"])
def test_a_scenario_name_with_a_control_character_is_refused(tmp_path: Path, name: str) -> None:
    sc = json.loads((ROOT / "configs" / "vertical_short.json").read_text())
    sc["name"] = name
    path = write(tmp_path / "sc.json", json.dumps(sc))
    p = bench("score", "--scenario", path, "--policy", "paper_1d", "--max-abs-error-cm", "5")
    one_line_exit_2(p, "name")


def test_junit_xml_is_well_formed_whatever_the_text_holds() -> None:
    odd = "policy\u0000\u0007\u001b<&>\ufffe"
    case = reports.Case(odd, f"seed 0 {odd}", [f"worse {odd}"], f"details {odd}")
    xml = reports.junit_xml([case], suite=odd)
    root = ET.fromstring(xml.split("\n", 1)[1])
    assert root.find("testsuite/testcase/failure") is not None
    assert "\\x07" in xml and "&lt;&amp;&gt;" in xml


# --- case 17: tune checks --out first -------------------------------------------------


def test_tune_refuses_an_unwritable_out_before_the_search(tmp_path: Path) -> None:
    (tmp_path / "p.json").mkdir()
    args = ("tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100")
    args += ("--generations", "100000")
    one_line_exit_2(bench(*args, "--out", str(tmp_path / "p.json")), "is a directory")
    (tmp_path / "file").write_text("")
    one_line_exit_2(bench(*args, "--out", str(tmp_path / "file" / "p.json")), "not a writable directory")


# --- case 18 ---------------------------------------------------------------------------


def test_a_fall_in_the_skipped_hops_fails_the_gate_with_a_report(tmp_path: Path) -> None:
    sc = json.loads((ROOT / "configs" / "vertical_short.json").read_text())
    sc["skip_hops"] = sum(s["hops"] for s in sc["profile"]) - 1
    # The lowest setting bottoms out at hop 2 (of 19 skipped).
    (tmp_path / "falls_at_once.py").write_text("def policy(obs):\n    return 0.15\n")
    junit = tmp_path / "junit.xml"
    p = bench(
        *("score", "--scenario", write(tmp_path / "sc.json", json.dumps(sc)), "--max-abs-error-cm", "5"),
        *("--policy", "falls_at_once:policy", "--junit", str(junit)),
        path=tmp_path,
    )
    assert p.returncode == 1, (p.returncode, p.stdout, p.stderr)
    assert "FAIL" in p.stdout and "Traceback" not in p.stderr
    failure = ET.parse(junit).getroot().find("testsuite/testcase/failure")
    assert failure is not None and "no hop scored" in (failure.text or "")


def test_out_dot_is_written_and_leaves_no_lock(tmp_path: Path) -> None:
    here = tmp_path / "here"
    here.mkdir()
    p = bench("run", "--scenario", "vertical_short", "--policy", "paper_1d", "--out", ".", "--quiet", cwd=here)
    assert p.returncode == 0, p.stderr
    assert (here / "summary.json").is_file()
    assert sorted(q.name for q in tmp_path.iterdir()) == ["here"]


@pytest.mark.parametrize("kwargs", [{"lost_hop_cost": True}, {"action_mode": "residual", "residual_scale": True}])
def test_bools_are_refused_where_numbers_are_asked(kwargs: dict[str, Any]) -> None:
    with pytest.raises(TypeError, match="got bool"):
        PneumaticHopperEnv(scenario="vertical_short", **kwargs)
    env = PneumaticHopperEnv(scenario="vertical_short")
    with pytest.raises(TypeError, match="seed must be an int"):
        env.reset(seed=True)


@pytest.mark.parametrize("seeds", ['"100"', "[true]", "[-1]"])
def test_train_seeds_must_be_a_list_of_seeds(tmp_path: Path, seeds: str) -> None:
    doc = json.loads(TUNED.read_text())
    text = json.dumps({**doc, "train_seeds": "__seeds__"}).replace('"__seeds__"', seeds)
    with pytest.raises(ValueError, match="train_seeds"):
        tuned.load(write(tmp_path / "t.json", text))


def test_a_policy_declaring_a_string_of_train_seeds_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "stringy.py").write_text("def policy(obs):\n    return 0.27\npolicy.train_seeds = '0'\n")
    p = bench(*SCORE, "--policy", "stringy:policy", path=tmp_path)
    one_line_exit_2(p, "train_seeds")


# --- case 11: leaderboard --scenario FILE.json ------------------------------------------


def test_the_leaderboard_takes_a_scenario_file(tmp_path: Path) -> None:
    sc = json.loads((ROOT / "configs" / "vertical_short.json").read_text())
    sc["name"] = "my_short"
    path = write(tmp_path / "mine.json", json.dumps(sc))
    out = tmp_path / "board"
    args = ("leaderboard", "--no-shipped", "--policy", "fixed", "--seeds", "0-4", "--quiet", "--workers", "1")
    p = bench(*args, "--scenario", path, "--out", str(out))
    assert p.returncode == 0, p.stderr
    board = json.loads((out / "leaderboard.json").read_text())
    assert "my_short" in json.dumps(board) and "1. fixed" in p.stdout
    twin = write(tmp_path / "twin.json", json.dumps(sc))
    one_line_exit_2(bench(*args, "--scenario", path, "--scenario", twin, "--out", str(out)), "both named 'my_short'")


# --- case 10: the pickle in sb3: zips is said plainly ------------------------------------


@pytest.mark.parametrize("command", ["run", "score", "leaderboard"])
def test_help_of_policy_warns_that_sb3_loads_a_pickle(command: str) -> None:
    p = bench(command, "--help")
    text = " ".join(p.stdout.split())
    assert p.returncode == 0 and "sb3: loads a pickle" in text and "trusted source" in text and "learned:" in text


def test_the_harness_docs_warn_that_sb3_loads_a_pickle() -> None:
    text = " ".join((ROOT / "docs" / "harness.md").read_text().split())
    assert "`sb3:` loads a pickle: use only zips from a trusted source." in text
    assert "numpy-only export (`learned:PATH.npz`" in text
