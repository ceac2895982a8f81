"""Markdown tables of results for people: all runs, and Table IV beside the paper's."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from hopper_env.bench.episode import RunResult
from hopper_env.bench.paper import PAPER_TABLE_IV, TABLE_IV_CONTROLLERS, TABLE_IV_SCENARIOS


def fmt(v: Any, nd: int = 3) -> str:
    """A number with `nd` decimals, or a dash for a missing or non-finite one."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{nd}f}"


def seeds_text(seeds: Sequence[int]) -> str:
    """Seeds as the ``--seeds`` flag takes them: a range when they run on by one
    (three or more), else comma-separated in their order."""
    s = list(seeds)
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}-{s[-1]}"
    return ",".join(map(str, s))


def _falls(m: dict[str, Any]) -> str:
    return f"{m['falls']}{' (' + m['failure'] + ' at hop ' + str(m['hops']) + ')' if m['failure'] else ''}"


def metrics_table(results: Sequence[RunResult]) -> str:
    head = (
        "| scenario | policy | seed | tracking score (cm) | mean abs (cm) | mean rel (%) | RMS (cm) | max (cm) "
        "| speed err (m/s) | falls | hops lost | clipped actions | settle hops |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in results:
        m = r.metrics
        settle = ",".join("–" if s is None else str(s) for s in m["settle_hops"]) or "–"
        lines.append(
            f"| {r.scenario} | {r.policy} | {r.seed} | {fmt(m.get('tracking_score_cm'))} "
            f"| {fmt(m['mean_abs_error_cm'])} "
            f"| {fmt(m['mean_rel_error_pct'])} | {fmt(m['rms_error_cm'])} "
            f"| {fmt(m['max_abs_error_cm'])} | {fmt(m['mean_abs_speed_error_mps'])} "
            f"| {_falls(m)} | {m.get('hops_lost', '–')} | {m.get('clipped_actions', '–')} | {settle} |"
        )
    return head + "\n".join(lines) + "\n"


def table_iv(results: Sequence[RunResult]) -> str:
    by = {(r.policy, r.scenario): r.metrics for r in results}
    out = [
        "# Table IV reproduced",
        "",
        "Average absolute and relative apex-height error in the lateral runs (target speed",
        "ramped 0 to 1.0 m/s over 120 hops, then held 30). Same definitions as the paper:",
        "mean over the scored hops of |y_max - y_d| and of |y_max - y_d| / y_d; the first",
        "`skip_hops` hops of each scenario (the drop transient) are not scored. A run that",
        "fell is scored over the hops before the fall and marked.",
        "",
        "| controller | desired apex (m) | paper abs (cm) | paper rel (%) | ours abs (cm) | ours rel (%) | falls |",
        "|---|---|---|---|---|---|---|",
    ]
    listed = list(TABLE_IV_CONTROLLERS)
    policies = listed + sorted({r.policy for r in results} - set(listed))
    for pol in policies:
        for sc, y in TABLE_IV_SCENARIOS:
            m = by.get((pol, sc))
            if m is None:
                continue
            paper = PAPER_TABLE_IV.get((pol, sc))
            pa, pr = (f"{paper[0]:.2f}", f"{paper[1]:.2f}") if paper else ("–", "–")
            fell = f"{m['falls']} ({m['failure']} at hop {m['hops']})" if m["falls"] else "0"
            out.append(
                f"| {TABLE_IV_CONTROLLERS.get(pol, pol)} | {y:.2f} | {pa} | {pr} "
                f"| {fmt(m['mean_abs_error_cm'], 2)} | {fmt(m['mean_rel_error_pct'], 2)} | {fell} |"
            )
    out += ["", "## All runs", "", metrics_table(results)]
    return "\n".join(out)
