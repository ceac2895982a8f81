"""Apex heights in closed loop against a run at rtol 1e-11, for every baseline on the
paper's three scenarios (see docs/integrator.md, Accuracy in closed loop).

For each (scenario, baseline, integrator setting) the script runs seed 0 and reports
the largest apex-height deviation from the same run with DOPRI5 at rtol 1e-11 (atol
1e-12, atol_fast 1e-12) over the hops both runs flew, the first hop where the deviation
exceeds 1e-7 m, and whether the two runs flew the same number of hops. It does so twice:
through `gymnasium.make`, where the policies see the float32 observation, and in the core
(`cargo run --release -p baselines --example closed_loop`, cargo on the PATH), where they
see it in f64. A second reference, DOP853 at rtol 1e-12, tells the closed loops that
amplify even the references' own difference from those that amplify the integrator's.

    python -m research.closed_loop_accuracy [--out results/perf]

Writes ``closed_loop_accuracy.json`` and ``closed_loop_accuracy.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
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


def core_rows() -> list[dict[str, Any]]:
    """The same comparison in the core, whose policies see the f64 observation
    (`baselines/examples/closed_loop.rs`)."""
    spec = json.dumps({"reference": REFERENCE, "settings": SETTINGS, "bound": BOUND})
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "baselines", "--example", "closed_loop", "--", spec]
    done = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
    return list(json.loads(done.stdout)["rows"])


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
    print("the same in the core (cargo run --example closed_loop) ...", flush=True)
    rows_core = core_rows()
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
    data = {**meta, "rows": rows, "rows_core_f64": rows_core}
    (out / "closed_loop_accuracy.json").write_text(json.dumps(data, indent=2) + "\n")
    (out / "closed_loop_accuracy.md").write_text(markdown(rows, rows_core, meta))
    print(f"wrote {out}/closed_loop_accuracy.md and .json")


def _cell(c: dict[str, Any]) -> str:
    text = f"{c['max_dev_m']:.1e}" if c["max_dev_m"] is not None else "-"
    if c["first_hop_over_bound"] is not None:
        text += f" (hop {c['first_hop_over_bound']})"
    if c["hops"] != c["reference_hops"]:
        text += f", {c['hops']} vs {c['reference_hops']} hops"
    return text


def held(c: dict[str, Any]) -> bool:
    """Within the bound on every hop, and as many hops as the reference."""
    return c["first_hop_over_bound"] is None and c["hops"] == c["reference_hops"]


def table(rows: list[dict[str, Any]]) -> tuple[list[str], dict[str, int]]:
    """The cells and the summary of one set of runs, and the runs each setting held."""
    labels = list(SETTINGS)
    lines = [
        "| scenario | policy | " + " | ".join(labels) + " |",
        "|---|---|" + "---|" * len(labels),
    ]
    for r in rows:
        lines.append(f"| {r['scenario']} | `{r['policy']}` | " + " | ".join(_cell(r[k]) for k in labels) + " |")
    n_ok = {k: sum(1 for r in rows if held(r[k])) for k in labels}
    lines += [
        "",
        "Runs within 1e-7 m on every hop (and as many hops as the reference), and integrator steps "
        "per hop over all runs (accepted and rejected; a failing hop counts its steps):",
        "",
        "| setting | runs within 1e-7 m | steps per hop |",
        "|---|---|---|",
        *(
            f"| {k} | {n_ok[k]} of {len(rows)} | "
            f"{sum(r[k]['steps'] for r in rows) / max(1, sum(r[k]['hops'] for r in rows)):.1f} |"
            for k in labels
        ),
    ]
    return lines, n_ok


def markdown(rows: list[dict[str, Any]], rows_core: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    gym_lines, gym_ok = table(rows)
    core_lines, core_ok = table(rows_core)
    n = len(rows)
    unsettled = ", ".join(f"`{r['policy']}` on {r['scenario']}" for r in rows_core if not held(r[SECOND_REFERENCE]))
    lines = [
        "# Apex heights in closed loop against DOPRI5 at rtol 1e-11",
        "",
        "Written by `python -m research.closed_loop_accuracy` (docs/integrator.md,",
        f"Accuracy in closed loop) on {meta['measured']}, hopper_env {meta['hopper_env']}, plant version",
        f"{meta['plant_version']}, commit `{(meta['git_commit'] or 'unknown')[:12]}`. Seed 0; each cell is the",
        "largest apex-height deviation (m) from the same controller's run with DOPRI5 at rtol 1e-11",
        "(atol 1e-12, atol_fast 1e-12) over the hops both flew, with the first hop whose",
        "deviation exceeds 1e-7 m, and the hop counts when a run fell at another hop than",
        "the reference. Two sets of the same runs: through `gymnasium.make`, where the policies",
        "see the float32 observation, and in the core (`baselines/examples/closed_loop.rs`), where",
        "they see it in f64.",
        "",
        f"In the core the default holds {core_ok[DEFAULT]} of {n} runs, the default when issue 13 was "
        f"filed {core_ok[ISSUE_DEFAULT]}, and a second reference, DOP853 at rtol 1e-12, "
        f"{core_ok[SECOND_REFERENCE]}: on the other {n - core_ok[SECOND_REFERENCE]} the two references "
        "themselves part by more than 1e-7 m, so no integrator can hold the bound there against "
        f"either. Those closed loops ({unsettled}) amplify a difference of 1e-11 m beyond 1e-7 "
        "m, the literal `paper_2d_theta_behind` to centimetres: an unstable stretch of the return map. "
        f"Through gymnasium the default holds {gym_ok[DEFAULT]} and the second reference "
        f"{gym_ok[SECOND_REFERENCE]}: the float32 observation rounds a difference of 1e-11 m away "
        "(the policy sees the same bits), but turns one of 1e-9 m into a step of a float32 unit "
        "(about 6e-8 m at 0.5 m) whenever it straddles a rounding boundary, which the same loops "
        "then amplify.",
        "",
        "## Through gymnasium (float32 observations)",
        "",
        *gym_lines,
        "",
        "## In the core (f64 observations)",
        "",
        *core_lines,
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
