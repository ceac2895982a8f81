"""The leaderboard's 3-D section (docs/harness.md, Leaderboard, The 3-D section): the
policies that run on the 3-D plant, on the 3-D scenarios, ranked by their mean
tracking score; cells and ranks as the planar board's, without a normalized score (its
anchor, the lookahead oracle, has no 3-D version)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hopper_env.bench import leaderboard as lb
from hopper_env.bench import paper3d
from hopper_env.bench.episode import PRIVILEGED_MARK, RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.reports import fmt

#: The 3-D scenarios of the default board, in column order (each draws from its seed):
#: those of ``reproduce --3d``.
SCENARIOS_3D = paper3d.SCENARIOS_3D


#: Baselines with no 3-D version (docs/environment3d.md, Baselines on the 3-D plant).
NO_3D_VERSION = ("oracle_lookahead",)


#: Where the tuned and learned controllers made on the 3-D plant are (``hopper-bench
#: tune`` and ``train`` on 3-D scenarios): shipped in the 3-D section only.
TUNED_3D_DIR = Path("results") / "tuned3d"
LEARNED_3D_DIR = Path("results") / "learned3d"


def shipped_policies_3d(root: Path) -> list[str]:
    """The tuned parameter files of ``results/tuned3d/`` and the exported actors of
    ``results/learned3d/`` under `root`, in a fixed order."""
    specs = [f"tuned:{p.as_posix()}" for p in sorted((root / TUNED_3D_DIR).glob("*.json"))]
    return specs + [f"learned:{p.as_posix()}" for p in sorted((root / LEARNED_3D_DIR).glob("*/actor.npz"))]


def runs_on_3d(spec: str) -> bool:
    """Whether the policy `spec` runs on the 3-D plant: the baselines (a planar
    controller reads the observation's planar entries), the oracle, a tuned file tuned
    on 3-D scenarios only and an actor that takes the 3-D observation. Other tuned,
    learned and user controllers were made for the planar observation and are left out."""
    from hopper_env import baselines

    if spec.startswith("tuned:"):
        return _tuned_on_3d(spec.removeprefix("tuned:"))
    if spec.startswith("learned:"):
        return _learned_on_3d(spec.removeprefix("learned:"))
    return (spec in baselines.NAMES or spec == "oracle") and spec not in NO_3D_VERSION


def _learned_on_3d(path: str) -> bool:
    """Whether the actor at `path` takes the 3-D observation (False for a file that does
    not read; the pre-flight reports it)."""
    from hopper_env import _core, learned

    try:
        return learned.load(path).obs_dim == _core.OBS3D_DIM
    except (OSError, ValueError):
        return False


def _tuned_on_3d(path: str) -> bool:
    """Whether the tuned file at `path` was tuned on 3-D scenarios only (False for a
    file that does not read; the pre-flight reports it)."""
    from hopper_env import strict_json
    from hopper_env.scenarios import resolve_scenario, scenario_model

    try:
        # Read as the pre-flight reads it: a FIFO or a huge file is refused, not read.
        names = strict_json.load_file(path, "tuned parameter file")["scenarios"]
        return bool(names) and all(scenario_model(resolve_scenario(n)[1]) == "3d" for n in names)
    except (OSError, ValueError, KeyError, TypeError, HarnessError):
        return False


def section(results: Sequence[RunResult], scenarios: Sequence[str], left_out: Sequence[str]) -> dict[str, Any]:
    """The section's cells, ranks and the policies it leaves out (for the JSON)."""
    table = lb.cells(results)
    for c in table:
        c.pop("normalized", None)
    ranks = lb.ranking(table, scenarios) if table else []
    for r in ranks:
        r.pop("normalized_mean", None)
    # A zoo config's actors are one entry, as on the planar board.
    names = [lb.ZOO_PREFIX + cfg if (cfg := lb.zoo_config(s)) else s for s in left_out]
    return {"scenarios": list(scenarios), "cells": table, "ranking": ranks, "not_on_3d": list(dict.fromkeys(names))}


def markdown(sec: Mapping[str, Any]) -> str:
    """The section as Markdown, appended to leaderboard.md."""
    scenarios = sec["scenarios"]
    cell = {(c["policy"], c["scenario"]): c for c in sec["cells"]}
    lines = [
        "",
        "## The 3-D plant",
        "",
        "`hopper_env/PneumaticHopper3D-v1` (docs/environment3d.md): the same seeds and tracking "
        "score, ranked by the mean over the 3-D scenarios; no normalized score (its anchor, "
        "`oracle_lookahead`, has no 3-D version).",
        "",
    ]
    head = [
        "| rank | policy | overall (cm) | falls | " + " | ".join(scenarios) + " |",
        "|" + "---|" * (4 + len(scenarios)),
    ]
    lines += head
    track = lb.TRACKS[0]
    for r in sec["ranking"]:
        if r.get("track", track) != track:
            track = r["track"]
            lines += ["", f"Privileged track ({PRIVILEGED_MARK}), ranked apart:", "", *head]
        cs = [cell[(r["policy"], s)] for s in scenarios]
        vals = [f"{fmt(c['score_cm'])} [{fmt(c['ci95_cm'][0])}, {fmt(c['ci95_cm'][1])}]" for c in cs]
        lines.append(
            # Labelled as on the planar board: a tuned or learned row says it is one run.
            f"| {r['rank']} | `{lb.track_label(lb._label(r['policy']), r)}` | "
            f"{fmt(r['overall_score_cm'])} | {r['falls']} | " + " | ".join(vals) + " |"
        )
    if sec["not_on_3d"]:
        lines += [
            "",
            "Not on the 3-D plant (made for the planar observation, or with no 3-D version): "
            + ", ".join(f"`{p}`" for p in sec["not_on_3d"])
            + ".",
        ]
    return "\n".join(lines) + "\n"


def with_section(doc: str, sec: Mapping[str, Any]) -> str:
    """leaderboard.json's text `doc` with the section under ``section_3d``."""
    from hopper_env.bench.output import strict_json

    data = json.loads(doc)
    data["section_3d"] = strict_json(dict(sec))
    return json.dumps(data, indent=2, allow_nan=False) + "\n"
