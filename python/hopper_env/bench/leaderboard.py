"""The leaderboard: every shipped policy x the benchmark's scenarios x held-out seeds,
ranked by the tracking score (docs/harness.md, Leaderboard).

A cell is one (policy, scenario): its score is the mean tracking score over the seeds
with a 95 % bootstrap interval of that mean (scipy), next to the falls and the raw
errors. The overall rank orders policies by the mean of their cell scores over the
scenarios, so every scenario weighs the same whatever its hop count.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env.bench.episode import RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.reports import fmt
from hopper_env.bench.seeds import check_held_out, seeds_text
from hopper_env.bench.stats import bootstrap_ci

#: The scenarios of the leaderboard, in column order (docs/harness.md, Leaderboard).
SCENARIOS = ("vertical", "lateral_050", "lateral_045", "vertical_noisy", "vertical_mismatch", "random_targets")
#: Scored seeds by default: held out from every tuning and training run (those use 100+).
DEFAULT_SEEDS = tuple(range(10))
#: Fewest seeds a leaderboard accepts: an interval from fewer says little.
MIN_SEEDS = 5
#: The bootstrap's resampling seed (fixed, so that the table regenerates to the bit).
BOOTSTRAP_SEED = 20261213
#: The files ``leaderboard`` writes into ``--out`` (with ``summary.json``).
FILES = ("leaderboard.md", "leaderboard.json", "leaderboard.png")
#: The normalized score's anchors (docs/harness.md, Leaderboard, Normalized score): 0 is
#: the published controller as printed, 1 the greedy oracle, per scenario.
NORMALIZED_ZERO = "paper_1d"
NORMALIZED_ONE = "oracle"


def shipped_policies(root: Path) -> list[str]:
    """The baselines (every reading included), then the tuned parameter files of
    ``results/tuned/`` and the exported actors of ``results/learned/`` under `root`, in
    a fixed order."""
    from hopper_env import baselines

    specs = list(baselines.NAMES)
    specs += [f"tuned:{p.as_posix()}" for p in sorted((root / "results" / "tuned").glob("*.json"))]
    specs += [f"learned:{p.as_posix()}" for p in sorted((root / "results" / "learned").glob("*/actor.npz"))]
    return specs


def check_seeds(seeds: Sequence[int], policies: Sequence[Any], specs: Sequence[str]) -> None:
    """At least `MIN_SEEDS` distinct seeds, none of them a seed any policy was tuned or
    trained on (its ``train_seeds``)."""
    if len(set(seeds)) < MIN_SEEDS or len(set(seeds)) != len(seeds):
        raise HarnessError(f"the leaderboard needs at least {MIN_SEEDS} distinct seeds, got {list(seeds)}")
    for policy, spec in zip(policies, specs):
        check_held_out(policy, spec, seeds, "the leaderboard")


def metadata(
    seeds: Sequence[int], scenarios: Sequence[str], texts: Mapping[str, str], specs: Sequence[str], command: str
) -> dict[str, Any]:
    """The board's provenance: versions, seeds, each scenario's hash (of its JSON
    `texts`), the policies, the command that makes it and the bootstrap's settings."""
    from hopper_env import _core
    from hopper_env.bench import stats
    from hopper_env.bench.provenance import git_commit, package_version, scenario_hash, versions

    return {
        "package_version": package_version(),
        "plant_version": _core.PLANT_VERSION,
        "git_commit": git_commit(),
        "versions": versions("numpy", "scipy", "gymnasium"),
        "seeds": list(seeds),
        "scenarios": {sc: scenario_hash(texts[sc]) for sc in scenarios},
        "policies": list(specs),
        "command": command,
        "bootstrap": {
            "confidence": stats.CONFIDENCE,
            "n_resamples": stats.N_RESAMPLES,
            "method": stats.METHOD,
            "seed": BOOTSTRAP_SEED,
        },
    }


def bootstrap_interval(values: Sequence[float]) -> tuple[float, float]:
    """The 95 % bootstrap interval of the mean of `values` (bench/stats.py), seeded with
    `BOOTSTRAP_SEED`; a point where every seed gives the same run (the scenarios without
    noise, jitter or random targets), where the bootstrap has nothing to resample."""
    lo, hi = bootstrap_ci(values, BOOTSTRAP_SEED)
    return (math.nan if lo is None else lo, math.nan if hi is None else hi)


def _mean(xs: Sequence[float | None]) -> float | None:
    vals = [x for x in xs if x is not None]
    return float(np.mean(vals)) if vals else None


def cells(results: Sequence[RunResult]) -> list[dict[str, Any]]:
    """One record per (policy, scenario) in first-seen order: the per-seed tracking
    scores, their mean and interval, falls, the raw errors (means over the seeds
    that scored any hop) and the normalized score (`normalize`)."""
    groups: dict[tuple[str, str], list[RunResult]] = {}
    for r in results:
        groups.setdefault((r.policy, r.scenario), []).append(r)
    out = []
    for (policy, scenario), rs in groups.items():
        scores = [r.metrics["tracking_score_cm"] for r in rs]
        lo, hi = bootstrap_interval(scores)
        out.append(
            {
                "policy": policy,
                "scenario": scenario,
                "action_mode": rs[0].action_mode,
                "seeds": [r.seed for r in rs],
                "tracking_score_cm": scores,
                "score_cm": float(np.mean(scores)),
                "ci95_cm": [lo, hi],
                "falls": sum(r.metrics["falls"] for r in rs),
                "hops_lost": sum(r.metrics["hops_lost"] for r in rs),
                "mean_abs_error_cm": _mean([r.metrics["mean_abs_error_cm"] for r in rs]),
                "mean_rel_error_pct": _mean([r.metrics["mean_rel_error_pct"] for r in rs]),
                "max_abs_error_cm": max((r.metrics["max_abs_error_cm"] or 0.0) for r in rs),
                "clipped_actions": sum(r.metrics["clipped_actions"] for r in rs),
            }
        )
    normalize(out)
    return out


def normalize(table: Sequence[dict[str, Any]]) -> None:
    """Sets each cell's ``normalized`` score: (score(paper_1d) - score) / (score(paper_1d)
    - score(oracle)) on its scenario, so 0 is the paper's controller and 1 the oracle;
    None where an anchor is not on the board or the anchors do not differ by 1e-9 cm."""
    anchor = {(c["policy"], c["scenario"]): c["score_cm"] for c in table}
    for c in table:
        zero = anchor.get((NORMALIZED_ZERO, c["scenario"]))
        one = anchor.get((NORMALIZED_ONE, c["scenario"]))
        gap = None if zero is None or one is None else zero - one
        c["normalized"] = None if gap is None or gap <= 1e-9 else (zero - c["score_cm"]) / gap


def ranking(table: Sequence[Mapping[str, Any]], scenarios: Sequence[str]) -> list[dict[str, Any]]:
    """Policies by the mean of their cell scores over `scenarios` (best first); ties keep
    the order of the policy list."""
    by_policy: dict[str, dict[str, Mapping[str, Any]]] = {}
    for c in table:
        by_policy.setdefault(c["policy"], {})[c["scenario"]] = c
    rows: list[dict[str, Any]] = []
    for policy, cs in by_policy.items():
        overall = float(np.mean([cs[s]["score_cm"] for s in scenarios]))
        normalized = [x for x in (cs[s].get("normalized") for s in scenarios) if x is not None]
        norm_mean = float(np.mean(normalized)) if len(normalized) == len(scenarios) else None
        rows.append(
            {
                "policy": policy,
                "overall_score_cm": overall,
                "normalized_mean": norm_mean,
                "falls": sum(cs[s]["falls"] for s in scenarios),
                "clipped_actions": sum(cs[s]["clipped_actions"] for s in scenarios),
            }
        )
    rows.sort(key=lambda r: r["overall_score_cm"])
    for i, r in enumerate(rows, 1):
        r["rank"] = i
    return rows


def _label(spec: str) -> str:
    """A short row label: a file policy by its file, a baseline by its name."""
    kind, _, path = spec.partition(":")
    if kind in ("tuned", "learned") and path:
        p = Path(path)
        return f"{kind}:{p.parent.name if p.name == 'actor.npz' else p.stem}"
    return spec


def markdown(
    table: Sequence[Mapping[str, Any]],
    ranks: Sequence[Mapping[str, Any]],
    scenarios: Sequence[str],
    meta: Mapping[str, Any],
) -> str:
    cell = {(c["policy"], c["scenario"]): c for c in table}
    seeds = meta["seeds"]
    lines = [
        "# Leaderboard",
        "",
        f"Generated by `{meta['command']}` (docs/harness.md, Leaderboard). Tracking score",
        "(cm; docs/ci.md, Tracking score): the mean absolute apex error over the scored hops,",
        "every hop lost to a fall charged 100 cm; each cell is the mean over seeds "
        f"{seeds_text(seeds)} with its 95 % bootstrap interval",
        "in brackets (a single value where every seed gives the same run), and `(N falls)`",
        "when any seed fell. Ranked by the mean of the cell scores over the scenarios.",
        f"`normalized`: the mean over the scenarios of (score(`{NORMALIZED_ZERO}`) - score) /",
        f"(score(`{NORMALIZED_ZERO}`) - score(`{NORMALIZED_ONE}`)), per scenario below: 0 is the",
        "paper's controller as printed, 1 the greedy oracle (not an upper bound: a",
        "policy may pass it); `–` where an anchor is not on the board.",
        f"hopper_env {meta['package_version']}, plant version {meta['plant_version']}, "
        f"commit {meta['git_commit'] or 'unknown'}.",
        "",
        "| rank | policy | normalized | overall | " + " | ".join(scenarios) + " |",
        "|---:|---|---:|---:|" + "---:|" * len(scenarios),
    ]
    for r in ranks:
        norm = r.get("normalized_mean")
        row = [str(r["rank"]), f"`{_label(r['policy'])}`", fmt(norm, 3), fmt(r["overall_score_cm"])]
        for s in scenarios:
            c = cell[(r["policy"], s)]
            lo, hi = c["ci95_cm"]
            text = fmt(c["score_cm"]) if lo == hi else f"{fmt(c['score_cm'])} [{fmt(lo)}, {fmt(hi)}]"
            if c["falls"]:
                text += f" ({c['falls']} falls)"
            row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        "## Normalized scores",
        "",
        f"Per scenario: 0 is `{NORMALIZED_ZERO}`, 1 is `{NORMALIZED_ONE}`, from the cell scores above.",
        "",
        "| policy | " + " | ".join(scenarios) + " |",
        "|---|" + "---:|" * len(scenarios),
    ]
    for r in ranks:
        row = [f"`{_label(r['policy'])}`"] + [fmt(cell[(r["policy"], s)].get("normalized"), 3) for s in scenarios]
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        "## Raw errors",
        "",
        "Mean absolute apex error (cm) over the hops flown, mean relative error (%), and",
        "actions the environment clipped, summed over the seeds.",
        "",
        "| policy | " + " | ".join(f"{s} abs / rel / clipped" for s in scenarios) + " |",
        "|---|" + "---:|" * len(scenarios),
    ]
    for r in ranks:
        row = [f"`{_label(r['policy'])}`"]
        for s in scenarios:
            c = cell[(r["policy"], s)]
            row.append(f"{fmt(c['mean_abs_error_cm'])} / {fmt(c['mean_rel_error_pct'], 2)} / {c['clipped_actions']}")
        lines.append("| " + " | ".join(row) + " |")
    labels = {_label(r["policy"]): r["policy"] for r in ranks if _label(r["policy"]) != r["policy"]}
    if labels:
        lines += ["", "Policy files: " + ", ".join(f"`{k}` = `{v}`" for k, v in labels.items()) + "."]
    return "\n".join(lines) + "\n"


def command_line(
    policies: Sequence[str], no_shipped: bool, scenarios: Sequence[str] | None, seeds: Sequence[int]
) -> str:
    """The command that makes this board (a module policy needs its directory on
    PYTHONPATH, which the command cannot show)."""
    parts = ["hopper-bench leaderboard"] + [f"--policy {p}" for p in policies]
    if no_shipped:
        parts.append("--no-shipped")
    parts += [f"--scenario {s}" for s in scenarios or ()]
    if list(seeds) != list(DEFAULT_SEEDS):
        parts.append(f"--seeds {seeds_text(seeds)}")
    return " ".join(parts)


def figure(table: Sequence[Mapping[str, Any]], ranks: Sequence[Mapping[str, Any]], scenarios: Sequence[str]) -> bytes:
    """A heat map of the cell scores (log colour scale), rows in rank order, each cell
    annotated with its score and falls."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    cell = {(c["policy"], c["scenario"]): c for c in table}
    data = np.array([[cell[(r["policy"], s)]["score_cm"] for s in scenarios] for r in ranks])
    fig, ax = plt.subplots(figsize=(1.6 * len(scenarios) + 3.5, 0.36 * len(ranks) + 1.6), dpi=110)
    floor = max(float(np.min(data[data > 0])) if np.any(data > 0) else 1e-3, 1e-3)
    im = ax.imshow(
        np.maximum(data, floor),
        cmap="viridis_r",
        norm=LogNorm(vmin=floor, vmax=max(float(data.max()), floor * 10)),
        aspect="auto",
    )
    for i, r in enumerate(ranks):
        for j, s in enumerate(scenarios):
            c = cell[(r["policy"], s)]
            text = f"{c['score_cm']:.3g}" + (f"\n{c['falls']} falls" if c["falls"] else "")
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="white" if data[i, j] > 1.0 else "black")
    ax.set_xticks(range(len(scenarios)), scenarios, rotation=20, ha="right", fontsize=8)
    ax.set_yticks(range(len(ranks)), [f"{r['rank']}. {_label(r['policy'])}" for r in ranks], fontsize=8)
    fig.colorbar(im, ax=ax, label="tracking score, cm (log scale)")
    ax.set_title("Tracking score by policy and scenario (mean over held-out seeds)", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def leaderboard_json(
    table: Sequence[Mapping[str, Any]], ranks: Sequence[Mapping[str, Any]], meta: Mapping[str, Any]
) -> str:
    from hopper_env.bench.output import strict_json

    doc = {"format": "hopper_env.leaderboard/1", **meta, "ranking": list(ranks), "cells": list(table)}
    return json.dumps(strict_json(doc), indent=2, allow_nan=False) + "\n"
