"""``train --out`` and ``zoo --out`` own only what they wrote (issue 34, cases 8, 13, 15;
docs/harness.md, Output files: ownership): a user's ``model.zip``, ``train.json``,
``learning_curve.csv`` or ``zoo.md`` is refused in one line (exit 2) and left as it
was, each command takes the ``--out`` lock and keeps a manifest; a hyperparameter
file's stem never names a directory outside ``--out``; a finished zoo run's
``train.json`` missing a field is one line naming the file and the field."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from conftest import ZOO_TINY, bench
from conftest import one_line_exit_2 as refused
from hopper_env.bench import output

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs" / "rl" / "ppo_residual.json"
# 64 steps x 2 envs a rollout: evaluations at 128 and 256 hops.
TRAIN = ["train", "--scenario", "vertical_short", "--n-envs", "2", "--eval-seeds", "90", "--quiet"]
TRAIN += ["--timesteps", "256", "--eval-every", "128", "--hyper", "n_steps=64", "--hyper", "batch_size=64"]
ZOO = ["zoo", "--seeds", "100", *ZOO_TINY, "--workers", "1"]


def tree(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("name", ["model.zip", "train.json", "learning_curve.csv"])
def test_train_keeps_a_users_file_in_out(name: str, tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / name).write_text("my own\n")
    refused(bench(*TRAIN, "--out", str(out)), name)
    assert tree(out) == {name: b"my own\n"}


def test_train_lists_its_outputs_and_refuses_them_once_edited(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert bench(*TRAIN, "--out", str(out)).returncode == 0
    man = output.read_manifest(out)
    assert man is not None and man[0] == "train"
    assert {"actor.npz", "model.zip", "train.json", "learning_curve.csv"} <= set(man[1])
    assert not (tmp_path / ".run.lock").exists()  # the lock is released
    (out / "train.json").write_text("{}\n")
    before = tree(out)
    refused(bench(*TRAIN, "--out", str(out)), "train.json")
    assert tree(out) == before


def test_train_takes_the_out_lock(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with output.locked(out, lambda p: None):
        refused(bench(*TRAIN, "--out", str(out)), "being written by another hopper-bench")
    assert not out.exists()


def test_zoo_keeps_a_users_report_and_run_files(tmp_path: Path) -> None:
    out = tmp_path / "zoo"
    out.mkdir()
    (out / "zoo.md").write_text("# my notes\n")
    refused(bench(*ZOO, "--config", str(CONFIG), "--out", str(out)), "zoo.md")
    (out / "zoo.md").unlink()
    run = out / "ppo_residual" / "seed_100"
    run.mkdir(parents=True)
    (run / "model.zip").write_text("my model\n")
    refused(bench(*ZOO, "--config", str(CONFIG), "--out", str(out)), "model.zip")
    assert tree(out) == {"ppo_residual/seed_100/model.zip": b"my model\n"}


def test_zoo_takes_the_out_lock(tmp_path: Path) -> None:
    out = tmp_path / "zoo"
    with output.locked(out, lambda p: None):
        refused(bench(*ZOO, "--config", str(CONFIG), "--out", str(out)), "being written by another hopper-bench")


@pytest.mark.parametrize("stem", ["..", ".hidden", "zoo.md"])
def test_a_config_stem_never_names_a_directory_outside_out(stem: str, tmp_path: Path) -> None:
    cfg = tmp_path / "cfg" / f"{stem}.json"
    cfg.parent.mkdir()
    shutil.copy(CONFIG, cfg)
    out = tmp_path / "work" / "zoo"
    refused(bench(*ZOO, "--config", str(cfg), "--out", str(out)), f"'{stem}'")
    assert not (tmp_path / "work").exists() or not any((tmp_path / "work").rglob("seed_*"))
    assert not (tmp_path / "cfg" / "seed_100").exists()


@pytest.fixture(scope="module")
def zoo_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("zoo") / "z"
    p = bench(*ZOO, "--config", str(CONFIG), "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out


def test_zoo_lists_every_file_it_writes(zoo_out: Path) -> None:
    man = output.read_manifest(zoo_out)
    assert man is not None and man[0] == "zoo"
    files = set(tree(zoo_out)) - {output.MANIFEST}
    assert files and files <= set(man[1])
    assert {"zoo.md", "zoo.json", "ppo_residual/seed_100/train.json"} <= files


@pytest.mark.parametrize("field", ["eval_seeds", "wall_time_s", "kept"])
def test_zoo_resume_names_a_missing_field_of_a_finished_run(field: str, zoo_out: Path, tmp_path: Path) -> None:
    # A directory written before manifests (as results/learned/zoo/), its record edited by hand.
    out = tmp_path / "z"
    shutil.copytree(zoo_out, out)
    (out / output.MANIFEST).unlink()
    rec = out / "ppo_residual" / "seed_100" / "train.json"
    doc = json.loads(rec.read_text())
    del doc[field]
    rec.write_text(json.dumps(doc))
    p = bench(*ZOO, "--config", str(CONFIG), "--out", str(out), "--resume")
    refused(p, f"field '{field}")
    assert str(rec) in p.stderr
