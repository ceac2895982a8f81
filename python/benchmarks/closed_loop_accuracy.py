"""Apex heights in closed loop against a run at rtol 1e-11, for every baseline on the
paper's three scenarios (see docs/performance.md, Accuracy in closed loop).

For each (scenario, baseline, integrator setting) the script runs seed 0 and reports
the largest apex-height deviation from the same run with DOPRI5 at rtol 1e-11 (atol
1e-12, atol_fast 1e-12) over the hops both runs flew, the first hop where the deviation
exceeds 1e-7 m, and whether the two runs flew the same number of hops. A controller
whose closed loop amplifies a small apex difference (an unstable or marginal
return map, a setting on a clip boundary, a branch of the event sequence) turns the
integrator's 1e-8 m into millimetres within a few hops, whatever the tolerance; the
open-loop `fixed` setting shows the integrator's own error.

    python python/benchmarks/closed_loop_accuracy.py [--out results/perf]

Writes ``closed_loop_accuracy.json`` and ``closed_loop_accuracy.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env
from hopper_env import baselines
from hopper_env.bench.provenance import git_commit, versions

SCENARIOS = ("vertical", "lateral_050", "lateral_045")
REFERENCE = {"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}
#: The previous default, the default (the cheapest method and tolerance of the open-loop
#: sweep that holds 1e-7 m ten times over), DOP853 a thousand times tighter, and a second
#: reference: the other method, tighter than the reference itself. Where the two
#: references part by more than the bound, the bound cannot be held against either.
SECOND_REFERENCE = "dop853 rtol 1e-12 (second reference)"
ISSUE_DEFAULT = "dopri5 rtol 1e-7 (default when issue 13 was filed)"
SETTINGS: dict[str, dict[str, Any] | None] = {
    ISSUE_DEFAULT: {
        "method": "dopri5",
        "rtol": 1e-7,
        "atol": 1e-8,
        "atol_fast": 1e-6,
    },
    "dopri5 rtol 3e-8 (previous default)": {"method": "dopri5", "rtol": 3e-8, "atol": 3e-9, "atol_fast": 3e-7},
    "dop853 rtol 1e-6 (default)": None,
    "dop853 rtol 1e-9": {"method": "dop853", "rtol": 1e-9, "atol": 1e-10, "atol_fast": 1e-8},
    "dop853 rtol 1e-10, atol_fast 1e-10": {"method": "dop853", "rtol": 1e-10, "atol": 1e-11, "atol_fast": 1e-10},
    SECOND_REFERENCE: {"method": "dop853", "rtol": 1e-12, "atol": 1e-13, "atol_fast": 1e-13},
}
DEFAULT = "dop853 rtol 1e-6 (default)"
BOUND = 1e-7


def apexes(scenario: str, policy_name: str, integrator: dict[str, Any] | None) -> np.ndarray:
    """Apex heights of the seed-0 episode (see `flown`)."""
    return flown(scenario, policy_name, integrator)[0]


def flown(scenario: str, policy_name: str, integrator: dict[str, Any] | None) -> tuple[np.ndarray, int]:
    """Apex heights of the seed-0 episode up to its end or failure, and the integrator
    steps it took."""
    overrides = {"integrator": integrator} if integrator else None
    env = gym.make(hopper_env.ENV_ID, scenario=scenario, overrides=overrides)
    policy = baselines.make(policy_name)
    policy.reset()
    kwargs = {"env": env.unwrapped} if getattr(policy, "needs_env", False) else {}
    obs, _ = env.reset(seed=0)
    out = []
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs, **kwargs))
        steps += int(info["integrator_steps"])
        if info["failure"]:
            break
        out.append(info["apex_height"])
        if terminated or truncated:
            break
    env.close()
    return np.array(out), steps


def compare(flight: tuple[np.ndarray, int], ref: np.ndarray) -> dict[str, Any]:
    run, steps = flight
    n = min(len(run), len(ref))
    dev = np.abs(run[:n] - ref[:n])
    over = np.nonzero(dev > BOUND)[0]
    return {
        "max_dev_m": float(dev.max()) if n else None,
        "first_hop_over_bound": int(over[0]) + 1 if over.size else None,
        "hops": len(run),
        "reference_hops": len(ref),
        "steps": steps,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/perf")
    args = ap.parse_args()
    rows = []
    for sc in SCENARIOS:
        for pol in baselines.NAMES:
            ref = apexes(sc, pol, REFERENCE)
            row: dict[str, Any] = {"scenario": sc, "policy": pol}
            for label, setting in SETTINGS.items():
                row[label] = compare(flown(sc, pol, setting), ref)
            rows.append(row)
            print(sc, pol, " ".join(f"{k}: {v['max_dev_m']:.1e}" for k, v in row.items() if isinstance(v, dict)))
    meta = {
        "measured": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **versions("numpy", "gymnasium"),
        "git_commit": git_commit(),
        "reference": REFERENCE,
        "settings": SETTINGS,
        "bound_m": BOUND,
        "seed": 0,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "closed_loop_accuracy.json").write_text(json.dumps({**meta, "rows": rows}, indent=2) + "\n")
    (out / "closed_loop_accuracy.md").write_text(markdown(rows, meta))
    print(f"wrote {out}/closed_loop_accuracy.md and .json")


def _cell(c: dict[str, Any]) -> str:
    text = f"{c['max_dev_m']:.1e}" if c["max_dev_m"] is not None else "-"
    if c["first_hop_over_bound"] is not None:
        text += f" (hop {c['first_hop_over_bound']})"
    if c["hops"] != c["reference_hops"]:
        text += f", {c['hops']} vs {c['reference_hops']} hops"
    return text


def markdown(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    labels = list(SETTINGS)
    lines = [
        "# Apex heights in closed loop against DOPRI5 at rtol 1e-11",
        "",
        "Written by `python python/benchmarks/closed_loop_accuracy.py` (docs/performance.md,",
        f"Accuracy in closed loop) on {meta['measured']}, hopper_env {meta['hopper_env']}, plant version",
        f"{meta['plant_version']}, commit `{(meta['git_commit'] or 'unknown')[:12]}`. Seed 0; each cell is the",
        "largest apex-height deviation (m) from the same controller's run with DOPRI5 at rtol 1e-11",
        "(atol 1e-12, atol_fast 1e-12) over the hops both flew, with the first hop whose",
        "deviation exceeds 1e-7 m, and the hop counts when a run fell at another hop than",
        "the reference.",
        "",
        "| scenario | policy | " + " | ".join(labels) + " |",
        "|---|---|" + "---|" * len(labels),
    ]
    for r in rows:
        lines.append(f"| {r['scenario']} | `{r['policy']}` | " + " | ".join(_cell(r[k]) for k in labels) + " |")
    n_ok = {k: sum(1 for r in rows if r[k]["first_hop_over_bound"] is None) for k in labels}
    lines += [
        "",
        "Runs within 1e-7 m on every hop, and integrator steps per hop over all runs (accepted and "
        "rejected; a failing hop counts its steps):",
        "",
        "| setting | runs within 1e-7 m | steps per hop |",
        "|---|---|---|",
        *(
            f"| {k} | {n_ok[k]} of {len(rows)} | "
            f"{sum(r[k]['steps'] for r in rows) / max(1, sum(r[k]['hops'] for r in rows)):.1f} |"
            for k in labels
        ),
        "",
        f"The two references (DOPRI5 at rtol 1e-11 and DOP853 at rtol 1e-12) agree within 1e-7 m on "
        f"{n_ok[SECOND_REFERENCE]} of {len(rows)} runs. A closed loop that amplifies a difference (an "
        "unstable stretch of its return map, a setting on a clip bound) turns an integrator error of "
        "1e-9 to 1e-8 m into millimetres, and the references' error of about 1e-11 m into less than "
        "1e-7 m: holding 1e-7 m under every baseline takes an integrator about as accurate as the "
        f"reference itself. The default holds {n_ok[DEFAULT]} of {len(rows)}, the default when issue 13 "
        f"was filed {n_ok[ISSUE_DEFAULT]}.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
