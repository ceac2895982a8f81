"""The speed-loop gain search that chose plant version 4's k_v_att and k_ts_l: version 3's
search (``speed_loop.py --search-feedforward``: k_v_att x k_ts_l) flown again on a
neutral workload, on a grid extended until its best point is interior, and the
decoupled loop measured (issue 23, item 1; docs/model.md, Foot placement, Setting
feedforward).

- The neutral workload stands in for no contestant: ``fixed``, ``oracle`` and settings
  drawn independently per hop, uniform across the band of constant settings that survive
  every search scenario (measured here first, on the same grid of constants for every
  run), on the tuning seeds 1001-1003; not alternating. Admissibility and the score are
  ``speed_loop.grid_point``'s, as in the version 3 search.
- The decoupled loop is k_ts_l = 0 (no feedforward from the setting: the placement sees
  only the plant's own state), flown with every baseline on both lateral scenarios at
  each k_v_att of the grid and judged by ``speed_loop.verdict`` (per hop and stride).

    python -m research.search_neutral --md results/speed/search_neutral.md

Progress goes to stderr; the default plant is the starting point of every run (only
k_v_att and k_ts_l change).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from typing import Any

import numpy as np

import hopper_env
from research import speed_loop

#: Constant settings tried for the survivable band (m).
BAND_GRID = tuple(float(c) for c in np.round(np.arange(0.250, 0.28501, 0.0025), 4))
#: The loop gains the band is measured under: plant version 3's, fixed so that the
#: workload does not move with the default this search chooses (a constant setting
#: leaves the k_ts_l term at zero, so only k_v_att matters here).
BAND_CONTROL: dict[str, Any] = {"k_v_att": 20.0, "k_ts_l": 0.65}
#: The grid: speed_loop's feedforward grid extended until the best point is interior
#: (k_v_att to 50 N m s/rad; k_ts_l in 0.05 steps around the best, 0.35-0.65 s/m).
#: The plant has no hip torque limit (docs/model.md, Foot placement), so no physical
#: bound ends the k_v_att axis.
GRID_K_V_ATT = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0)
GRID_K_TS_L = (0.0, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def survivable_band(control: dict[str, Any]) -> tuple[float, float, list[float]]:
    """The widest run of consecutive grid constants that survive every search scenario
    (seed 0) under the loop gains `control`, and every survivor."""
    alive = []
    for c in BAND_GRID:
        ok = all(not speed_loop.run(sc, f"constant:{c}", control)["failure"] for sc in speed_loop.SEARCH_SCENARIOS)
        log(f"constant {c:.4f} m: {'survives' if ok else 'falls'}")
        alive.append(ok)
    best: tuple[int, int] = (0, -1)
    start = None
    for i, ok in enumerate(alive + [False]):
        if ok and start is None:
            start = i
        if not ok and start is not None:
            if i - 1 - start > best[1] - best[0]:
                best = (start, i - 1)
            start = None
    if best[1] < 0:
        raise SystemExit("no constant setting survives every search scenario")
    return BAND_GRID[best[0]], BAND_GRID[best[1]], [c for c, ok in zip(BAND_GRID, alive) if ok]


def neutral_grid(lo: float, hi: float) -> list[dict[str, Any]]:
    """speed_loop's feedforward grid with the neutral workload in place of the jitter."""
    workload = ("fixed", "oracle") + tuple(f"neutral:{s}:{lo}:{hi}" for s in speed_loop.TUNING_SEEDS)
    rows = []
    for k_v, k_ts in itertools.product(GRID_K_V_ATT, GRID_K_TS_L):
        alive, worst, lasting = speed_loop.grid_point({"k_v_att": k_v, "k_ts_l": k_ts}, workload)
        neutral = [f["ramp"] for c, f in lasting if c.startswith("neutral")]
        base = {c: f for c, f in lasting if not c.startswith("neutral")}
        row = {
            "k_v_att": k_v,
            "k_ts_l": k_ts,
            "survives": alive,
            "worst_over_tol": worst if alive else math.inf,
            "neutral_ramp_mean": float(np.mean(neutral)) if neutral else math.nan,
            "lasting_runs": len(lasting),
            "fixed_oracle_worst_ramp": max((f["ramp"] for f in base.values()), default=math.nan),
        }
        log(
            f"k_v_att={k_v:5.1f} k_ts_l={k_ts:.2f} survives={alive!s:5s} worst/tol={row['worst_over_tol']:.3f} "
            f"neutral ramp mean={row['neutral_ramp_mean']:.4f}"
        )
        rows.append(row)
    return rows


def decoupled() -> dict[float, dict[str, dict[str, Any]]]:
    """Every baseline on both lateral scenarios with k_ts_l = 0, at each k_v_att."""
    out = {}
    for k_v in GRID_K_V_ATT:
        out[k_v] = speed_loop.measure({"k_v_att": k_v, "k_ts_l": 0.0}, speed_loop.CONTROLLERS)
        fell = sum(1 for f in out[k_v].values() if f["failure"])
        log(f"decoupled k_v_att={k_v:5.1f}: {len(out[k_v])} runs, {fell} fell")
    return out


def summary_row(k_v: float, res: dict[str, dict[str, Any]]) -> str:
    lasting = {k: f for k, f in res.items() if not f["failure"]}
    hold = [k for k, f in lasting.items() if speed_loop.verdict(f, "ramp") == "ok"]
    hold_s = [k for k, f in lasting.items() if speed_loop.verdict(f, "stride") == "ok"]
    miss = sorted(set(lasting) - set(hold))
    held = max((abs(f["held"]) for f in lasting.values()), default=math.nan)
    ramp = max((f["ramp"] for f in lasting.values()), default=math.nan)
    fell = sorted(k for k, f in res.items() if f["failure"])
    return (
        f"| {k_v:g} | {len(res)} | {len(lasting)} | {len(hold)} | {len(hold_s)} | {held:.4f} | {ramp:.4f} | "
        f"{', '.join(f'`{k}`' for k in miss) or '-'} | {', '.join(f'`{k}`' for k in fell) or '-'} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--md", required=True, help="markdown file to write")
    ap.add_argument("--json", help="also write the figures here")
    a = ap.parse_args()
    lo, hi, survivors = survivable_band(BAND_CONTROL)
    log(f"band [{lo}, {hi}] m")
    grid = neutral_grid(lo, hi)
    dec = decoupled()
    ok = sorted((r["worst_over_tol"], r["k_v_att"], r["k_ts_l"]) for r in grid if r["survives"])
    cmd = f"python -m research.search_neutral --md {a.md}" + (f" --json {a.json}" if a.json else "")
    lines = [
        "# The speed-loop search on a neutral workload, and the decoupled loop",
        "",
        f"Written by `{cmd}` (hopper_env {hopper_env.__version__}, plant version {hopper_env.PLANT_VERSION}, "
        "seed 0 for the scenarios; definitions in research/speed_loop.py and docs/model.md, Foot placement). "
        f"Criterion (issue 9): `held` within {speed_loop.HELD_TOL} m/s and the ramp within {speed_loop.RAMP_TOL} m/s.",
        "",
        "## Survivable band",
        "",
        f"Constant settings {BAND_GRID[0]}-{BAND_GRID[-1]} m in steps of 2.5 mm, each flown on "
        f"{', '.join(f'`{s}`' for s in speed_loop.SEARCH_SCENARIOS)} under k_v_att = {BAND_CONTROL['k_v_att']:g}, "
        f"k_ts_l = {BAND_CONTROL['k_ts_l']:g} (plant version 3's loop, held fixed so that the workload does not move "
        "with the default chosen below): survivors "
        f"{', '.join(f'{c:g}' for c in survivors)} m; the neutral workload draws each hop's setting uniform on "
        f"[{lo:g}, {hi:g}] m, the widest run of consecutive survivors.",
        "",
        "## Neutral workload: k_v_att x k_ts_l",
        "",
        f"Workload: `fixed`, `oracle` and `neutral:<seed>:{lo:g}:{hi:g}` for seeds "
        f"{', '.join(str(s) for s in speed_loop.TUNING_SEEDS)}, on the four search scenarios; admissible when every "
        "run survives; score: the worst figure relative to its tolerance (`held` and the per-hop ramp) over the "
        "lateral runs (as `--search-feedforward`, with the neutral workload in place of the jitter one).",
        "",
        "| k_v_att | k_ts_l | survives | worst / tol | neutral ramp, mean | fixed / oracle worst ramp |",
        "|---|---|---|---|---|---|",
    ]
    for r in grid:
        lines.append(
            f"| {r['k_v_att']:g} | {r['k_ts_l']:g} | {'yes' if r['survives'] else 'no'} | "
            f"{r['worst_over_tol']:.3f} | {r['neutral_ramp_mean']:.4f} | {r['fixed_oracle_worst_ramp']:.4f} |"
        )
    lines += ["", "Admissible points, best first (worst / tol, k_v_att, k_ts_l):", ""]
    lines += [f"- {w:.3f}: k_v_att = {kv:g}, k_ts_l = {kt:g}" for w, kv, kt in ok[:8]] or ["- none"]
    if ok:
        _, kv, kt = ok[0]
        edge = [
            name
            for name, v, axis in (("k_v_att", kv, GRID_K_V_ATT), ("k_ts_l", kt, GRID_K_TS_L))
            if v in (axis[0], axis[-1])
        ]
        lines += [
            "",
            f"The best admissible point, k_v_att = {kv:g}, k_ts_l = {kt:g}, is "
            + (f"at the grid's edge in {', '.join(edge)}." if edge else "interior to the grid on both axes.")
            + " The grid: k_v_att "
            + ", ".join(f"{v:g}" for v in GRID_K_V_ATT)
            + " N m s/rad; k_ts_l "
            + ", ".join(f"{v:g}" for v in GRID_K_TS_L)
            + " s/m (docs/model.md, Foot placement, gives the rule that made it the default).",
        ]
    lines += [
        "",
        "## Decoupled loop: k_ts_l = 0",
        "",
        "Every baseline on `lateral_050` and `lateral_045` (seed 0). `hold` counts the lasting runs within "
        "the criterion with the per-hop ramp figure, `hold, stride` with the stride figure; the worst figures "
        "are over the lasting runs.",
        "",
        "| k_v_att | runs | lasting | hold (per hop) | hold (stride) | worst abs(held) | worst ramp, per hop | "
        "lasting, missing per hop | fell |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [summary_row(k_v, res) for k_v, res in dec.items()]
    for k_v, res in dec.items():
        lines += ["", f"### k_v_att = {k_v:g}, k_ts_l = 0", ""] + speed_loop.table(res)
    with open(a.md, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"band": [lo, hi], "grid": grid, "decoupled": {str(k): v for k, v in dec.items()}}, fh, indent=1)
    print(f"wrote {a.md}")


if __name__ == "__main__":
    main()
