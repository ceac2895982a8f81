"""How much of the lookahead oracle's lead comes from seeing the coming targets (issue 24,
targets; docs/baselines.md, oracle_lookahead, Information): the normalized score's 1,
``oracle_lookahead``, scores each candidate setting over the scenario's next hops with
their targets, random ones included, which no agent sees (its observation has the coming
hop's target only). The same search with the horizon holding the coming hop's target
(``baselines.make("oracle_lookahead", preview="held")``) is flown beside it, the greedy
``oracle`` and the anchor ``paper_1d``, on the leaderboard's scenarios and seeds.

    python -m research.oracle_information --out results/learned/oracle_information

writes ``<out>.md`` and ``<out>.json``; progress on stderr. Scores are the leaderboard's
(``hopper_env.bench.leaderboard.cells`` over the harness's ``run_episode``), and every
policy's per-seed scores that the committed ``results/leaderboard/leaderboard.json`` also
holds are compared with it bit for bit. ``--workers N`` runs N episodes at a time.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from pathlib import Path
from typing import Any

from hopper_env import baselines
from hopper_env.bench import leaderboard as lb
from hopper_env.bench.episode import RunResult
from hopper_env.bench.provenance import git_commit, versions
from hopper_env.bench.referee import run_episode
from hopper_env.bench.reports import fmt

ROOT = Path(__file__).resolve().parent.parent
HELD = "research.oracle_information:HeldTargetLookahead"
POLICIES = (lb.NORMALIZED_ZERO, "oracle", lb.NORMALIZED_ONE, HELD)
SEEDS = tuple(range(10))
#: The from-scratch zoo config the issue's 0.95 target is about, read off the committed board.
FROM_SCRATCH = "zoo:ppo_normalized"


class HeldTargetLookahead(baselines.OracleLookaheadPolicy):
    """``oracle_lookahead`` whose horizon knows the coming hop's target only."""

    name = "oracle_lookahead_held"

    def __init__(self) -> None:
        super().__init__(preview="held")


def _run(job: tuple[str, str, int]) -> RunResult:
    return run_episode(*job)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/learned/oracle_information", help="output path without suffix")
    ap.add_argument("--workers", type=int, default=1, help="episodes at a time (default 1)")
    args = ap.parse_args(argv)
    jobs = [(sc, p, seed) for sc in lb.SCENARIOS for p in POLICIES for seed in SEEDS]
    t0 = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        results = []
        for i, r in enumerate(pool.imap(_run, jobs), 1):
            results.append(r)
            if i % len(SEEDS) == 0:
                print(f"{r.scenario} {r.policy}: done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    table = lb.cells(results)
    doc = {
        "command": f"python -m research.oracle_information --out {args.out}",
        "git_commit": git_commit(),
        "versions": versions(),
        "seeds": list(SEEDS),
        "lookahead_horizon": baselines.LOOKAHEAD_HORIZON,
        "matches_leaderboard": matches_leaderboard(table),
        "held_equals_greedy": held_equals_greedy(table),
        "wall_s": round(time.perf_counter() - t0, 1),
        "cells": table,
        "normalized": normalized(table),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(doc, indent=2) + "\n")
    out.with_suffix(".md").write_text(markdown(doc))
    print(f"wrote {out}.md and {out}.json", file=sys.stderr)
    return 0


def _board() -> dict[str, Any]:
    doc: dict[str, Any] = json.loads((ROOT / "results" / "leaderboard" / "leaderboard.json").read_text())
    return doc


def matches_leaderboard(table: list[dict[str, Any]]) -> dict[str, bool]:
    """Per policy the board also has: whether every per-seed score equals the board's."""
    board = {(c["policy"], c["scenario"]): c for c in _board()["cells"]}
    out: dict[str, bool] = {}
    for c in table:
        b = board.get((c["policy"], c["scenario"]))
        if b is not None:
            same = c["tracking_score_cm"] == b["tracking_score_cm"] and c["seeds"] == b["seeds"]
            out[c["policy"]] = out.get(c["policy"], True) and same
    return out


def held_equals_greedy(table: list[dict[str, Any]]) -> list[str]:
    """The scenarios where the held-target search's per-seed scores equal the greedy
    oracle's, to the bit."""
    cells = {(c["policy"], c["scenario"]): c for c in table}
    return [
        s for s in lb.SCENARIOS if cells[(HELD, s)]["tracking_score_cm"] == cells[("oracle", s)]["tracking_score_cm"]
    ]


def normalized(table: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per policy and scenario, the leaderboard's normalized score, the from-scratch zoo
    config's included (from the committed board's cells)."""
    zoo = [c for c in _board()["cells"] if c["policy"] == FROM_SCRATCH]
    rows = [dict(c) for c in [*table, *zoo]]
    lb.normalize(rows)
    out: dict[str, dict[str, float]] = {}
    for c in rows:
        out.setdefault(c["policy"], {})[c["scenario"]] = c["normalized"]
    for scores in out.values():
        scores["mean"] = sum(scores[s] for s in lb.SCENARIOS) / len(lb.SCENARIOS)
    return out


def markdown(doc: dict[str, Any]) -> str:
    cells = {(c["policy"], c["scenario"]): c for c in doc["cells"]}
    norm = doc["normalized"]
    scen = list(lb.SCENARIOS)
    names = {HELD: "`oracle_lookahead`, held target", **{p: f"`{p}`" for p in POLICIES if p != HELD}}
    names[FROM_SCRATCH] = f"`{FROM_SCRATCH}` (committed board)"
    lines = [
        "# What the lookahead oracle knows: the coming targets",
        "",
        f"Made by `{doc['command']}` (commit {doc['git_commit']}, {doc['wall_s']:.0f} s); seeds "
        f"{doc['seeds'][0]}-{doc['seeds'][-1]}; horizon H = {doc['lookahead_horizon']} hops "
        "(docs/baselines.md, oracle_lookahead, Information). `held target`: the same search with "
        "every hop of the horizon at the coming hop's target, the one target an agent observes.",
        "Per-seed scores equal to the committed leaderboard's, to the bit: "
        + ", ".join(f"`{p}` {v}" for p, v in doc["matches_leaderboard"].items())
        + ".",
        f"The held-target search's per-seed scores equal the greedy `oracle`'s, to the bit, on "
        f"{len(doc['held_equals_greedy'])} of the {len(lb.SCENARIOS)} scenarios"
        + (f" ({', '.join(doc['held_equals_greedy'])})" if doc["held_equals_greedy"] else "")
        + (
            ": on these the whole of the lookahead's lead over the greedy oracle comes from the "
            "targets it is shown before they come."
            if doc["held_equals_greedy"] == list(lb.SCENARIOS)
            else "."
        ),
        "",
        "Tracking score (cm, mean over the seeds):",
        "",
        "| policy | " + " | ".join(scen) + " |",
        "|---|" + "---:|" * len(scen),
    ]
    for p in POLICIES:
        lines.append(f"| {names[p]} | " + " | ".join(fmt(cells[(p, s)]["score_cm"]) for s in scen) + " |")
    lines += [
        "",
        f"Normalized score (0 `{lb.NORMALIZED_ZERO}`, 1 `{lb.NORMALIZED_ONE}`, as on the leaderboard):",
        "",
        "| policy | mean | " + " | ".join(scen) + " |",
        "|---|---:|" + "---:|" * len(scen),
    ]
    for p in [*POLICIES[1:], FROM_SCRATCH]:
        if p in norm:
            row = norm[p]
            lines.append(f"| {names[p]} | {row['mean']:.3f} | " + " | ".join(f"{row[s]:.3f}" for s in scen) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
