"""Raibert's plain loops tried in earnest (issue 23, item 5; docs/model.md, Foot
placement): a bounded grid over the plain rule's gains for settings that hold the
lateral ramp with a constant setting (``fixed``, 0.27 m) and with ``paper_1d``.

The plain rule is ``x_f = s xdot T_s / 2 + k_xdot (xdot - xdot_d)`` with T_s the last
stance's duration and s the stance-time estimate's factor (s = 1 is
``placement = "raibert"``). It is flown as the ``tuned`` rule with its additions off
(``k_phi = k_phidot = k_i_xdot = k_ts_l = 0``, ``c_n = s``), which at s = 1 is the
``raibert`` rule (checked at the start of the run: the same speeds bit for bit). The
stance attitude servo's gains k_p_att, k_v_att are searched with it.

A point holds when all four runs (both controllers on ``lateral_050`` and
``lateral_045``, seed 0) last and meet issue 9's criterion with the per-hop ramp
(``speed_loop.verdict``). The runs of a point stop at its first fall.

    python -m research.raibert_search --md results/speed/raibert_search.md

Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from typing import Any

import hopper_env
from research import speed_loop

#: The searched region, as grids of the stance-time factor s, k_xdot (s), k_p_att
#: (N m/rad) and k_v_att (N m s/rad): a coarse grid, then a finer one around its best
#: miss (s = 0.8, k_xdot = 0.024 s, k_v_att = 40 at the coarse grid's edge).
REGIONS = (
    ((0.8, 0.9, 1.0, 1.1), (0.0, 0.012, 0.024, 0.048, 0.08), (100.0, 200.0, 400.0), (10.0, 20.0, 40.0)),
    ((0.65, 0.7, 0.75, 0.8), (0.018, 0.024, 0.03, 0.036), (50.0, 100.0, 150.0), (40.0, 60.0, 80.0)),
)
#: The runs of a point, in the order flown (the cheapest to fail first).
RUNS = (("lateral_050", "fixed"), ("lateral_045", "fixed"), ("lateral_050", "paper_1d"), ("lateral_045", "paper_1d"))
#: The tuned rule's additions, switched off.
PLAIN = {"placement": "tuned", "k_phi": 0.0, "k_phidot": 0.0, "k_i_xdot": 0.0, "k_ts_l": 0.0}


def grid(values: tuple[float, ...]) -> str:
    return ", ".join(f"{v:g}" for v in values)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def plain(s: float, k_xdot: float, k_p_att: float, k_v_att: float) -> dict[str, Any]:
    return dict(PLAIN, c_n=s, k_xdot=k_xdot, k_p_att=k_p_att, k_v_att=k_v_att)


def check_equivalence() -> bool:
    """The plain form at s = 1 flies the ``raibert`` rule's speeds bit for bit."""
    a = speed_loop.run("lateral_050", "fixed", plain(1.0, 0.024, 100.0, 20.0))
    b = speed_loop.run("lateral_050", "fixed", {"placement": "raibert"})
    return bool(a["speeds"] == b["speeds"] and a["failure"] == b["failure"])


def point(ctl: dict[str, Any]) -> list[dict[str, Any]]:
    """The figures of the point's runs up to its first fall or miss."""
    out = []
    for sc, c in RUNS:
        r = speed_loop.run(sc, c, ctl)
        f = speed_loop.figures(r)
        reached = r["speeds"][-1] if r["speeds"] else float("nan")
        target = r["targets"][-1] if r["targets"] else float("nan")
        out.append({"scenario": sc, "controller": c, "hops": len(r["speeds"]), "speed": reached, "target": target, **f})
        if f["failure"] or speed_loop.verdict(f, "ramp") != "ok":
            break
    return out


def closest(rows: list[dict[str, Any]]) -> list[tuple[float, dict[str, Any]]]:
    """The points whose last run lasted, with its worst figure over its tolerance, least first."""
    out = []
    for r in rows:
        last = r["runs"][-1]
        if not last["failure"]:
            w = max(abs(last["held"]) / speed_loop.HELD_TOL, last["ramp"] / speed_loop.RAMP_TOL)
            out.append((w, r))
    return sorted(out, key=lambda t: (-len(t[1]["runs"]), t[0]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--md", required=True, help="markdown file to write")
    ap.add_argument("--json", help="also write the figures here")
    a = ap.parse_args()
    same = check_equivalence()
    log(f"plain form at s = 1 is the raibert rule bit for bit: {same}")
    rows = []
    seen = set()
    points = [p for region in REGIONS for p in itertools.product(*region)]
    for s, kx, kp, kv in points:
        if (s, kx, kp, kv) in seen:
            continue
        seen.add((s, kx, kp, kv))
        runs = point(plain(s, kx, kp, kv))
        holds = len(runs) == len(RUNS) and all(not r["failure"] and speed_loop.verdict(r, "ramp") == "ok" for r in runs)
        last = runs[-1]
        rows.append({"s": s, "k_xdot": kx, "k_p_att": kp, "k_v_att": kv, "holds": holds, "runs": runs})
        log(
            f"s={s:.2f} k_xdot={kx:.3f} k_p_att={kp:5.0f} k_v_att={kv:4.0f} holds={holds!s:5s} "
            f"stopped at {last['scenario']}/{last['controller']}: {last['failure'] or 'lasted'} "
            f"(hop {last['hops']}, target {last['target']:.3f} m/s)"
        )
    found = [r for r in rows if r["holds"]]
    cmd = f"python -m research.raibert_search --md {a.md}" + (f" --json {a.json}" if a.json else "")
    lines = [
        "# Raibert's plain loops: the gain search",
        "",
        f"Written by `{cmd}` (hopper_env {hopper_env.__version__}, plant version {hopper_env.PLANT_VERSION}, "
        "seed 0; the rule and the criterion in the script's docstring and docs/model.md, Foot placement). "
        'The plain rule x_f = s xdot T_s / 2 + k_xdot (xdot - xdot_d) (s = 1: `placement = "raibert"`; the '
        f"form used here reproduces it bit for bit at s = 1: {'yes' if same else 'NO'}), with the stance "
        "attitude servo's gains. Searched region, the union of "
        + " and ".join(
            f"s in {{{grid(r[0])}}} x k_xdot in {{{grid(r[1])}}} s x k_p_att in {{{grid(r[2])}}} N m/rad x "
            f"k_v_att in {{{grid(r[3])}}} N m s/rad"
            for r in REGIONS
        )
        + f" ({len(rows)} points). Runs per point, in order, stopping at the first that falls or misses: "
        f"{', '.join(f'`{c}` on `{sc}`' for sc, c in RUNS)}.",
        "",
        f"**Points that hold all four runs: {len(found)} of {len(rows)}.**",
        "",
        "Closest: the points whose last run lasted, by its worst figure relative to its tolerance "
        "(max of abs(held) / 0.02 and ramp / 0.03; below 1 holds):",
        "",
    ]
    lines += [
        f"- {w:.2f}: s = {r['s']:g}, k_xdot = {r['k_xdot']:g}, k_p_att = {r['k_p_att']:g}, k_v_att = {r['k_v_att']:g} "
        f"(`{r['runs'][-1]['controller']}` on `{r['runs'][-1]['scenario']}`, run {len(r['runs'])} of {len(RUNS)})"
        for w, r in closest(rows)[:10]
    ]
    lines += [
        "",
        "All points:",
        "",
        "| s | k_xdot | k_p_att | k_v_att | holds | stopped at | end | hops | target there, m/s | held "
        "| ramp, per hop |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        last = r["runs"][-1]
        held = "-" if last["held"] != last["held"] else f"{last['held']:+.4f}"
        ramp = "-" if last["ramp"] != last["ramp"] else f"{last['ramp']:.4f}"
        lines.append(
            f"| {r['s']:g} | {r['k_xdot']:g} | {r['k_p_att']:g} | {r['k_v_att']:g} | {'yes' if r['holds'] else 'no'} | "
            f"`{last['controller']}` on `{last['scenario']}` | {last['failure'] or 'lasted'} | {last['hops']} | "
            f"{last['target']:.3f} | {held} | {ramp} |"
        )
    with open(a.md, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"equivalent_at_s_1": same, "points": rows}, fh, indent=1)
    print(f"wrote {a.md}")


if __name__ == "__main__":
    main()
