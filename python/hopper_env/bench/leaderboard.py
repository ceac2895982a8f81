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

from hopper_env.bench.episode import PRIVILEGED_MARK, RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.reports import fmt
from hopper_env.bench.seeds import check_held_out, seeds_text
from hopper_env.bench.stats import bootstrap_ci
from hopper_env.bench.stats import t_interval as stats_t_interval

#: The scenarios of the leaderboard, in column order (docs/harness.md, Leaderboard,
#: Protocol): each draws from its seed, the paper's runs through a seeded drop height.
SCENARIOS = (
    "vertical_seeded",
    "lateral_050_seeded",
    "lateral_045_seeded",
    "vertical_noisy",
    "vertical_mismatch_seeded",
    "random_targets",
)
#: Protocol 1's scenarios: the four without the suffix drew nothing from their seed.
SCENARIOS_V1 = ("vertical", "lateral_050", "lateral_045", "vertical_noisy", "vertical_mismatch", "random_targets")
#: Scored seeds by default: held out from every tuning and training run (those use 100+).
DEFAULT_SEEDS = tuple(range(10))
#: Fewest seeds a leaderboard accepts: an interval from fewer says little.
MIN_SEEDS = 5
#: The bootstrap's resampling seed (fixed, so that the table regenerates to the bit).
BOOTSTRAP_SEED = 20261213
#: The files ``leaderboard`` writes into ``--out`` (with ``summary.json``).
FILES = ("leaderboard.md", "leaderboard.json", "leaderboard.png")
#: The normalized score's anchors (docs/harness.md, Leaderboard, Normalized score): 0 is
#: the published controller as printed, 1 the lookahead oracle (docs/baselines.md,
#: oracle_lookahead), per scenario; fixed by the protocol version.
NORMALIZED_ZERO = "paper_1d"
NORMALIZED_ONE = "oracle_lookahead"
#: The leaderboard's protocol (docs/harness.md, Leaderboard, Protocol). 1: every
#: scenario on every seed. 2: every default scenario draws from its seed (`SCENARIOS`);
#: a given one that draws nothing from it (``scenarios.draws_from_seed``) is scored
#: once, on the first seed; zoo actors are ranked per config with intervals over
#: training seeds.
PROTOCOL_VERSION = 2
#: Where the zoo's actors are (``hopper-bench zoo``): ``<config>/seed_<n>/actor.npz``.
ZOO_DIR = Path("results") / "learned" / "zoo"
ZOO_PREFIX = "zoo:"


def shipped_policies(root: Path) -> list[str]:
    """The baselines (every reading included), then the tuned parameter files of
    ``results/tuned/`` and the exported actors of ``results/learned/`` under `root`, in
    a fixed order."""
    from hopper_env import baselines

    specs = list(baselines.NAMES)
    specs += [f"tuned:{p.as_posix()}" for p in sorted((root / "results" / "tuned").glob("*.json"))]
    specs += [f"learned:{p.as_posix()}" for p in sorted((root / "results" / "learned").glob("*/actor.npz"))]
    specs += [f"learned:{p.as_posix()}" for p in sorted((root / ZOO_DIR).glob("*/seed_*/actor.npz"))]
    return specs


def zoo_config(spec: str) -> str | None:
    """The zoo config of a ``learned:.../<config>/seed_<n>/actor.npz`` spec, else None."""
    kind, _, path = spec.partition(":")
    p = Path(path)
    if kind != "learned" or p.name != "actor.npz" or not p.parent.name.startswith("seed_"):
        return None
    return p.parent.parent.name if p.parent.parent.parent.name == ZOO_DIR.name else None


def scored_seeds(text: str, seeds: Sequence[int]) -> list[int]:
    """The seeds a scenario (its JSON `text`) is scored on under protocol 2: all of
    them, or the first alone when it draws nothing from its seed."""
    from hopper_env.scenarios import draws_from_seed

    return list(seeds) if draws_from_seed(text) else list(seeds[:1])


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
        "protocol_version": PROTOCOL_VERSION,
        "seed_free_scenarios": [sc for sc in scenarios if len(scored_seeds(texts[sc], seeds)) == 1],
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
                "privileged": any(getattr(r, "privileged", False) for r in rs),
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


def t_interval(values: Sequence[float]) -> tuple[float, float]:
    """``stats.t_interval`` of `values` over training seeds, NaN where it has none
    (fewer than two), as ``bootstrap_interval``."""
    lo, hi = stats_t_interval(values)
    return (math.nan if lo is None else lo, math.nan if hi is None else hi)


def aggregate_zoo(table: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(board cells, zoo seed cells): each zoo config's actors (one per training seed)
    become one ``zoo:<config>`` cell per scenario, the mean of the seeds' cell scores
    with a t-interval over training seeds; the seeds' own cells are returned apart."""
    board: list[dict[str, Any]] = []
    by_config: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for c in table:
        config = zoo_config(c["policy"])
        if config is None:
            board.append(c)
        else:
            by_config.setdefault((config, c["scenario"]), []).append(c)
    seed_cells = [c for cs in by_config.values() for c in cs]
    for (config, scenario), cs in by_config.items():
        scores = [c["score_cm"] for c in cs]
        norms = [c["normalized"] for c in cs]
        board.append(
            {
                "policy": ZOO_PREFIX + config,
                "scenario": scenario,
                "action_mode": cs[0]["action_mode"],
                "training_runs": [c["policy"] for c in cs],
                "seeds": cs[0]["seeds"],
                "tracking_score_cm": scores,
                "score_cm": float(np.mean(scores)),
                "ci95_cm": list(t_interval(scores)),
                "interval": "training seeds",
                "falls": sum(c["falls"] for c in cs),
                "hops_lost": sum(c["hops_lost"] for c in cs),
                "mean_abs_error_cm": _mean([c["mean_abs_error_cm"] for c in cs]),
                "mean_rel_error_pct": _mean([c["mean_rel_error_pct"] for c in cs]),
                "max_abs_error_cm": max(c["max_abs_error_cm"] for c in cs),
                "clipped_actions": sum(c["clipped_actions"] for c in cs),
                "normalized": None if any(n is None for n in norms) else float(np.mean(norms)),
            }
        )
    return board, seed_cells


#: The two tracks of a board: a policy that reads the simulator (``needs_env``: the
#: oracles, a user policy that asks for it) is ranked in the privileged one, never among
#: the observation-only controllers (docs/harness.md, The referee and the contestant).
TRACKS = ("observation", "privileged")


def ranking(table: Sequence[Mapping[str, Any]], scenarios: Sequence[str]) -> list[dict[str, Any]]:
    """Policies by the mean of their cell scores over `scenarios` (best first), ranked
    within their track (`TRACKS`): the observation-only ones first, then the privileged
    ones; ties keep the order of the policy list."""
    by_policy: dict[str, dict[str, Mapping[str, Any]]] = {}
    for c in table:
        by_policy.setdefault(c["policy"], {})[c["scenario"]] = c
    rows: list[dict[str, Any]] = []
    for policy, cs in by_policy.items():
        overall = float(np.mean([cs[s]["score_cm"] for s in scenarios]))
        normalized = [x for x in (cs[s].get("normalized") for s in scenarios) if x is not None]
        norm_mean = float(np.mean(normalized)) if len(normalized) == len(scenarios) else None
        row = {
            "policy": policy,
            "track": TRACKS[1] if any(c.get("privileged") for c in cs.values()) else TRACKS[0],
            "overall_score_cm": overall,
            "normalized_mean": norm_mean,
            "falls": sum(cs[s]["falls"] for s in scenarios),
            "clipped_actions": sum(cs[s]["clipped_actions"] for s in scenarios),
        }
        runs = cs[scenarios[0]].get("training_runs")
        if runs:
            # Per training seed: its overall, the mean over the scenarios of its cells.
            per_seed = np.mean([cs[s]["tracking_score_cm"] for s in scenarios], axis=0)
            row.update(training_runs=len(runs), overall_ci95_cm=list(t_interval(per_seed.tolist())))
        rows.append(row)
    rows.sort(key=lambda r: (TRACKS.index(r["track"]), r["overall_score_cm"]))
    for track in TRACKS:
        for i, r in enumerate((r for r in rows if r["track"] == track), 1):
            r["rank"] = i
    return rows


def track_label(label: str, row: Mapping[str, Any]) -> str:
    """A row's label, marked when it is in the privileged track."""
    return f"{label} ({PRIVILEGED_MARK})" if row.get("track") == TRACKS[1] else label


def _label(spec: str, runs: int | None = None) -> str:
    """A short row label: a file policy by its file, a baseline by its name; a learned
    or tuned row says how many training runs it stands for (`runs`, default one)."""
    kind, _, path = spec.partition(":")
    if kind == ZOO_PREFIX[:-1]:
        n = runs or 1
        return f"{spec} ({n} training seed{'s' if n > 1 else ''})"
    if kind in ("tuned", "learned") and path:
        p = Path(path)
        config = zoo_config(spec)
        if config is not None:
            return f"zoo:{config}/{p.parent.name}"
        name = p.parent.name if p.name == "actor.npz" else p.stem
        return f"{kind}:{name} (1 {'training seed' if kind == 'learned' else 'tuning run'})"
    return spec


def markdown(
    table: Sequence[Mapping[str, Any]],
    ranks: Sequence[Mapping[str, Any]],
    scenarios: Sequence[str],
    meta: Mapping[str, Any],
    seed_cells: Sequence[Mapping[str, Any]] = (),
) -> str:
    cell = {(c["policy"], c["scenario"]): c for c in table}
    seeds = meta["seeds"]
    seed_free = set(meta.get("seed_free_scenarios", ()))
    heads = [f"{s}*" if s in seed_free else s for s in scenarios]
    lines = [
        "# Leaderboard",
        "",
        f"Generated by `{meta['command']}` (docs/harness.md, Leaderboard), protocol "
        f"{meta.get('protocol_version', 1)}. Tracking score",
        "(cm; docs/ci.md, Tracking score): the mean absolute apex error over the scored hops,",
        "every hop lost to a fall charged 100 cm; each cell is the mean over seeds "
        f"{seeds_text(seeds)} with its 95 % bootstrap interval",
        "in brackets, and `(N falls)` when any seed fell. A scenario marked `*` draws nothing from",
        f"its seed (no noise, jitter or random targets): it is scored once, on seed {seeds[0]}, and its",
        "cells have no interval. A `zoo:` row is a hyperparameter file trained from several seeds",
        "(`hopper-bench zoo`): its cells are the mean over the training seeds of each actor's cell,",
        "in brackets the 95 % Student-t interval over training seeds; other learned and tuned",
        "rows are one training run. Ranked by the mean of the cell scores over the scenarios.",
        f"`normalized`: the mean over the scenarios of (score(`{NORMALIZED_ZERO}`) - score) /",
        f"(score(`{NORMALIZED_ZERO}`) - score(`{NORMALIZED_ONE}`)), per scenario below: 0 is the",
        f"paper's controller as printed, 1 the lookahead oracle (`{NORMALIZED_ONE}`, a search over",
        "the next hops on copies of the simulator; the greedy `oracle` is a row of its own and",
        "scores below 1 where the lookahead finds better); `–` where an anchor is not on the board.",
        f"hopper_env {meta['package_version']}, plant version {meta['plant_version']}, "
        f"commit {meta['git_commit'] or 'unknown'}.",
        "",
    ]
    head = [
        "| rank | policy | normalized | overall | " + " | ".join(heads) + " |",
        "|---:|---|---:|---:|" + "---:|" * len(scenarios),
    ]
    lines += _ranked_rows(ranks, cell, scenarios, head)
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
        row = [f"`{track_label(_label(r['policy'], r.get('training_runs')), r)}`"]
        row += [fmt(cell[(r["policy"], s)].get("normalized"), 3) for s in scenarios]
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
        row = [f"`{track_label(_label(r['policy'], r.get('training_runs')), r)}`"]
        for s in scenarios:
            c = cell[(r["policy"], s)]
            row.append(f"{fmt(c['mean_abs_error_cm'])} / {fmt(c['mean_rel_error_pct'], 2)} / {c['clipped_actions']}")
        lines.append("| " + " | ".join(row) + " |")
    lines += _zoo_seed_lines(seed_cells, scenarios, heads)
    labels = {
        _label(r["policy"]): r["policy"]
        for r in ranks
        if _label(r["policy"]) != r["policy"] and not r["policy"].startswith(ZOO_PREFIX)
    }
    if labels:
        lines += ["", "Policy files: " + ", ".join(f"`{k}` = `{v}`" for k, v in labels.items()) + "."]
    return "\n".join(lines) + "\n"


def _ranked_rows(
    ranks: Sequence[Mapping[str, Any]],
    cell: Mapping[tuple[str, str], Mapping[str, Any]],
    scenarios: Sequence[str],
    head: Sequence[str],
) -> list[str]:
    """The ranking table: the observation-only rows, then the privileged track's under
    a heading and a table of their own."""
    lines = list(head)
    track = TRACKS[0]
    for r in ranks:
        if r.get("track", TRACKS[0]) != track:
            track = r["track"]
            lines += [
                "",
                f"Privileged track ({PRIVILEGED_MARK}): the policies that read the simulator, ranked apart,",
                "never among the observation-only controllers above (docs/harness.md, The referee and the",
                "contestant).",
                "",
                *head,
            ]
        norm = r.get("normalized_mean")
        overall = fmt(r["overall_score_cm"])
        if "overall_ci95_cm" in r:
            overall += f" [{fmt(r['overall_ci95_cm'][0])}, {fmt(r['overall_ci95_cm'][1])}]"
        label = track_label(_label(r["policy"], r.get("training_runs")), r)
        row = [str(r["rank"]), f"`{label}`", fmt(norm, 3), overall]
        for s in scenarios:
            c = cell[(r["policy"], s)]
            lo, hi = c["ci95_cm"]
            same = lo == hi or (math.isnan(lo) and math.isnan(hi))
            text = fmt(c["score_cm"]) if same else f"{fmt(c['score_cm'])} [{fmt(lo)}, {fmt(hi)}]"
            if c["falls"]:
                text += f" ({c['falls']} falls)"
            row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    return lines


def _zoo_seed_lines(
    seed_cells: Sequence[Mapping[str, Any]], scenarios: Sequence[str], heads: Sequence[str]
) -> list[str]:
    """The section listing each zoo config's actors by training seed (none without)."""
    if not seed_cells:
        return []
    by_seed = {(c["policy"], c["scenario"]): c for c in seed_cells}
    lines = [
        "",
        "## Zoo actors by training seed",
        "",
        "Each `zoo:` row's actors, one per training seed (`results/learned/zoo/<config>/seed_<n>/`).",
        "",
        "| actor | overall | " + " | ".join(heads) + " |",
        "|---|---:|" + "---:|" * len(scenarios),
    ]
    for spec in dict.fromkeys(c["policy"] for c in seed_cells):
        cs = [by_seed[(spec, s)] for s in scenarios]
        row = [f"`{_label(spec)}`", fmt(float(np.mean([c["score_cm"] for c in cs])))]
        row += [fmt(c["score_cm"]) + (f" ({c['falls']} falls)" if c["falls"] else "") for c in cs]
        lines.append("| " + " | ".join(row) + " |")
    return lines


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
    ticks = [f"{r['rank']}. {_label(r['policy'], r.get('training_runs'))}" for r in ranks]
    ax.set_yticks(range(len(ranks)), ticks, fontsize=8)
    fig.colorbar(im, ax=ax, label="tracking score, cm (log scale)")
    ax.set_title("Tracking score by policy and scenario (mean over held-out seeds)", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def leaderboard_json(
    table: Sequence[Mapping[str, Any]],
    ranks: Sequence[Mapping[str, Any]],
    meta: Mapping[str, Any],
    seed_cells: Sequence[Mapping[str, Any]] = (),
) -> str:
    from hopper_env.bench.output import strict_json

    doc = {
        "format": "hopper_env.leaderboard/1",
        **meta,
        "ranking": list(ranks),
        "cells": list(table),
        "zoo_seed_cells": list(seed_cells),
    }
    return json.dumps(strict_json(doc), indent=2, allow_nan=False) + "\n"
