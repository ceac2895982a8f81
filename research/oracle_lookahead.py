"""The lookahead oracle against the greedy one (issue 24, item 9; docs/baselines.md,
oracle_lookahead): tracking score, falls and wall seconds per decision on the
leaderboard's six scenarios and seeds, and on two plant variants of ``lateral_050``
where the greedy oracle was seen to fall: the body 20 % heavier (issue 24's
measurement) and half the body inertia (``lateral_050_i_s_02``, where it slips in
``results/paper/plant_sensitivity.md``).

    python -m research.oracle_lookahead --out results/paper/oracle_lookahead

writes ``<out>.md`` and ``<out>.json``; progress on stderr.

    python -m research.oracle_lookahead --horizons --out results/paper/oracle_lookahead_horizons

instead flies ``lateral_050_i_s_02`` (seed 0; noise-free, so every seed is this
episode) under each horizon `HORIZONS` and writes the hops each lasted. Scores are the
leaderboard's (``hopper_env.bench.leaderboard.cells`` over the harness's
``run_episode``); the greedy oracle's per-seed scores are also compared to the
committed ``results/leaderboard/leaderboard.json`` bit for bit. Episodes run one after
another in this process, so that the seconds per decision (an episode's wall time over
its hops, the environment's step included) are not shared with a pool.
"""

from __future__ import annotations

import argparse
import json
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
from hopper_env.scenarios import load_scenario

ROOT = Path(__file__).resolve().parent.parent
POLICIES = ("oracle", "oracle_lookahead")
SEEDS = tuple(range(10))
#: Issue 24's plant change: the body (m_s) 20 % heavier than the nominal plant's
#: (PlantParams' default, the paper's Table III).
NOMINAL_M_S = 8.375
HEAVY_FACTOR = 1.2
HEAVY = "lateral_050_heavy"
#: The plant variants beside the leaderboard's scenarios.
VARIANTS = (HEAVY, "lateral_050_i_s_02")
#: Horizons of ``--horizons``.
HORIZONS = tuple(range(1, 9))


def heavy_scenario() -> dict[str, Any]:
    """``lateral_050`` with the body `HEAVY_FACTOR` times heavier, as the robustness
    sweep's ``plant.m_s`` axis scales it (configs/sweeps/robustness.json)."""
    sc = load_scenario("lateral_050")
    m_s = NOMINAL_M_S * HEAVY_FACTOR
    sc["name"] = HEAVY
    sc["description"] = f"lateral_050 with the body mass m_s x{HEAVY_FACTOR:g} (issue 24)."
    sc.setdefault("overrides", {})["plant"] = {"m_s": m_s}
    return sc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/paper/oracle_lookahead", help="output path without suffix")
    ap.add_argument("--horizons", action="store_true", help="the horizon sweep on lateral_050_i_s_02 instead")
    args = ap.parse_args(argv)
    if args.horizons:
        return horizons(Path(args.out))
    scenarios: list[Any] = [*lb.SCENARIOS, heavy_scenario(), "lateral_050_i_s_02"]
    results: list[RunResult] = []
    seconds: dict[tuple[str, str], float] = {}
    hops: dict[tuple[str, str], int] = {}
    for sc in scenarios:
        for policy in POLICIES:
            for seed in SEEDS:
                t0 = time.perf_counter()
                r = run_episode(sc, policy, seed)
                dt = time.perf_counter() - t0
                key = (policy, r.scenario)
                seconds[key] = seconds.get(key, 0.0) + dt
                hops[key] = hops.get(key, 0) + r.metrics["hops"]
                results.append(r)
            print(f"{r.scenario} {policy}: {seconds[key]:.1f} s", file=sys.stderr, flush=True)
    table = lb.cells(results)
    for c in table:
        key = (c["policy"], c["scenario"])
        c["seconds_per_decision"] = seconds[key] / hops[key]
    doc = {
        "command": f"python -m research.oracle_lookahead --out {args.out}",
        "git_commit": git_commit(),
        "versions": versions(),
        "seeds": list(SEEDS),
        "lookahead_horizon": baselines.LOOKAHEAD_HORIZON,
        "greedy_matches_leaderboard": greedy_matches_leaderboard(table),
        "cells": table,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(doc, indent=2) + "\n")
    out.with_suffix(".md").write_text(markdown(doc))
    print(f"wrote {out}.md and {out}.json", file=sys.stderr)
    return 0


def horizons(out: Path) -> int:
    """Hops flown on ``lateral_050_i_s_02`` (seed 0) under each horizon, and how the
    episode ended."""
    import gymnasium as gym

    import hopper_env

    rows = []
    for h in HORIZONS:
        env = gym.make(hopper_env.ENV_ID, scenario="lateral_050_i_s_02")
        policy = baselines.make("oracle_lookahead", horizon=h)
        obs, _ = env.reset(seed=0)
        t0, hops, failure = time.perf_counter(), 0, None
        while True:
            obs, _, term, trunc, info = env.step(policy(obs, env=env))
            hops += 1
            if term or trunc:
                failure = info["failure"] if term else None
                break
        rows.append({"horizon": h, "hops": hops, "failure": failure, "seconds": time.perf_counter() - t0})
        print(f"H = {h}: {hops} hops, {failure}", file=sys.stderr, flush=True)
    command = f"python -m research.oracle_lookahead --horizons --out {out}"
    doc = {"command": command, "git_commit": git_commit(), "versions": versions(), "rows": rows}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(doc, indent=2) + "\n")
    lines = [
        "# The lookahead oracle's horizon on lateral_050_i_s_02",
        "",
        f"Made by `{command}` (commit {doc['git_commit']}); seed 0 (no noise: every seed is "
        "this episode); 150 hops; H = 1 is the greedy oracle's choice whenever its root is on target.",
        "",
        "| horizon H | hops flown | ended by | wall s |",
        "|---|---|---|---|",
    ]
    lines += [f"| {r['horizon']} | {r['hops']} | {r['failure'] or 'hop limit'} | {r['seconds']:.1f} |" for r in rows]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out}.md and {out}.json", file=sys.stderr)
    return 0


def greedy_matches_leaderboard(table: list[dict[str, Any]]) -> bool | None:
    """Whether the greedy oracle's per-seed scores equal the committed board's, to the
    bit (None when the board has none of these scenarios)."""
    path = ROOT / "results" / "leaderboard" / "leaderboard.json"
    board = {(c["policy"], c["scenario"]): c for c in json.loads(path.read_text())["cells"]}
    keys = [(c["policy"], c["scenario"]) for c in table if c["policy"] == "oracle"]
    cells = {(c["policy"], c["scenario"]): c for c in table}
    pairs = [(cells[k], board[k]) for k in keys if k in board]
    if not pairs:
        return None
    return all(c["tracking_score_cm"] == b["tracking_score_cm"] and c["seeds"] == b["seeds"] for c, b in pairs)


def markdown(doc: dict[str, Any]) -> str:
    cells = {(c["policy"], c["scenario"]): c for c in doc["cells"]}
    scenarios = list(dict.fromkeys(c["scenario"] for c in doc["cells"]))
    lines = [
        "# The lookahead oracle against the greedy one",
        "",
        f"Made by `{doc['command']}` (commit {doc['git_commit']}); seeds "
        f"{doc['seeds'][0]}-{doc['seeds'][-1]}; horizon H = {doc['lookahead_horizon']} hops "
        "(docs/baselines.md, oracle_lookahead). Tracking score in cm as on the leaderboard "
        "(mean over the seeds; a run that fell is scored over the hops before the fall); "
        "falls over the seeds; wall seconds per decision, the environment's step included, "
        "one episode at a time.",
        "",
        f"The greedy oracle's per-seed scores equal the committed leaderboard's to the bit: "
        f"{doc['greedy_matches_leaderboard']}.",
        "",
        "| scenario | greedy (cm) | falls | s/decision | lookahead (cm) | falls | s/decision |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in scenarios:
        g, la = cells[("oracle", s)], cells[("oracle_lookahead", s)]
        lines.append(
            f"| {s} | {fmt(g['score_cm'], 4)} | {g['falls']} | {g['seconds_per_decision']:.4f} "
            f"| {fmt(la['score_cm'], 4)} | {la['falls']} | {la['seconds_per_decision']:.4f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
