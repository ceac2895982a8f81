"""``hopper-bench zoo`` on a tiny budget (docs/harness.md, Zoo): every (file, seed) run
leaves its artefacts, the report's numbers are the runs' and their interval is over
training seeds, ``--resume`` skips exactly the finished runs, bad input is one line.
The Ray engine's bits are checked in test_engine_ray.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from conftest import ZOO_TINY
from hopper_env import learned
from hopper_env.bench import output, zoo
from hopper_env.bench.cli import main

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = [str(ROOT / "configs" / "rl" / f"{c}.json") for c in ("ppo_normalized", "ppo_residual")]
SEEDS = "100,200"
TINY = [*ZOO_TINY, "--workers", "1"]


def argv(out: Path, *extra: str, configs: list[str] = CONFIGS, seeds: str = SEEDS) -> list[str]:
    return ["zoo", *(a for c in configs for a in ("--config", c)), "--seeds", seeds, *TINY, "--out", str(out), *extra]


@pytest.fixture(scope="module")
def zoo_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("zoo") / "z"
    assert main(argv(out)) == 0
    return out


def test_every_run_leaves_its_actor_record_and_curve(zoo_out: Path) -> None:
    for config in ("ppo_normalized", "ppo_residual"):
        for seed in (100, 200):
            d = zoo_out / config / f"seed_{seed}"
            assert sorted(p.name for p in d.iterdir()) == sorted(zoo.RUN_FILES)
            doc = json.loads((d / "train.json").read_text())
            assert doc["seed"] == seed and doc["config"] == next(c for c in CONFIGS if config in c)
            assert doc["run_key"] and doc["timesteps"] >= 300
            actor = learned.load(d / "actor.npz")
            assert set(range(seed, seed + 2)) <= set(actor.train_seeds)
    top = ["ppo_normalized", "ppo_residual", *zoo.FILES, output.MANIFEST]
    assert sorted(p.name for p in zoo_out.iterdir()) == sorted(top)
    assert (zoo_out / "zoo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_report_is_the_runs_with_an_interval_over_training_seeds(zoo_out: Path) -> None:
    doc = json.loads((zoo_out / "zoo.json").read_text())
    assert doc["format"] == "hopper_env.zoo/1" and doc["train_seeds"] == [100, 200]
    c = doc["configs"]["ppo_residual"]
    assert c["algorithm"] == "PPO" and c["action"] == "residual"
    assert all(s["held_out"]["falls"] == 0 for s in c["seeds"])
    overall = [s["held_out"]["overall_score_cm"] for s in c["seeds"]]
    per = [s["held_out"]["per_scenario_cm"] for s in c["seeds"]]
    assert overall == pytest.approx([float(np.mean(list(p.values()))) for p in per], rel=1e-12)
    half = stats.t.ppf(0.975, 1) * np.std(overall, ddof=1) / np.sqrt(2)
    assert c["overall_score_cm"]["mean"] == pytest.approx(np.mean(overall))
    assert c["overall_score_cm"]["ci95"] == pytest.approx([np.mean(overall) - half, np.mean(overall) + half])
    # The anchors of the normalized score were scored on the same seeds.
    assert set(doc["anchors"]) == {"paper_1d", "oracle_lookahead"}
    assert doc["efficiency_reference"][0]["eval_seeds"] == [90]
    md = (zoo_out / "zoo.md").read_text()
    assert "| `ppo_residual` | PPO | residual |" in md and "## Sample efficiency" in md


def test_resume_skips_the_finished_runs_and_reruns_a_changed_one(
    zoo_out: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = {p: p.stat().st_mtime_ns for p in zoo_out.rglob("actor.npz")}
    capsys.readouterr()
    assert main(argv(zoo_out, "--resume")) == 0
    assert "4 of 4 runs already finished" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in zoo_out.rglob("actor.npz")} == before
    # A run whose key changed (another budget) is trained again, in its own directory.
    one = argv(zoo_out, "--resume", configs=CONFIGS[:1], seeds="100")
    one[one.index("300")] = "320"
    assert main(one) == 0
    out = capsys.readouterr().out
    assert "already finished" not in out and "[1/1] ppo_normalized seed 100" in out
    assert json.loads((zoo_out / "ppo_normalized" / "seed_100" / "train.json").read_text())["timesteps"] >= 320
    assert (zoo_out / "ppo_residual" / "seed_100" / "actor.npz").stat().st_mtime_ns == before[
        zoo_out / "ppo_residual" / "seed_100" / "actor.npz"
    ]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--seeds", "5"], "--seed"),
        (["--config", CONFIGS[0]], "both named 'ppo_normalized'"),
        (["--timesteps", "0"], "--timesteps must be at least 1"),
        (["--hyper", "n_steps=0"], "n_steps must be an integer"),
    ],
)
def test_bad_input_is_one_line_and_trains_nothing(
    extra: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = argv(tmp_path / "z")
    if extra[0] == "--config":
        args[1:1] = ["--config", str(tmp_path / "ppo_normalized.json")]
        (tmp_path / "ppo_normalized.json").write_text(Path(CONFIGS[0]).read_text())
    elif extra[0] in args:
        args[args.index(extra[0]) + 1] = extra[1]
    else:
        args += extra
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "z").exists()
