"""``hopper-bench sweep`` (docs/harness.md, Sweeps): the file's validation, the grid,
a local run, resume, and the missing-ray error."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest

from hopper_env.bench import output, sweep_results
from hopper_env.bench import sweep as sweep_mod
from hopper_env.bench.cli import main
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.referee import run_episode

#: A tiny grid: two body masses x two policies x two seeds on the noisy 20-hop scenario.
TINY: dict[str, Any] = {
    "name": "tiny",
    "scenarios": ["vertical_short"],
    "policies": ["paper_1d", "exact_td_1d"],
    "seeds": [0, 1],
    "axes": [
        {"path": "plant.m_s", "scale": True, "values": [0.9, 1.1]},
        {"path": "noise.height", "values": [0.003]},
    ],
}


def write(tmp_path: Path, doc: Any, name: str = "sweep.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def files(d: Path) -> dict[str, bytes]:
    """The results in `d`: the manifest (a log of what was written, bench/output.py) aside."""
    return {
        str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file() and p.name != output.MANIFEST
    }


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"polices": ["x"]}, "unknown key 'polices'"),
        ({"axes": [{"path": "plant.m_s", "value": [1.0]}]}, "unknown key 'value'"),
        (
            {"axes": [{"path": "plant.m_s", "range": {"start": 8, "stop": 9, "num": 3, "step": 1}}]},
            "unknown key 'step'",
        ),
        (
            {"axes": [{"path": "plant.m_s", "range": {"start": 8, "stop": 9, "num": 0}}]},
            "range.num must be an integer in [1, 10000], got 0",
        ),
        ({"axes": [{"path": "plant.m_s", "range": {"start": 8, "stop": 9}}]}, "missing key 'num'"),
        ({"axes": [{"path": "plant.m_s", "range": {"start": 8, "stop": 9, "num": 1}}]}, "num = 1 needs start = stop"),
        (
            {"axes": [{"path": "plant.m_s", "range": {"start": "a", "stop": 9, "num": 2}}]},
            "range.start must be a finite number",
        ),
        ({"axes": [{"path": "plant.m_s", "values": []}]}, "values must be a non-empty list"),
        ({"axes": [{"path": "plant.m_s", "values": [1, 1]}]}, "lists a value twice"),
        ({"axes": [{"path": "plant.m_s"}]}, "needs exactly one of 'values'"),
        ({"policies": []}, "policies must be a non-empty list"),
        ({"seeds": []}, "seeds must be a non-empty list"),
        ({"seeds": "3-1"}, "seeds must be like 0,1,2 or 0-9"),
        ({"mode": "grid"}, "mode must be one of product, one_at_a_time"),
        ({"axes": [{"path": "initial.y0", "values": [0.5]}]}, "'initial.y0' is not an override path"),
        ({"axes": [{"path": "noise", "values": [1.0]}]}, 'needs "scale": true'),
        ({"axes": [{"path": "plant.m_sss", "values": [1.0]}]}, "'plant.m_sss': unknown plant parameter"),
        ({"axes": [{"path": "plant.m_s", "values": [-1.0]}]}, "m_s"),
        ({"axes": [{"path": "plant.m_s", "values": [1.0], "of": {"height": 1}}]}, "only the 'noise' axis takes 'of'"),
        ({"scenarios": ["no_such_scenario"]}, "no_such_scenario"),
        ({"grids": []}, "grids must be a non-empty list"),
        ({"grids": [{"name": "a", "axes": [], "colour": 1}]}, "grids[0]: unknown key 'colour'"),
    ],
)
def test_bad_sweep_files_are_one_line_errors_naming_the_key(
    change: dict[str, Any], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, {**TINY, **change})
    with pytest.raises(HarnessError, match=None) as e:
        sweep_mod.load(path)
    assert needle in str(e.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
    assert not (tmp_path / "o").exists()


def test_not_json_and_duplicate_keys_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "s.json"
    p.write_text('{"name": "a", "name": "b"}')
    with pytest.raises(HarnessError, match="duplicate key 'name'"):
        sweep_mod.load(p)
    p.write_text('{"seeds": [NaN]}')
    with pytest.raises(HarnessError, match="not valid JSON"):
        sweep_mod.load(p)


def test_product_grid_expands_every_combination_in_order(tmp_path: Path) -> None:
    doc = {
        **TINY,
        "axes": [*TINY["axes"], {"path": "control.k_xdot", "range": {"start": 0.02, "stop": 0.03, "num": 3}}],
    }
    sw = sweep_mod.load(write(tmp_path, doc))
    variants = sw.variants()
    assert len(variants) == 2 * 1 * 3 and len(sw.cells) == 6 * 2 * 2
    assert [c.key for c in sw.cells[:4]] == [
        (variants[0].name, "paper_1d", 0),
        (variants[0].name, "paper_1d", 1),
        (variants[0].name, "exact_td_1d", 0),
        (variants[0].name, "exact_td_1d", 1),
    ]
    assert variants[0].name == "vertical_short+plant.m_s=x0.9+noise.height=0.003+control.k_xdot=0.02"
    assert [v.coords["control.k_xdot"] for v in variants[:3]] == [0.02, 0.025, 0.03]
    sc = variants[0].scenario
    assert sc["overrides"]["plant"]["m_s"] == 8.375 * 0.9
    assert sc["overrides"]["control"]["k_xdot"] == 0.02 and sc["noise"]["height"] == 0.003
    assert len({v.scenario_hash for v in variants}) == 6


def test_one_at_a_time_varies_each_axis_around_nominal_once(tmp_path: Path) -> None:
    doc = {
        "scenarios": ["vertical_noisy"],
        "policies": ["paper_1d"],
        "mode": "one_at_a_time",
        "axes": [
            {"path": "plant.mu_k", "scale": True, "values": [0.5, 1.0, 1.5]},
            {"path": "plant.n_poly", "values": [1.0, 1.4]},
            {"path": "noise", "scale": True, "values": [0, 1, 2]},
        ],
    }
    sw = sweep_mod.load(write(tmp_path, doc))
    names = [v.name for v in sw.variants()]
    # The nominal (mu_k x1, n_poly 1.4 of vertical_noisy, noise x1) is the base, run once.
    assert names == [
        "vertical_noisy",
        "vertical_noisy+plant.mu_k=x0.5",
        "vertical_noisy+plant.mu_k=x1.5",
        "vertical_noisy+plant.n_poly=1",
        "vertical_noisy+noise=x0",
        "vertical_noisy+noise=x2",
    ]
    by = {v.name: v.scenario for v in sw.variants()}
    assert by["vertical_noisy+plant.mu_k=x0.5"]["overrides"]["plant"] == {"n_poly": 1.4, "mu_k": 3.0}
    assert by["vertical_noisy+noise=x2"]["noise"]["rate"] == 0.04
    assert set(by["vertical_noisy+noise=x0"]["noise"].values()) == {0.0}
    curve = [(a, v, n) for _, _, a, v, n in sw.points if a == "plant.mu_k"]
    assert curve == [
        ("plant.mu_k", 0.5, "vertical_noisy+plant.mu_k=x0.5"),
        ("plant.mu_k", 1.0, "vertical_noisy"),
        ("plant.mu_k", 1.5, "vertical_noisy+plant.mu_k=x1.5"),
    ]


def test_grids_inherit_the_top_level_and_add_policies(tmp_path: Path) -> None:
    doc = {
        "policies": ["paper_1d"],
        "seeds": "0-2",
        "grids": [
            {"name": "a", "scenarios": ["vertical_short"]},
            {"name": "b", "scenarios": ["lateral_050"], "extra_policies": ["paper_2d_theta_behind"], "seeds": [5]},
        ],
    }
    sw = sweep_mod.load(write(tmp_path, doc))
    assert [(g.policies, g.seeds) for g in sw.grids] == [
        (("paper_1d",), (0, 1, 2)),
        (("paper_1d", "paper_2d_theta_behind"), (5,)),
    ]
    assert len(sw.cells) == 3 + 2


def test_the_shipped_robustness_sweep_is_valid() -> None:
    sw = sweep_mod.load(Path(__file__).resolve().parents[2] / "configs" / "sweeps" / "robustness.json")
    assert [g.name for g in sw.grids] == ["random_targets", "lateral_050"]
    assert all(len(sw.variants()) for g in sw.grids)
    axes = {a for _, _, a, _, _ in sw.points}
    assert axes == {"plant.m_s", "plant.m_u", "plant.mu_k", "plant.n_poly", "noise"}


@pytest.fixture(scope="module")
def tiny_local(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("sweep")
    path = write(d, TINY)
    out = d / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--workers", "2"]) == 0
    return path, out


def test_local_sweep_writes_cells_and_a_summary_of_the_harness_numbers(tiny_local: tuple[Path, Path]) -> None:
    path, out = tiny_local
    sw = sweep_mod.load(path)
    assert sorted(p.name for p in out.iterdir()) == [
        output.MANIFEST,
        "cells.jsonl",
        "summary.json",
        "summary.md",
        "sweep.json",
    ]
    cells = [json.loads(ln) for ln in (out / "cells.jsonl").read_text().splitlines()]
    assert [(c["variant"], c["policy"], c["seed"]) for c in cells] == [c.key for c in sw.cells]
    # Each cell is the harness's own episode of the variant.
    c = sw.cells[3]
    r = run_episode(dict(c.variant.scenario), c.policy, c.seed)
    assert cells[3]["metrics"]["tracking_score_cm"] == r.metrics["tracking_score_cm"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["digest"] == sw.digest and summary["cells"] == 8
    assert summary["versions"]["hopper_env"] and summary["seeds"] == {"tiny": [0, 1]}
    rows = summary["rows"]
    assert [(r["variant"], r["policy"]) for r in rows] == list(dict.fromkeys(k[:2] for k in (c.key for c in sw.cells)))
    first = [x["metrics"]["tracking_score_cm"] for x in cells[:2]]
    assert rows[0]["tracking_score_cm"] == sum(first) / 2
    assert rows[0]["ci95_low_cm"] <= rows[0]["tracking_score_cm"] <= rows[0]["ci95_high_cm"]
    assert rows[0]["ci95_low_cm"] >= min(first) and rows[0]["ci95_high_cm"] <= max(first)
    md = (out / "summary.md").read_text()
    assert "| vertical_short+plant.m_s=x0.9+noise.height=0.003 | paper_1d | 2 |" in md


def test_bootstrap_interval_is_seeded_and_degenerate_cases_are_plain() -> None:
    x = [1.0, 2.0, 4.0, 3.5, 0.5]
    assert sweep_results.bootstrap_ci(x, 3) == sweep_results.bootstrap_ci(x, 3)
    lo, hi = sweep_results.bootstrap_ci(x, 3)
    assert lo is not None and hi is not None and 0.5 <= lo < sum(x) / 5 < hi <= 4.0
    assert sweep_results.bootstrap_ci([2.0, 2.0], 0) == (2.0, 2.0)
    assert sweep_results.bootstrap_ci([2.0], 0) == (None, None)


def test_resume_runs_only_the_missing_cells_and_writes_the_same_bits(
    tiny_local: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, out = tiny_local
    want = files(out)
    import shutil

    part = tmp_path / "part"
    shutil.copytree(out, part)
    for name in ("summary.json", "summary.md"):
        (part / name).unlink()
    lines = (part / "cells.jsonl").read_text().splitlines(keepends=True)
    # Cells 0, 3, 6 lost; cell 1 cut short (a record is run again unless whole).
    kept = [ln for i, ln in enumerate(lines) if i % 3 and i != 1] + [lines[1][:40]]
    (part / "cells.jsonl").write_text("".join(kept))
    # As a harness write: an edit by hand would make the directory the user's (bench/output.py).
    output.record(part, "sweep", "cells.jsonl", (part / "cells.jsonl").read_bytes())
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(part), "--quiet", "--resume", "--workers", "1"]) == 0
    assert f"4 of 8 cells already in {part}; running 4" in capsys.readouterr().out
    assert files(part) == want


def test_an_interrupted_sweep_keeps_its_cells_and_resumes(
    tiny_local: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path, out = tiny_local
    real = sweep_results.Store.add
    calls = []

    def add(self: sweep_results.Store, cell: Any, r: Any) -> None:
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(cell)
        real(self, cell, r)

    monkeypatch.setattr(sweep_results.Store, "add", add)
    part = tmp_path / "part"
    assert main(["sweep", str(path), "--out", str(part), "--quiet", "--workers", "2"]) == 130
    assert "3 of 8 cells kept" in capsys.readouterr().err
    assert len(list((part / "cells").iterdir())) == 3 and not (part / "summary.json").exists()
    monkeypatch.setattr(sweep_results.Store, "add", real)
    assert main(["sweep", str(path), "--out", str(part), "--quiet", "--resume"]) == 0
    assert "3 of 8 cells already" in capsys.readouterr().out
    assert files(part) == files(out)


def test_resume_refuses_another_sweeps_output(tiny_local: tuple[Path, Path], tmp_path: Path) -> None:
    _, out = tiny_local
    import shutil

    part = tmp_path / "part"
    shutil.copytree(out, part)
    other = write(tmp_path, {**TINY, "seeds": [0, 1, 2]}, "other.json")
    assert main(["sweep", str(other), "--out", str(part), "--quiet", "--resume"]) == 2
    assert (part / "cells.jsonl").read_bytes() == (out / "cells.jsonl").read_bytes()  # nothing lost


def test_sweep_refuses_an_out_with_foreign_files(tmp_path: Path) -> None:
    path = write(tmp_path, TINY)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    assert (out / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("command", ["sweep", "run", "tune"])
def test_engine_ray_without_ray_names_the_extra(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` raise ImportError
    argv = {
        "sweep": ["sweep", str(write(tmp_path, TINY)), "--out", str(tmp_path / "o")],
        "run": ["run", "--scenario", "vertical_short", "--policy", "paper_1d", "--out", str(tmp_path / "o")],
        "tune": ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100"],
    }[command]
    if command == "tune":
        argv += ["--generations", "1", "--popsize", "2", "--out", str(tmp_path / "t.json")]
    assert main([*argv, "--engine", "ray", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == "hopper-bench: error: --engine ray needs the ray extra: pip install 'hopper_env[ray]'\n"
    assert not (tmp_path / "o" / "summary.json").exists() and not (tmp_path / "t.json").exists()


def test_address_needs_the_ray_engine(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["run", "--scenario", "vertical_short", "--policy", "paper_1d", "--out", str(tmp_path / "o")]
    assert main([*argv, "--address", "auto", "--quiet"]) == 2
    assert "--address is for --engine ray" in capsys.readouterr().err


def test_a_killed_sweep_resumes_from_the_cells_on_disk(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import time

    doc = {"scenarios": ["vertical"], "policies": ["paper_1d"], "seeds": "0-59", "axes": []}
    path = write(tmp_path, doc)
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "hopper_env.bench.cli", "sweep", str(path), "--out", str(out), "--quiet"]
    proc = subprocess.Popen([*argv, "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((out / "cells").glob("*.json"))) >= 3:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the sweep ended before it could be killed"
    kept = {p.name: p.read_text() for p in (out / "cells").glob("*.json")}
    assert 3 <= len(kept) < 60
    done = subprocess.run([*argv, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{len(kept)} of 60 cells already in {out}; running {60 - len(kept)}" in done.stdout
    lines = (out / "cells.jsonl").read_text().splitlines(keepends=True)
    assert len(lines) == 60 and all(text in lines for text in kept.values())


def test_option_switch_and_integer_axes_keep_their_types(tmp_path: Path) -> None:
    doc = {
        "scenarios": ["vertical_short"],
        "policies": ["paper_1d"],
        "mode": "one_at_a_time",
        "axes": [
            {"path": "control.placement", "values": ["tuned", "raibert"]},
            {"path": "control.hip_torque_enabled", "values": [True, False]},
            {"path": "integrator.max_hop_steps", "values": [10000, 20000]},
        ],
    }
    sw = sweep_mod.load(write(tmp_path, doc))
    by = {v.name: v.scenario for v in sw.variants()}
    assert list(by) == [
        "vertical_short",
        "vertical_short+control.placement=raibert",
        "vertical_short+control.hip_torque_enabled=false",
        "vertical_short+integrator.max_hop_steps=20000",
    ]
    assert by["vertical_short+control.hip_torque_enabled=false"]["overrides"]["control"] == {
        "hip_torque_enabled": False
    }
    assert by["vertical_short+integrator.max_hop_steps=20000"]["overrides"]["integrator"]["max_hop_steps"] == 20000
    out = tmp_path / "out"
    assert main(["sweep", str(write(tmp_path, doc)), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    md = (out / "summary.md").read_text()
    assert "| policy | tuned | raibert |" in md and "| policy | true | false |" in md
    # Curves for the numeric axis only; an option's values are in the tables.
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["integrator.max_hop_steps.png"]
    bad = {**doc, "axes": [{"path": "plant.m_s", "scale": True, "values": ["x"]}]}
    with pytest.raises(HarnessError, match=r"values\[0\] must be a finite number \(a scale factor\)"):
        sweep_mod.load(write(tmp_path, bad, "bad.json"))
