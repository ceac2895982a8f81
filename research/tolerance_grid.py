"""A grid over DOP853's tolerances: the cheapest settings that hold the accuracy
constraint with the default's margin, and how they fare in closed loop (see
docs/integrator.md, Accuracy).

    python -m research.tolerance_grid [--out results/perf/tolerance_grid.md]

Open loop: for each (rtol, atol, atol_fast) of the grid, 150-hop runs at a constant
setting of 0.27 m (seed 0; `vertical` has 100 hops) of the paper's three scenarios, the
largest apex deviation from DOPRI5 at rtol 1e-11, and the integrator steps per hop on
`lateral_050`. Closed loop: for the default and the settings under 1e-8 m that need
fewer steps than it, the number of the 45 runs of `closed_loop_accuracy.py` through gymnasium (every
baseline on the three scenarios) that stay within 1e-7 m of that script's reference.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env
from hopper_env import baselines
from research import closed_loop_accuracy

SCENARIOS = ("vertical", "lateral_050", "lateral_045")
RTOLS = (1e-4, 1e-5, 1e-6)
ATOLS = (1e-5, 1e-6, 1e-7, 1e-8)
ATOLS_FAST = (1e-3, 1e-4, 1e-5, 1e-6)
#: The margin the default keeps under the 1e-7 m constraint.
MARGIN = 1e-8
DEFAULT = {"method": "dop853", "rtol": 1e-6, "atol": 1e-7, "atol_fast": 1e-5}


def open_loop(integrator: dict[str, Any], scenario: str) -> tuple[np.ndarray, float]:
    """Apex heights of a constant-setting run and its steps per hop."""
    env = gym.make(hopper_env.ENV_ID_V1, scenario=scenario, overrides={"integrator": integrator})
    env.reset(seed=0)
    ys, steps = [], 0
    for _ in range(150):
        _, _, terminated, truncated, info = env.step(np.array([0.27]))
        ys.append(info["apex_height"])
        steps += int(info["integrator_steps"])
        if terminated or truncated:
            break
    env.close()
    return np.array(ys), steps / len(ys)


def closed_loop_held(integrator: dict[str, Any], references: dict[tuple[str, str], np.ndarray]) -> int:
    """Runs of every baseline on the three scenarios within 1e-7 m of their `references`
    (as `closed_loop_accuracy.held` judges them)."""
    return sum(
        closed_loop_accuracy.held(closed_loop_accuracy.compare(closed_loop_accuracy.flown(sc, pol, integrator), ref))
        for (sc, pol), ref in references.items()
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/perf/tolerance_grid.md"))
    args = ap.parse_args()
    reference = {"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}
    refs = {sc: open_loop(reference, sc)[0] for sc in SCENARIOS}
    rows = []
    for rtol, atol, atol_fast in itertools.product(RTOLS, ATOLS, ATOLS_FAST):
        tols = {"method": "dop853", "rtol": rtol, "atol": atol, "atol_fast": atol_fast}
        dev, steps = 0.0, 0.0
        for sc in SCENARIOS:
            y, s = open_loop(tols, sc)
            dev = max(dev, float(np.max(np.abs(y - refs[sc][: len(y)]))))
            if sc == "lateral_050":
                steps = s
        rows.append((steps, dev, tols))
    rows.sort(key=lambda r: r[0])
    default_steps = next(r[0] for r in rows if r[2] == DEFAULT)
    # The closed-loop references, flown once for every setting judged against them.
    closed_refs = {
        (sc, pol): closed_loop_accuracy.apexes(sc, pol, closed_loop_accuracy.REFERENCE)
        for sc in closed_loop_accuracy.SCENARIOS
        for pol in baselines.NAMES
    }
    cheaper = [r for r in rows if r[1] < MARGIN and r[0] < default_steps]
    lines = [
        "# DOP853 tolerance grid",
        "",
        f"Written by `python -m research.tolerance_grid` (hopper_env {hopper_env.__version__}; "
        "docs/integrator.md, Accuracy). Open loop: largest apex deviation of 150-hop constant-setting "
        "runs of vertical, lateral_050 and lateral_045 from DOPRI5 at rtol 1e-11, steps per hop on "
        f"lateral_050; the {len(rows)} settings of the grid under {MARGIN:g} m, fewest steps first. "
        "Closed loop: of the 45 runs of every baseline on the three scenarios through gymnasium, those within 1e-7 m "
        "of the reference (`closed_loop_accuracy.py`), for the default and the settings cheaper than it.",
        "",
        "| rtol | atol | atol_fast | steps per hop | open-loop deviation | closed-loop runs within 1e-7 m |",
        "|---|---|---|---|---|---|",
    ]
    for steps, dev, tols in rows:
        if dev >= MARGIN:
            continue
        judged = tols == DEFAULT or any(tols == c[2] for c in cheaper)
        held = f"{closed_loop_held(tols, closed_refs)} of 45" if judged else "-"
        mark = " (default)" if tols == DEFAULT else ""
        cells = (f"{tols['rtol']:g}{mark}", f"{tols['atol']:g}", f"{tols['atol_fast']:g}", f"{steps:.1f}")
        lines.append("| " + " | ".join(cells) + f" | {dev:.1e} m | {held} |")
        print(lines[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
