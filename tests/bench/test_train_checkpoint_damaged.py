"""A damaged ``train --resume`` checkpoint is one line and exit 2 (issue 34, case 12;
docs/harness.md, Resuming a run): read member by member with their names checked, so
that a member named ``kept/../../x`` is refused before anything is written, and every
missing field or member, or one that does not unpickle, is named. The damaged files
are listed in the directory's manifest, as a run directory copied whole would list
them, so that the checkpoint's reader (not the ownership check) meets them."""

from __future__ import annotations

import io
import json
import tempfile
import uuid
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from conftest import bench
from conftest import one_line_exit_2 as refused
from hopper_env.bench import checkpoint, output, train
from hopper_env.bench.cli import main

# 64 steps x 2 envs a rollout: evaluations at 128 and 256 hops.
ARGV = ["train", "--scenario", "vertical_short", "--n-envs", "2", "--eval-seeds", "90", "--quiet"]
ARGV += ["--timesteps", "256", "--eval-every", "128", "--hyper", "n_steps=64", "--hyper", "batch_size=64"]


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    """The members of a real checkpoint: a run stopped in its second evaluation."""
    out = tmp_path_factory.mktemp("ckpt") / "run"
    real = train.evaluate
    calls = [0]

    def evaluate(*a: Any, **k: Any) -> Any:
        calls[0] += 1
        if calls[0] == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    with pytest.MonkeyPatch.context() as m:
        m.setattr(train, "evaluate", evaluate)
        assert main([*ARGV, "--out", str(out)]) == 130
    with zipfile.ZipFile(out / checkpoint.FILE) as z:
        return {n: z.read(n) for n in z.namelist()}


def _zip(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buf.getvalue()


def _resume(tmp_path: Path, data: bytes) -> Any:
    out = tmp_path / "run"
    out.mkdir()
    output.record(out, "train", checkpoint.FILE, data)
    (out / checkpoint.FILE).write_bytes(data)
    return bench(*ARGV, "--out", str(out), "--resume")


def _without_settings(m: dict[str, bytes]) -> dict[str, bytes]:
    doc = json.loads(m["state.json"])
    del doc["settings"]
    return {**m, "state.json": json.dumps(doc).encode()}


def _best_path_outside(m: dict[str, bytes]) -> dict[str, bytes]:
    doc = json.loads(m["state.json"])
    doc["state"]["best"]["path"] = "../../etc/passwd"
    return {**m, "state.json": json.dumps(doc).encode()}


DAMAGES: dict[str, tuple[Callable[[dict[str, bytes]], dict[str, bytes]], str]] = {
    "no settings": (_without_settings, "'settings'"),
    "no members": (lambda m: {}, "member 'state.json' is missing"),
    "env.pkl not a pickle": (lambda m: {**m, "env.pkl": b"not a pickle"}, "member 'env.pkl' does not load"),
    "rng.pkl not a pickle": (lambda m: {**m, "rng.pkl": b"\x80\x04junk"}, "member 'rng.pkl' does not load"),
    "model.zip missing": (lambda m: {k: v for k, v in m.items() if k != "model.zip"}, "'model.zip' is missing"),
    "an unknown member": (lambda m: {**m, "notes.txt": b"hi"}, "member 'notes.txt' is not expected"),
    "best path outside": (_best_path_outside, "'state.best.path'"),
}


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_a_damaged_checkpoint_is_one_line_naming_what_is_wrong(
    damage: str, saved: dict[str, bytes], tmp_path: Path
) -> None:
    change, needle = DAMAGES[damage]
    p = _resume(tmp_path, _zip(change(dict(saved))))
    refused(p, needle)
    assert not (tmp_path / "run" / "train.json").exists()


def test_a_member_named_outside_the_kept_directory_is_refused_before_anything_is_written(
    saved: dict[str, bytes], tmp_path: Path
) -> None:
    # Relative to the run's temporary directory (tempfile.mkdtemp): two levels up is
    # outside the temporary directories' root; a unique name, so that nothing else made it.
    name = f"hopper-test-escape-{uuid.uuid4().hex}"
    escaped = Path(tempfile.gettempdir()).parent / name
    p = _resume(tmp_path, _zip({**saved, f"kept/../../{name}": b"written outside"}))
    refused(p, f"member 'kept/../../{name}' is not expected")
    assert not escaped.exists()


def test_a_checkpoint_written_before_manifests_is_still_resumed(saved: dict[str, bytes], tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / checkpoint.FILE).write_bytes(_zip(saved))  # no manifest: a run stopped before they existed
    p = bench(*ARGV, "--out", str(out), "--resume")
    assert p.returncode == 0, p.stderr
    assert "resumed at hop 128" in p.stdout and not (out / checkpoint.FILE).exists()
    # A zip that is no checkpoint, alone in --out, is the user's.
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / checkpoint.FILE).write_bytes(_zip({"state.json": b"{}"}))
    refused(bench(*ARGV, "--out", str(tmp_path / "mine"), "--resume"), "no hopper-bench train.json")
