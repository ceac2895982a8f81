"""results/learned/oracle_information (research/oracle_information.py): the committed
report says what its JSON holds, and the script's tables are made from the cells."""

from __future__ import annotations

import json
from pathlib import Path

from hopper_env.bench import leaderboard as lb
from research import oracle_information as oi

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "results" / "learned" / "oracle_information"


def test_the_committed_report_is_its_json() -> None:
    doc = json.loads(OUT.with_suffix(".json").read_text())
    assert oi.markdown(doc) == OUT.with_suffix(".md").read_text()
    assert all(doc["matches_leaderboard"].values()) and set(doc["matches_leaderboard"]) == set(oi.POLICIES[:3])
    # The claim docs/baselines.md quotes: held equals greedy on every scenario, bit for bit.
    assert doc["held_equals_greedy"] == oi.held_equals_greedy(doc["cells"]) == list(lb.SCENARIOS)
    assert doc["normalized"][oi.HELD]["mean"] == doc["normalized"]["oracle"]["mean"]
    assert round(doc["normalized"]["oracle"]["mean"], 3) == 0.955
    assert doc["normalized"][lb.NORMALIZED_ONE]["mean"] == 1.0


def test_held_equals_greedy_reads_the_per_seed_scores() -> None:
    pairs = [(p, s) for p in ("oracle", oi.HELD) for s in lb.SCENARIOS]
    cells = [{"policy": p, "scenario": s, "tracking_score_cm": [0.5, 0.25]} for p, s in pairs]
    assert oi.held_equals_greedy(cells) == list(lb.SCENARIOS)
    cells[-1]["tracking_score_cm"] = [0.5, 0.2500001]
    assert oi.held_equals_greedy(cells) == list(lb.SCENARIOS)[:-1]
