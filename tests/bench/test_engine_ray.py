"""``--engine ray`` (docs/harness.md, Engines): the same files, to the bit, as the local
engine, for ``sweep``, ``run`` and ``tune``; a failed task reported by name. One local
Ray instance of 2 CPUs for the module (its start-up costs seconds)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import ray  # scripts/check.sh installs the [ray] extra; without it this module fails, not skips

from conftest import ZOO_TINY
from hopper_env.bench import output
from hopper_env.bench.cli import main

TINY: dict[str, Any] = {
    "name": "tiny",
    "scenarios": ["vertical_short"],
    "policies": ["paper_1d", "tuned:results/tuned/apex_feedback.json"],
    "seeds": [0, 1],
    "mode": "one_at_a_time",
    "axes": [
        {"path": "plant.m_s", "scale": True, "values": [0.9, 1.0, 1.1]},
        {"path": "noise", "scale": True, "of": {"height": 0.002, "rate": 0.02}, "values": [0, 2]},
    ],
}
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    # A policy module that kills its worker, importable by the workers (they inherit
    # the environment of the process that starts the local instance) and here.
    mods = tmp_path_factory.mktemp("policies")
    (mods / "kills_worker.py").write_text("import os\n\ndef policy(obs):\n    os._exit(3)\n")
    # A module-scoped fixture has no `monkeypatch`; its context undoes both on exit.
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(mods))
        with pytest.MonkeyPatch.context() as env:
            env.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(mods), os.environ.get("PYTHONPATH")) if p))
            ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
        yield
        ray.shutdown()


def files(d: Path) -> dict[str, bytes]:
    """The results in `d`; the manifest logs the cells in the order they finished."""
    return {
        str(p.relative_to(d)): p.read_bytes()
        for p in sorted(d.rglob("*"))
        if p.is_file() and p.name != ".hopper-bench-manifest.jsonl"
    }


def test_sweep_on_ray_writes_the_local_engines_bits(
    local_ray: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)  # the tuned policy's path is relative to the repository
    path = tmp_path / "tiny.json"
    path.write_text(json.dumps(TINY))
    local, on_ray = tmp_path / "local", tmp_path / "ray"
    assert main(["sweep", str(path), "--out", str(local), "--quiet", "--workers", "2"]) == 0
    assert main(["sweep", str(path), "--out", str(on_ray), "--quiet", "--engine", "ray"]) == 0
    want = files(local)
    assert "plots/plant.m_s.png" in want and "plots/noise.png" in want and len(want) == 6
    assert files(on_ray) == want
    # Resume on Ray after losing cells: the same bits again.
    lines = (on_ray / "cells.jsonl").read_text().splitlines(keepends=True)
    (on_ray / "cells.jsonl").write_text("".join(lines[::2]))
    # As a harness write: an edit by hand would make the directory the user's (bench/output.py).
    output.record(on_ray, "sweep", "cells.jsonl", (on_ray / "cells.jsonl").read_bytes())
    (on_ray / "summary.json").unlink()
    assert main(["sweep", str(path), "--out", str(on_ray), "--quiet", "--engine", "ray", "--resume"]) == 0
    assert files(on_ray) == want


def test_run_on_ray_writes_the_local_engines_bits(local_ray: None, tmp_path: Path) -> None:
    argv = ["run", "--scenario", "vertical_noisy", "--policy", "exact_td_1d", "--seeds", "0-2", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "local")]) == 0
    assert main([*argv, "--out", str(tmp_path / "ray"), "--engine", "ray"]) == 0
    want = files(tmp_path / "local")
    assert len(want) == 5 and files(tmp_path / "ray") == want


def test_tune_on_ray_finds_the_local_engines_parameters(local_ray: None, tmp_path: Path) -> None:
    argv = ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100-101"]
    argv += ["--generations", "2", "--popsize", "5", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "local.json")]) == 0
    assert main([*argv, "--out", str(tmp_path / "ray.json"), "--engine", "ray"]) == 0
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("local", "ray"))
    assert a.pop("wall_time_s") > 0 and b.pop("wall_time_s") > 0  # the one field that is a measurement
    assert a == b
    assert (tmp_path / "local.csv").read_bytes() == (tmp_path / "ray.csv").read_bytes()


def test_a_failing_task_is_retried_then_named_and_the_other_cells_kept(
    local_ray: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # math:sqrt resolves and is callable, so it passes the driver's checks, and fails
    # on its first observation (an array) inside the task.
    doc = {**TINY, "policies": ["paper_1d", "math:sqrt"], "axes": [], "seeds": [0]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--engine", "ray"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert (
        "1 run failed (each tried 2 times): vertical_short / math:sqrt / seed 0: policy math:sqrt failed at hop 0"
        in err
    )
    assert "1 of 2 cells kept" in err and "--resume" in err
    assert [p.name for p in (out / "cells").iterdir()] == ["vertical_short__paper_1d__seed0.json"]
    assert not (out / "summary.json").exists()


def test_a_lost_worker_is_retried_then_named_and_the_finished_cells_kept(
    local_ray: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = {**TINY, "policies": ["paper_1d", "kills_worker:policy"], "axes": [], "seeds": [0, 1]}
    path = tmp_path / "crash.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--engine", "ray"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "2 runs failed (each tried 2 times)" in err
    assert (
        "vertical_short / kills_worker:policy / seed 0: " in err
        and "vertical_short / kills_worker:policy / seed 1: " in err
    )
    assert "2 of 4 cells kept" in err
    assert sorted(p.name for p in (out / "cells").iterdir()) == [
        "vertical_short__paper_1d__seed0.json",
        "vertical_short__paper_1d__seed1.json",
    ]


#: Fields of train.json that record the run's time and machine, not what it learnt.
VOLATILE = ("wall_time_s", "eval_time_s", "steps_per_s", "machine", "git_commit", "versions")


def test_zoo_on_ray_trains_the_local_engines_actors(local_ray: None, tmp_path: Path) -> None:
    import numpy as np

    config = str(ROOT / "configs" / "rl" / "ppo_normalized.json")
    tiny = ["--config", config, "--seeds", "100,200", *ZOO_TINY]
    for engine in ("local", "ray"):
        workers = ["--workers", "1"] if engine == "local" else []
        assert main(["zoo", *tiny, *workers, "--engine", engine, "--out", str(tmp_path / engine)]) == 0
    for seed in (100, 200):
        a, b = (tmp_path / e / "ppo_normalized" / f"seed_{seed}" for e in ("local", "ray"))
        with np.load(a / "actor.npz") as za, np.load(b / "actor.npz") as zb:
            assert za.files == zb.files and all(np.array_equal(za[k], zb[k]) for k in za.files)
        ta, tb = (json.loads((d / "train.json").read_text()) for d in (a, b))
        assert {k: v for k, v in ta.items() if k not in VOLATILE} == {k: v for k, v in tb.items() if k not in VOLATILE}
        ca, cb = ((d / "learning_curve.csv").read_text().splitlines() for d in (a, b))
        drop_wall = (
            [[x for i, x in enumerate(line.split(",")) if i != 1] for line in ca],
            [[x for i, x in enumerate(line.split(",")) if i != 1] for line in cb],
        )
        assert drop_wall[0] == drop_wall[1]
    za_doc, zb_doc = (json.loads((tmp_path / e / "zoo.json").read_text()) for e in ("local", "ray"))
    assert (
        za_doc["configs"]["ppo_normalized"]["overall_score_cm"]
        == zb_doc["configs"]["ppo_normalized"]["overall_score_cm"]
    )
