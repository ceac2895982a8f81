"""``hopper-bench leaderboard`` on a small grid (docs/harness.md, Leaderboard)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hopper_env.bench import leaderboard as lb
from hopper_env.bench.cli import main

SEEDS = "0-4"
GRID = ["--scenario", "vertical_short", "--scenario", "vertical_noisy"]
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def board(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """fixed, exact_td_1d and a policy that bottoms out on its first hop."""
    mod = tmp_path_factory.mktemp("mod")
    (mod / "lb_faller.py").write_text("def policy(obs):\n    return 0.15\n")
    out = tmp_path_factory.mktemp("lb") / "board"
    policies = ["--policy", "fixed", "--policy", "exact_td_1d", "--policy", "lb_faller:policy"]
    # A module-scoped fixture has no `monkeypatch`; its context undoes the path on exit.
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(mod))
        argv = ["leaderboard", "--no-shipped", *policies, *GRID, "--seeds", SEEDS, "--workers", "1", "--quiet"]
        assert main([*argv, "--out", str(out)]) == 0
    return out


def test_the_board_has_every_cell_with_its_seeds_and_files(board: Path) -> None:
    assert sorted(p.name for p in board.iterdir()) == sorted(
        [*lb.FILES, "summary.json", ".hopper-bench-manifest.jsonl"]
    )
    doc = json.loads((board / "leaderboard.json").read_text())
    cells = {(c["policy"], c["scenario"]): c for c in doc["cells"]}
    assert len(cells) == 6 and doc["seeds"] == [0, 1, 2, 3, 4]
    assert set(doc["scenarios"]) == {"vertical_short", "vertical_noisy"}
    runs = json.loads((board / "summary.json").read_text())["runs"]
    # Protocol 2: vertical_short draws nothing from its seed, so it is scored once.
    assert doc["protocol_version"] == 2 and doc["seed_free_scenarios"] == ["vertical_short"]
    assert len(runs) == 3 * (5 + 1)
    for c in cells.values():
        assert c["seeds"] == ([0] if c["scenario"] == "vertical_short" else [0, 1, 2, 3, 4])
        mine = [
            r["metrics"]["tracking_score_cm"]
            for r in runs
            if (r["policy"], r["scenario"]) == (c["policy"], c["scenario"])
        ]
        assert c["tracking_score_cm"] == mine
        assert c["score_cm"] == pytest.approx(np.mean(mine), rel=1e-12)
    # Noise makes the seeds differ, so the interval has width; a single run has none.
    noisy = cells[("exact_td_1d", "vertical_noisy")]
    assert noisy["ci95_cm"][0] < noisy["score_cm"] < noisy["ci95_cm"][1]
    plain = cells[("exact_td_1d", "vertical_short")]
    assert plain["ci95_cm"] == [None, None]
    md = (board / "leaderboard.md").read_text()
    assert "vertical_short* |" in md and "scored once, on seed 0" in md
    assert (board / "leaderboard.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_fall_ranks_last_whatever_its_raw_error(board: Path) -> None:
    doc = json.loads((board / "leaderboard.json").read_text())
    ranks = doc["ranking"]
    assert [r["rank"] for r in ranks] == [1, 2, 3]
    assert [r["overall_score_cm"] for r in ranks] == sorted(r["overall_score_cm"] for r in ranks)
    assert ranks[0]["policy"] == "exact_td_1d" and ranks[-1]["policy"] == "lb_faller:policy"
    faller = [c for c in doc["cells"] if c["policy"] == "lb_faller:policy"]
    assert all(c["falls"] == len(c["seeds"]) and c["hops_lost"] > 0 for c in faller)
    md = (board / "leaderboard.md").read_text()
    assert "| 1 | `exact_td_1d` |" in md and "(5 falls)" in md


def test_the_bootstrap_is_seeded_and_brackets_the_mean() -> None:
    x = np.random.default_rng(3).normal(1.0, 0.2, size=10)
    a = lb.bootstrap_interval(x)
    assert a == lb.bootstrap_interval(x)
    assert a[0] < float(np.mean(x)) < a[1]
    assert lb.bootstrap_interval([0.5] * 5) == (0.5, 0.5)


def test_the_shipped_set_holds_the_baselines_and_the_result_files() -> None:
    from hopper_env import baselines

    specs = lb.shipped_policies(ROOT)
    assert specs[: len(baselines.NAMES)] == list(baselines.NAMES)
    assert f"tuned:{(ROOT / 'results/tuned/apex_feedback.json').as_posix()}" in specs
    zoo = [s for s in specs if lb.zoo_config(s) is not None]
    assert len(zoo) == 18 and {lb.zoo_config(s) for s in zoo} == {
        p.stem for p in (ROOT / "configs" / "rl").glob("*.json")
    }


def test_training_seeds_and_too_few_seeds_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tuned = ROOT / "results/tuned/apex_feedback.json"
    train = json.loads(tuned.read_text())["train_seeds"]
    seeds = f"{train[0]}-{train[0] + 4}"
    argv = ["leaderboard", "--no-shipped", "--policy", f"tuned:{tuned}", *GRID, "--quiet", "--out", str(tmp_path / "x")]
    assert main([*argv, "--seeds", seeds]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "held-out seeds only" in err[0] and str(train[0]) in err[0]
    assert main([*argv, "--seeds", "0-3"]) == 2
    assert "at least 5 distinct seeds" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_normalized_score_runs_from_the_paper_to_the_oracle() -> None:
    def cell(policy: str, scenario: str, score: float) -> dict[str, object]:
        return {"policy": policy, "scenario": scenario, "score_cm": score, "falls": 0, "clipped_actions": 0}

    table = [cell("paper_1d", "a", 2.0), cell(lb.NORMALIZED_ONE, "a", 0.5), cell("p", "a", 1.25), cell("q", "a", 3.5)]
    table += [cell("paper_1d", "b", 1.0), cell(lb.NORMALIZED_ONE, "b", 1.0), cell("p", "b", 0.9), cell("q", "b", 1.0)]
    table += [cell("p", "c", 0.1)]  # no anchor on the board for c
    lb.normalize(table)
    got = {(c["policy"], c["scenario"]): c["normalized"] for c in table}
    assert got[("paper_1d", "a")] == 0.0 and got[(lb.NORMALIZED_ONE, "a")] == 1.0
    assert got[("p", "a")] == pytest.approx(0.5) and got[("q", "a")] == pytest.approx(-1.0)
    assert got[("p", "b")] is None and got[("p", "c")] is None  # anchors equal; anchors missing
    ranks = {r["policy"]: r for r in lb.ranking(table[:4], ["a"])}
    assert ranks["p"]["normalized_mean"] == pytest.approx(0.5)
    assert lb.ranking(table[:8], ["a", "b"])[0]["normalized_mean"] is None


def test_a_board_without_the_anchors_says_so(board: Path) -> None:
    doc = json.loads((board / "leaderboard.json").read_text())
    assert all(c["normalized"] is None for c in doc["cells"])
    md = (board / "leaderboard.md").read_text()
    assert "| rank | policy | normalized | overall |" in md and "| 1 | `exact_td_1d` | – |" in md
    assert "## Normalized scores" in md


def test_a_zoo_config_is_one_row_with_an_interval_over_training_seeds() -> None:
    from scipy import stats

    def cell(policy: str, scenario: str, score: float) -> dict[str, object]:
        return {
            "policy": policy,
            "scenario": scenario,
            "action_mode": "normalized",
            "seeds": [0, 1],
            "tracking_score_cm": [score, score],
            "score_cm": score,
            "ci95_cm": [score, score],
            "falls": 0,
            "hops_lost": 0,
            "mean_abs_error_cm": score,
            "mean_rel_error_pct": 1.0,
            "max_abs_error_cm": score,
            "clipped_actions": 0,
            "normalized": 1.0 - score,
        }

    zoo = [f"learned:results/learned/zoo/ppo_x/seed_{s}/actor.npz" for s in (100, 200, 300)]
    one = "learned:results/learned/ppo_residual/actor.npz"
    scores = {"a": [0.5, 0.7, 0.9], "b": [0.2, 0.2, 0.5]}
    table = [cell(spec, sc, scores[sc][i]) for i, spec in enumerate(zoo) for sc in "ab"]
    table += [cell(one, sc, 0.6) for sc in "ab"]
    board, seed_cells = lb.aggregate_zoo(table)
    assert len(seed_cells) == 6 and {c["policy"] for c in board} == {"zoo:ppo_x", one}
    row_a = next(c for c in board if c["policy"] == "zoo:ppo_x" and c["scenario"] == "a")
    x = np.array(scores["a"])
    half = stats.t.ppf(0.975, 2) * x.std(ddof=1) / np.sqrt(3)
    assert row_a["score_cm"] == pytest.approx(0.7) and row_a["ci95_cm"] == pytest.approx([0.7 - half, 0.7 + half])
    assert row_a["normalized"] == pytest.approx(0.3) and row_a["interval"] == "training seeds"
    ranks = lb.ranking(board, ["a", "b"])
    zoo_row = next(r for r in ranks if r["policy"] == "zoo:ppo_x")
    overall = (x + np.array(scores["b"])) / 2
    assert zoo_row["training_runs"] == 3 and zoo_row["overall_score_cm"] == pytest.approx(overall.mean())
    lo, hi = zoo_row["overall_ci95_cm"]
    assert lo < overall.mean() < hi
    meta = {"command": "c", "seeds": [0, 1], "package_version": "0", "plant_version": 4, "git_commit": None}
    md = lb.markdown(board, ranks, ["a", "b"], meta, seed_cells)
    assert "`zoo:ppo_x (3 training seeds)`" in md and "`learned:ppo_residual (1 training seed)`" in md
    assert "## Zoo actors by training seed" in md and "`zoo:ppo_x/seed_300` | 0.700 | 0.900 | 0.500 |" in md
