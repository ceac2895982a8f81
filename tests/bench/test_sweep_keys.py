"""A sweep cell's key covers what its result depends on, found without running the
policy's code, and each grid's summary is over its own seeds (issue 34, cases 6, 7
and 19; docs/harness.md, Sweeps). Real runs of the CLI, each a few seconds."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
BASE: dict[str, Any] = {"scenarios": ["vertical_short"], "seeds": [0]}

#: A controller module's body: paper_1d's setting plus the offset of `import_line`.
CONTROLLER = (
    "from hopper_env import baselines\n"
    "{import_line}\n"
    "_b = baselines.make('paper_1d')\n"
    "def policy(obs):\n"
    "    return _b(obs) + OFFSET\n"
)


def sweep(
    tmp_path: Path, doc: dict[str, Any], *extra: str, path: Path | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    """`hopper-bench sweep` on `doc` into tmp_path/out, `path` (if given) first on
    PYTHONPATH, run from `tmp_path`."""
    f = tmp_path / "sweep.json"
    f.write_text(json.dumps(doc))
    argv = [sys.executable, "-m", "hopper_env.bench.cli", "sweep", str(f), "--out", str(tmp_path / "out")]
    p = subprocess.run(
        [*argv, "--quiet", "--workers", "1", *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=tmp_path,
        env=_env(path),
    )
    assert p.returncode == 0, p.stderr
    return p


def _env(path: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(path), *filter(None, [env.get("PYTHONPATH")])])
    return env


def cells(tmp_path: Path) -> list[dict[str, Any]]:
    return [json.loads(ln) for ln in (tmp_path / "out" / "cells.jsonl").read_text().splitlines()]


def kept(p: subprocess.CompletedProcess[str]) -> str:
    """The resume's count line, e.g. '1 of 1 cells already in ...'."""
    return next(ln for ln in p.stdout.splitlines() if "cells already in" in ln)


# Case 6: the driver never imports the policy's code.


def test_the_driver_never_imports_a_dotted_module_policy(tmp_path: Path) -> None:
    # A package whose import leaves a thread running (and says which process imported
    # it): imported in the driver, the thread would hold the finished sweep open.
    pkg = tmp_path / "mods" / "threadpkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(
        "import os, threading, time\n"
        "with open(os.path.join(os.path.dirname(__file__), '..', 'imported_by'), 'a') as f:\n"
        "    f.write(f'{os.getpid()}\\n')\n"
        "threading.Thread(target=time.sleep, args=(600,)).start()\n"
    )
    (pkg / "ctrl.py").write_text(CONTROLLER.format(import_line="OFFSET = 0.0"))
    (tmp_path / "sweep.json").write_text(json.dumps({**BASE, "policies": ["threadpkg.ctrl:policy"]}))
    argv = [sys.executable, "-m", "hopper_env.bench.cli", "sweep", "sweep.json", "--out", "out", "--quiet"]
    proc = subprocess.Popen(
        [*argv, "--workers", "1"],
        cwd=tmp_path,
        env=_env(tmp_path / "mods"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "out" / "summary.md").exists() and proc.poll() is None:
            assert time.monotonic() < deadline, "the sweep did not finish"
            time.sleep(0.1)
        # The summary is the sweep's last file: the driver then exits at once.
        out, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("the finished sweep was held open (the driver imported the policy's package)")
    assert proc.returncode == 0, err
    importers = {int(x) for x in (tmp_path / "mods" / "imported_by").read_text().split()}
    assert importers and proc.pid not in importers  # the workers imported it, never the driver
    assert cells(tmp_path)[0]["metrics"]["hops"] > 0


# Case 7: a cell's key covers every file its result depends on.


def _module_policy(mods: Path) -> tuple[str, Path]:
    """A top-level module importing its offset from a helper module beside it."""
    (mods / "ctrl_top.py").write_text(CONTROLLER.format(import_line="from ctrl_helper import OFFSET"))
    (mods / "ctrl_helper.py").write_text("OFFSET = 0.0\n")
    return "ctrl_top:policy", mods / "ctrl_helper.py"


def _package_policy(mods: Path) -> tuple[str, Path]:
    """A package module whose offset is a data file in a subdirectory of the package."""
    pkg = mods / "ctrlpkg"
    (pkg / "sub" / "data").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "data" / "offset.txt").write_text("0.0\n")
    line = "import pathlib\nOFFSET = float((pathlib.Path(__file__).parent / 'data' / 'offset.txt').read_text())"
    (pkg / "sub" / "ctrl.py").write_text(CONTROLLER.format(import_line=line))
    return "ctrlpkg.sub.ctrl:policy", pkg / "sub" / "data" / "offset.txt"


@pytest.mark.parametrize("make", [_module_policy, _package_policy], ids=["top_level_module", "package"])
def test_resume_reruns_a_module_policy_whose_helper_changed(tmp_path: Path, make: Any) -> None:
    mods = tmp_path / "mods"
    mods.mkdir()
    spec, helper = make(mods)
    doc = {**BASE, "policies": [spec]}
    sweep(tmp_path, doc, path=mods)
    first = cells(tmp_path)[0]
    # Unchanged (the workers' bytecode caches written meanwhile): the cell is kept.
    assert kept(sweep(tmp_path, doc, "--resume", path=mods)).startswith("1 of 1 cells")
    helper.write_text(helper.read_text().replace("0.0", "0.02"))
    assert kept(sweep(tmp_path, doc, "--resume", path=mods)).startswith("0 of 1 cells")
    again = cells(tmp_path)[0]
    assert again["key"] != first["key"]
    assert again["metrics"]["tracking_score_cm"] != first["metrics"]["tracking_score_cm"]
    # And it is the cell a fresh sweep writes.
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    sweep(fresh, doc, path=mods)
    assert cells(fresh)[0] == again


def test_resume_reruns_an_sb3_model_whose_train_json_changed(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    model = tmp_path / "model"
    model.mkdir()
    for name in ("model.zip", "train.json"):
        shutil.copy(ROOT / "results" / "learned" / "ppo_residual" / name, model / name)
    doc = {**BASE, "policies": [f"sb3:{model / 'model.zip'}"]}
    sweep(tmp_path, doc)
    first = cells(tmp_path)[0]
    # The residual's scale, read from the train.json beside the zip, ten times larger.
    train = json.loads((model / "train.json").read_text())
    train["env"]["residual_scale"] *= 10
    (model / "train.json").write_text(json.dumps(train))
    assert kept(sweep(tmp_path, doc, "--resume")).startswith("0 of 1 cells")
    again = cells(tmp_path)[0]
    assert again["key"] != first["key"]
    assert again["metrics"]["tracking_score_cm"] != first["metrics"]["tracking_score_cm"]


def test_policy_files_are_found_by_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from hopper_env.bench import sweep_results

    mods = tmp_path / "mods"
    (mods / "ns" / "deep").mkdir(parents=True)
    (mods / "ns" / "deep" / "m.py").write_text("raise SystemExit('imported')\n")
    (mods / "top.py").write_text("raise SystemExit('imported')\n")
    (mods / "other.py").write_text("")
    (mods / "notes.txt").write_text("")
    (mods / "__pycache__").mkdir()
    (mods / "__pycache__" / "top.cpython-311.pyc").write_bytes(b"")
    (tmp_path / "actor").mkdir()
    for name in ("actor.npz", "train.json"):
        (tmp_path / "actor" / name).write_text(name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(mods))
    names = {spec: [n for n, _ in sweep_results.policy_files(spec)] for spec in ("top:p", "ns.deep.m:p")}
    assert names == {"top:p": ["other.py", "top.py"], "ns.deep.m:p": ["ns/deep/m.py"]}
    # A sweep's output inside the package, which its cells fill, is not the policy's.
    (mods / "ns" / "out").mkdir()
    (mods / "ns" / "out" / "cells.jsonl").write_text("")
    skip = [n for n, _ in sweep_results.policy_files("ns.deep.m:p", skip=mods / "ns" / "out")]
    assert skip == ["ns/deep/m.py"] and len(sweep_results.policy_files("ns.deep.m:p")) == 2
    assert [n for n, _ in sweep_results.policy_files("learned:actor/actor.npz")] == ["actor.npz", "train.json"]
    assert sweep_results.policy_files("paper_1d") == [] and sweep_results.policy_files("sys:exit") == []
    assert "top" not in sys.modules and "ns" not in sys.modules
    # Found in the current directory too, as `python -m` would.
    (tmp_path / "here.py").write_text("")
    assert [n for n, _ in sweep_results.policy_files("here:p")][-1] == "here.py"
    before = sweep_results.policy_digest("learned:actor/actor.npz")
    (tmp_path / "actor" / "train.json").write_text("changed")
    assert sweep_results.policy_digest("learned:actor/actor.npz") != before


# Case 19: each grid's rows are over its own seeds.


def _noisy(tmp_path: Path) -> str:
    """vertical_short with sensor and actuator noise, so that every seed scores differently."""
    sc = json.loads((ROOT / "configs" / "vertical_short.json").read_text())
    path = tmp_path / "noisy_short.json"
    noise = {"height": 0.002, "speed": 0.01, "action": 0.002}
    path.write_text(json.dumps({**sc, "name": "noisy_short", "noise": noise}))
    return str(path)


@pytest.mark.parametrize(
    "seeds",
    [["0-2", "0-5"], ["0-5", "0-2"], ["0-2", "0-5", "0-5"], ["0-5", "0-2", "0-2"]],
    ids=["a_first", "b_first", "three_grids", "three_grids_b_first"],
)
def test_each_grids_nominal_point_is_over_its_own_seeds(tmp_path: Path, seeds: list[str]) -> None:
    scenario = _noisy(tmp_path)
    grids = [
        {
            "name": f"g{i}",
            "seeds": s,
            "mode": "one_at_a_time",
            "axes": [{"path": f"plant.{p}", "scale": True, "values": [1.0]}],
        }
        for i, (s, p) in enumerate(zip(seeds, ("m_s", "m_u", "mu_k")))
    ]
    doc = {"scenarios": [scenario], "policies": ["paper_1d"], "grids": grids}
    sweep(tmp_path, doc)
    score = {c["seed"]: c["metrics"]["tracking_score_cm"] for c in cells(tmp_path) if c["variant"] == "noisy_short"}
    assert len(set(score.values())) == 6  # the seeds score differently
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    rows = summary["rows"]
    for grid, want in summary["seeds"].items():
        # A grid's row: the one naming it, else the one naming no grid (docs/harness.md).
        mine = [r for r in rows if r["variant"] == "noisy_short" and r.get("grid") == grid]
        mine = mine or [r for r in rows if r["variant"] == "noisy_short" and "grid" not in r]
        assert [r["seeds"] for r in mine] == [want], grid
        assert mine[0]["tracking_score_cm"] == pytest.approx(sum(score[s] for s in want) / len(want), rel=1e-12)
        point = [p for p in summary["points"] if p["grid"] == grid and p["value"] == 1.0]
        assert [p["variant"] for p in point] == ["noisy_short"]
    # Held over different seeds, the nominal variant has a row per grid, each naming it:
    # no row of another grid's seeds is read as this grid's.
    nominal = [r for r in rows if r["variant"] == "noisy_short"]
    assert sorted(r.get("grid", "") for r in nominal) == sorted(summary["seeds"])
    md = (tmp_path / "out" / "summary.md").read_text()
    for grid in summary["seeds"]:
        assert f"| noisy_short ({grid}) | paper_1d |" in md
