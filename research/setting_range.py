"""The settings the v1 normalized action map was built around (docs/environment.md, v1
normalized centre and scale): the range of settings `exact_td_1d` uses over every
shipped scenario, and the constant settings that survive every shipped scenario.

    python -m research.setting_range
"""

from __future__ import annotations

import glob
import json
from pathlib import Path

import numpy as np

import hopper_env
from research import speed_loop

ROOT = Path(__file__).resolve().parents[1]
#: Constant settings tried (m), and the seeds of each scenario.
CONSTANTS = np.round(np.arange(0.2780, 0.2851, 0.0005), 4)
CONSTANT_SEEDS = (0, 1)
POLICY_SEEDS = range(5)


def scenarios() -> list[str]:
    return sorted(glob.glob(str(ROOT / "configs" / "*.json")))


def main() -> None:
    files = scenarios()
    per: dict[str, tuple[float, float]] = {}
    every: list[float] = []
    for f in files:
        used = [s for seed in POLICY_SEEDS for s in speed_loop.run(f, "exact_td_1d", {}, seed)["settings"]]
        per[Path(f).stem] = (min(used), max(used))
        every += used
    print("exact_td_1d settings, seeds 0-4, m:")
    for name, (lo, hi) in per.items():
        print(f"  {name:24s} [{lo:.3f}, {hi:.3f}]")
    p1, p99 = np.percentile(every, [1, 99])
    print(f"  all: [{min(every):.3f}, {max(every):.3f}], 1st-99th percentile [{p1:.3f}, {p99:.3f}]")
    survives = {}
    for c in CONSTANTS:
        fails = [
            Path(f).stem for f in files for s in CONSTANT_SEEDS if speed_loop.run(f, f"constant:{c}", {}, s)["failure"]
        ]
        survives[float(c)] = fails
        print(f"constant {c:.4f} m: {'survives all' if not fails else 'falls on ' + ', '.join(sorted(set(fails)))}")
    ok = [c for c, fails in survives.items() if not fails]
    print(json.dumps({"plant_version": hopper_env.PLANT_VERSION, "survivable_constants_m": ok}))


if __name__ == "__main__":
    main()
