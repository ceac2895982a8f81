"""The figures behind the docs' sentences about the paper's experiments (issue 23,
item 6), measured from the per-hop rows ``hopper-bench reproduce`` writes
(``results/paper/csv/``) and the scenario files: the vertical profile, the ramp's top
speed against the paper's "approximately +-15 degrees" of leg sweep, how closely the
speed loop holds the ramp, the literal 1-D loop's oscillation and how close
``exact_td_1d`` stays once settled.

    hopper-bench reproduce && python -m research.paper_claims --out results/paper/claims

writes ``<out>.md`` and ``<out>.json`` (a second; every number is computed from those
files, so run it after ``reproduce``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env.bench.paper import TABLE_IV_SCENARIOS
from hopper_env.bench.provenance import versions
from hopper_env.scenarios import load_scenario

#: The literal 1-D model and the reading whose settled accuracy the docs state.
LITERAL_1D = "paper_1d"
EXACT_1D = "exact_td_1d"
#: Hops after a change of the target height before a hop counts as settled (the
#: lateral scenarios' skip_hops).
SETTLE_HOPS = 5
#: The bands the docs' sentences name (cm): the oscillation and the settled accuracy.
BANDS_CM = (0.1, 1.0, 2.0)
LATERAL = tuple(name for name, _ in TABLE_IV_SCENARIOS)
#: The paper's one figure at the top speed: the leg sweeps "approximately +-15 degrees"
#: during stance (Section III), and the tolerance this report reads "approximately" as:
#: a mean angle at touch-down (lift-off) within 10 % of +15 (-15) deg.
PAPER_SWEEP_DEG = 15.0
SWEEP_TOL_DEG = 1.5
VERTICAL = "vertical"


def read_rows(csv_dir: Path, scenario: str, policy: str) -> list[dict[str, Any]]:
    """The per-hop rows of seed 0 (``reproduce``'s runs), numbers as floats."""
    with open(csv_dir / f"{scenario}__{policy}__seed0.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: (v if k == "failure" else float(v)) for k, v in r.items()} for r in rows]


def policies_in(csv_dir: Path, scenario: str) -> list[str]:
    return sorted(p.name.split("__")[1] for p in csv_dir.glob(f"{scenario}__*__seed0.csv"))


def settled(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The hops at least `SETTLE_HOPS` after the start and after every change of the
    target height, up to any failure."""
    out, since, last = [], 0, None
    for r in rows:
        if r["failure"]:
            break
        since = 0 if r["target_height"] != last else since + 1
        last = r["target_height"]
        if r["hop"] > SETTLE_HOPS and since >= SETTLE_HOPS:
            out.append(r)
    return out


def fractions(rows: Sequence[dict[str, Any]]) -> dict[str, float]:
    err = np.abs([100.0 * r["error"] for r in rows])
    return {f"{b:g}": float(np.mean(err <= b)) for b in BANDS_CM}


def profile(name: str) -> list[dict[str, Any]]:
    return [{"hops": s["hops"], "y_d": s.get("y_d")} for s in load_scenario(name)["profile"]]


def sweep_check(top: dict[str, Any]) -> dict[str, Any]:
    """The measured sweep against the paper's +-`PAPER_SWEEP_DEG` to `SWEEP_TOL_DEG`: per
    run (``scenario/policy``), whether the mean angle at touch-down is within the
    tolerance of +15 deg and the one at lift-off of -15 deg; the same for the medians
    over the runs."""

    def within(td: float, lo: float) -> bool:
        return abs(td - PAPER_SWEEP_DEG) <= SWEEP_TOL_DEG and abs(lo + PAPER_SWEEP_DEG) <= SWEEP_TOL_DEG

    td = [v["theta_td_deg"] for v in top.values()]
    lo = [v["theta_lo_deg"] for v in top.values()]
    return {
        "paper_deg": PAPER_SWEEP_DEG,
        "tol_deg": SWEEP_TOL_DEG,
        "median_td_within": abs(float(np.median(td)) - PAPER_SWEEP_DEG) <= SWEEP_TOL_DEG,
        "median_lo_within": abs(float(np.median(lo)) + PAPER_SWEEP_DEG) <= SWEEP_TOL_DEG,
        "within": [k for k, v in top.items() if within(v["theta_td_deg"], v["theta_lo_deg"])],
        "outside": [k for k, v in top.items() if not within(v["theta_td_deg"], v["theta_lo_deg"])],
    }


def sweep_sentence(top: dict[str, Any], check: dict[str, Any]) -> str:
    """The comparison with the paper's figure, as the data give it: agreement is stated
    only for what is within the tolerance."""
    n = len(top)
    head = f"Against the paper's +-{check['paper_deg']:g} deg, to {check['tol_deg']:g} deg (10 %): "
    ends = {"touch-down": check["median_td_within"], "lift-off": check["median_lo_within"]}
    if all(ends.values()):
        verdict = "the medians over the runs agree with it at touch-down and at lift-off"
    elif any(ends.values()):
        ok = next(k for k, v in ends.items() if v)
        bad = next(k for k, v in ends.items() if not v)
        verdict = f"the median over the runs agrees with it at {ok}, not at {bad}"
    else:
        verdict = "the medians over the runs do not agree with it at either end"
    out = check["outside"]
    if not out:
        return head + verdict + f", and so does every run ({n} of {n}) at both ends."
    pols = sorted({k.split("/", 1)[1] for k in out})
    td = [top[k]["theta_td_deg"] for k in out]
    lo = [top[k]["theta_lo_deg"] for k in out]
    return (
        head + verdict + f"; {len(check['within'])} of {n} runs are within it at both ends, the other {len(out)} "
        f"are not (touch-down {min(td):+.1f} to {max(td):+.1f} deg, lift-off {min(lo):+.1f} to {max(lo):+.1f}): "
        + ", ".join(f"`{p}`" for p in pols)
        + "."
    )


def measure(csv_dir: Path) -> dict[str, Any]:
    top: dict[str, Any] = {}
    speed: dict[str, Any] = {}
    for sc in LATERAL:
        for pol in policies_in(csv_dir, sc):
            rows = read_rows(csv_dir, sc, pol)
            if any(r["failure"] for r in rows):
                continue
            vmax = max(r["target_speed"] for r in rows)
            held = [r for r in rows if r["target_speed"] == vmax]
            top[f"{sc}/{pol}"] = {
                "top_speed": vmax,
                "theta_td_deg": float(np.mean([math.degrees(r["theta_td"] - math.pi / 2) for r in held])),
                "theta_lo_deg": float(np.mean([math.degrees(r["theta_lo"] - math.pi / 2) for r in held])),
            }
            ramp = [r for r in rows if r["hop"] > SETTLE_HOPS and r["target_speed"] < vmax]
            e = np.abs([r["speed"] - r["target_speed"] for r in ramp])
            hops = [int(r["hop"]) for r in ramp]
            speed[f"{sc}/{pol}"] = {"mean": float(e.mean()), "max": float(e.max()), "hops": [hops[0], hops[-1]]}
    osc: dict[str, Any] = {}
    for pol in (LITERAL_1D, EXACT_1D):
        for sc in (VERTICAL, *LATERAL):
            rows = settled(read_rows(csv_dir, sc, pol))
            apex = np.array([r["apex_height"] for r in rows])
            osc[f"{sc}/{pol}"] = {
                "hops": len(rows),
                "within": fractions(rows),
                "max_abs_cm": float(np.max(np.abs([100.0 * r["error"] for r in rows]))),
                "half_swing_cm": float(np.median(np.abs(np.diff(apex))) * 50.0),
            }
        held_bias = {}
        for sc in LATERAL:
            rows = read_rows(csv_dir, sc, pol)
            vmax = max(r["target_speed"] for r in rows)
            held_bias[sc] = float(np.mean([100.0 * r["error"] for r in rows if r["target_speed"] == vmax]))
        osc[f"bias_at_top_speed/{pol}"] = held_bias
    return {
        "top_speed": top,
        "sweep_vs_paper": sweep_check(top),
        "speed": speed,
        "settled": osc,
        "vertical_profile": profile(VERTICAL),
    }


def _pct(x: float) -> str:
    return f"{100.0 * x:.0f} %"


def markdown(doc: dict[str, Any]) -> str:
    m = doc["figures"]
    top = m["top_speed"]
    td = [v["theta_td_deg"] for v in top.values()]
    lo = [v["theta_lo_deg"] for v in top.values()]
    vmax = {v["top_speed"] for v in top.values()}
    sp = m["speed"]
    worst_mean = max(sp.items(), key=lambda kv: kv[1]["mean"])
    worst_max = max(sp.items(), key=lambda kv: kv[1]["max"])
    ramp_hops = "/".join(sorted({f"{v['hops'][0]}-{v['hops'][1]}" for v in sp.values()}))
    prof = m["vertical_profile"]
    s = m["settled"]

    def band(key: str, b: float) -> str:
        return _pct(s[key]["within"][f"{b:g}"])

    lat = " / ".join(LATERAL)
    out = [
        "# The figures behind the docs' claims about the paper's experiments",
        "",
        f"Generated by `{doc['command']}` from `results/paper/csv/` (seed 0 of `hopper-bench reproduce`) "
        f"and `configs/`; hopper_env {doc['versions']['hopper_env']}, plant version "
        f"{doc['versions']['plant_version']}. research/paper_claims.py defines every figure.",
        "",
        "## The vertical profile (Fig. 3)",
        "",
        "`configs/vertical.json`: dropped from 0.75 m, then "
        + ", ".join(f"{p['y_d']:.2f} m for {p['hops']} hops" for p in prof)
        + ". The paper's text states the drop height and that the targets are piecewise constant; the "
        "heights and the hops per step are read off its Fig. 3 (the figure only; the text gives no numbers), "
        "so they are this project's reading of a plot.",
        "",
        "## The ramp's top speed",
        "",
        "The paper gives no top speed; the lateral scenarios ramp to "
        f"{', '.join(f'{v:.1f}' for v in sorted(vmax))} m/s, "
        "this project's choice, checked against the one figure the paper gives: the leg sweeps "
        '"approximately +-15 degrees" during stance "at the top lateral velocities studied" (Section III). '
        f"Measured, over the hops held at the top speed of every run of {lat} "
        f"that does not fall ({len(top)} runs), the mean angle of the leg from the vertical: at touch-down "
        f"{float(np.median(td)):+.1f} deg (median over the runs; {min(td):+.1f} to {max(td):+.1f}), at lift-off "
        f"{float(np.median(lo)):+.1f} deg ({min(lo):+.1f} to {max(lo):+.1f}). "
        + sweep_sentence(top, m["sweep_vs_paper"]),
        "",
        "## How closely the speed loop holds the ramp",
        "",
        f"Over the ramp's hops {ramp_hops} (before the target reaches the top speed) of every run "
        f"that does not fall ({len(sp)} runs), |apex speed - target| per hop: the largest mean over a run is "
        f"{worst_mean[1]['mean']:.4f} m/s (`{worst_mean[0]}`), the largest single hop {worst_max[1]['max']:.4f} m/s "
        f"(`{worst_max[0]}`). A mean, not a bound on each hop (results/speed/speed_loop.md has the loop's own "
        "figures and criterion).",
        "",
        f"## The literal 1-D loop's oscillation (`{LITERAL_1D}`)",
        "",
        f"Settled hops: at least {SETTLE_HOPS} hops after the start and after every change of the target height. "
        "Half swing: the median of half the change of apex height from one hop to the next.",
        "",
        "| scenario | policy | settled hops | half swing (cm) | within 0.1 cm | within 1 cm | within 2 cm "
        "| max abs error (cm) |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for key, v in s.items():
        if key.startswith("bias_at_top_speed/"):
            continue
        sc, pol = key.split("/")
        out.append(
            f"| {sc} | `{pol}` | {v['hops']} | {v['half_swing_cm']:.2f} | {band(key, 0.1)} | {band(key, 1.0)} | "
            f"{band(key, 2.0)} | {v['max_abs_cm']:.2f} |"
        )
    bias = s[f"bias_at_top_speed/{EXACT_1D}"]
    out += [
        "",
        f"## `{EXACT_1D}` once settled",
        "",
        f"Within 0.1 cm: {band(f'{VERTICAL}/{EXACT_1D}', 0.1)} of the settled vertical hops, "
        + ", ".join(f"{band(f'{sc}/{EXACT_1D}', 0.1)} on {sc}" for sc in LATERAL)
        + "; its mean signed error over the hops held at the top speed: "
        + ", ".join(f"{bias[sc]:+.2f} cm on {sc}" for sc in LATERAL)
        + ".",
        "",
    ]
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="path stem: writes <out>.md and <out>.json")
    ap.add_argument("--csv", default="results/paper/csv", help="the per-hop rows of reproduce")
    a = ap.parse_args(argv)
    cmd = f"python -m research.paper_claims --out {a.out}" + (f" --csv {a.csv}" if a.csv != "results/paper/csv" else "")
    doc = {"command": cmd, "versions": versions(), "figures": measure(Path(a.csv))}
    Path(f"{a.out}.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    Path(f"{a.out}.md").write_text(markdown(doc))
    print(f"wrote {a.out}.md, {a.out}.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
