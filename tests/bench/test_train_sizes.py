"""Sizes inside their ranges that cannot fit in memory are one line and exit 2, before
anything is allocated (issue 34, case 14; docs/harness.md, Guarantees): SAC's replay
buffer, a network too wide for torch, ``tune --popsize``, and the same sizes through
``zoo``. The cap is a fraction of physical memory (bench/memory.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import ZOO_TINY, bench
from conftest import one_line_exit_2 as refused
from hopper_env.bench import memory, train

ROOT = Path(__file__).resolve().parents[2]
TRAIN = ["train", "--scenario", "vertical_short", "--n-envs", "2", "--eval-seeds", "90", "--quiet"]
TRAIN += ["--timesteps", "256", "--eval-every", "128"]
WIDE = 'policy_kwargs={"net_arch": [100000, 100000]}'


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--algo", "sac", "--hyper", "buffer_size=2147483647"], "buffer_size must be in [1, "),
        (["--algo", "td3", "--hyper", "buffer_size=2147483647"], "buffer_size must be in [1, "),
        (["--hyper", WIDE], "net_arch [100000, 100000] needs about"),
        (["--algo", "sac", "--hyper", WIDE], "each width must be in [1, "),
        (["--hyper", "n_steps=2147483647"], "n_steps must be in [1, "),
        (["--hyper", 'policy_kwargs={"net_arch": [0]}'], "net_arch must be a list of at most"),
    ],
)
def test_train_refuses_a_size_that_cannot_fit_before_allocating(extra: list[str], needle: str, tmp_path: Path) -> None:
    out = tmp_path / "run"
    refused(bench(*TRAIN, *extra, "--out", str(out)), needle)
    assert not out.exists()


def test_the_refused_range_is_the_one_that_fits() -> None:
    cap = memory.cap_bytes()
    hyper = {**train.DEFAULTS["sac"], "buffer_size": 2**31 - 1}
    with pytest.raises(Exception, match=r"buffer_size must be in \[1, (\d+)\]") as e:
        memory.check_train("sac", hyper, 12)
    top = int(str(e.value).rsplit("[1, ", 1)[1].split("]")[0])
    assert sum(memory.train_bytes("sac", {**hyper, "buffer_size": top}, 12).values()) <= cap
    assert sum(memory.train_bytes("sac", {**hyper, "buffer_size": top + 1}, 12).values()) > cap
    # The shipped defaults fit with room to spare.
    for algo in train.ALGOS:
        assert sum(memory.train_bytes(algo, train.DEFAULTS[algo], 12).values()) < 2**30


def test_tune_refuses_a_popsize_that_cannot_fit(tmp_path: Path) -> None:
    out = tmp_path / "t.json"
    argv = ["tune", "--family", "apex_feedback", "--scenario", "vertical_short", "--train-seeds", "100"]
    p = bench(*argv, "--generations", "1", "--popsize", "1000000", "--quiet", "--out", str(out))
    refused(p, "--popsize must be in [2, ")
    assert not out.exists()


def test_zoo_refuses_the_size_before_any_run_trains(tmp_path: Path) -> None:
    cfg = tmp_path / "sac_big.json"
    doc = json.loads((ROOT / "configs" / "rl" / "sac_normalized.json").read_text())
    doc["hyper"]["buffer_size"] = 2**31 - 1
    cfg.write_text(json.dumps(doc))
    tiny = [a for a in ZOO_TINY if a not in ("--hyper", "n_steps=64", "batch_size=64")]
    p = bench("zoo", "--config", str(cfg), "--seeds", "100", *tiny, "--out", str(tmp_path / "z"))
    refused(p, "buffer_size must be in [1, ")
    assert not (tmp_path / "z").exists()
