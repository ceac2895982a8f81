"""Forward-speed tracking of the plant's foot-placement loop, and the gain search that
chose its defaults (see docs/model.md, Foot placement).

Two figures per controller and scenario (the speed is the apex speed ``info["speed"]``,
the target the hop's ``info["target_speed"]``, m/s):

- ``held``: mean signed speed error over the held part of the profile (the hops after
  the first segment, 121-150 of lateral_050 / lateral_045);
- ``ramp``: mean absolute speed error along the ramp (hops ``skip_hops + 1`` to the
  segment's end, 6-120), against the target lagged by L hops, minimised over
  L = 0..``RAMP_MAX_LAG``: ``min_L mean_k |xdot_k - xdot_d,k-L|`` (hops before the
  first are given the first target). ``lag`` is the minimising L.

A controller that fails before the end of the ramp (hop 120) gets no figures; one that
fails in the held part gets ``held`` over the hops it survived (reported with the hop
it fell at).

    python python/benchmarks/speed_loop.py                # the defaults, every controller
    python python/benchmarks/speed_loop.py --control c_n=0.85 --control k_i_xdot=0
    python python/benchmarks/speed_loop.py --search      # the grid that chose the defaults

The search runs the ``fixed`` (0.27 m) and ``oracle`` controllers, which bracket what
the height controllers do to the apex, on both lateral scenarios over a grid of
(``c_n``, ``k_i_xdot``) and ranks by the worst figure over both.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env
from hopper_env import baselines

SCENARIOS = ("lateral_050", "lateral_045")
CONTROLLERS = ("oracle", "paper_1d", "exact_td_1d", "exact_td_2d", "fixed", "paper_2d")
#: Largest lag (hops) allowed between the ramp's target and the speed that follows it.
RAMP_MAX_LAG = 3
#: Acceptance figures of issue 9 (m/s): held mean error and lagged ramp error.
HELD_TOL = 0.02
RAMP_TOL = 0.03


def run(scenario: str, controller: str, control: dict[str, Any]) -> dict[str, Any]:
    """One episode; returns the per-hop speeds and targets and where it ended."""
    overrides = {"control": control} if control else None
    env = gym.make(hopper_env.ENV_ID, scenario=scenario, overrides=overrides)
    policy = baselines.make(controller)
    obs, _ = env.reset(seed=0)
    speeds: list[float] = []
    targets: list[float] = []
    failure = ""
    while True:
        action = policy(obs, env=env) if policy.needs_env else policy(obs)
        obs, _, terminated, truncated, info = env.step(np.array([action], dtype=np.float32))
        if terminated:
            failure = f"{info['failure']} at hop {len(speeds) + 1}"
            break
        speeds.append(float(info["speed"]))
        targets.append(float(info["target_speed"]))
        if truncated:
            break
    sc = hopper_env.load_scenario(scenario)
    env.close()
    return {
        "speeds": speeds,
        "targets": targets,
        "failure": failure,
        "ramp_hops": int(sc["profile"][0]["hops"]),
        "skip": int(sc.get("skip_hops", 0)),
    }


def figures(r: dict[str, Any]) -> dict[str, Any]:
    """The ``held`` and ``ramp`` figures of one run (see the module docstring)."""
    v, d, n_ramp, skip = r["speeds"], r["targets"], r["ramp_hops"], r["skip"]
    out: dict[str, Any] = {"failure": r["failure"], "held": math.nan, "ramp": math.nan, "lag": -1}
    if len(v) < n_ramp:
        return out
    held = [a - b for a, b in zip(v[n_ramp:], d[n_ramp:])]
    if held:
        out["held"] = float(np.mean(held))
    best = (math.inf, -1)
    for lag in range(RAMP_MAX_LAG + 1):
        errs = [abs(v[k] - d[max(k - lag, 0)]) for k in range(skip, n_ramp)]
        best = min(best, (float(np.mean(errs)), lag))
    out["ramp"], out["lag"] = best
    return out


def measure(control: dict[str, Any], controllers: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    return {f"{s}/{c}": figures(run(s, c, control)) for s in SCENARIOS for c in controllers}


def show(res: dict[str, dict[str, Any]]) -> None:
    print(f"{'scenario/controller':32s} {'held':>9s} {'ramp':>8s} lag  end")
    for key, f in res.items():
        ok = abs(f["held"]) <= HELD_TOL and f["ramp"] <= RAMP_TOL
        mark = "" if math.isnan(f["held"]) else ("ok" if ok else "MISS")
        print(f"{key:32s} {f['held']:+9.4f} {f['ramp']:8.4f} {f['lag']:3d}  {f['failure'] or '-'} {mark}")


def parse_control(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def search(base: dict[str, Any]) -> None:
    """Grid over (c_n, k_i_xdot), ranked by the worst figure relative to its tolerance."""
    rows = []
    for c_n, k_i in itertools.product((0.85, 0.875, 0.9), (0.0, 0.005, 0.01, 0.02, 0.04, 0.08)):
        ctl = dict(base, c_n=c_n, k_i_xdot=k_i)
        res = measure(ctl, ("fixed", "oracle"))
        worst = max(
            max(abs(f["held"]) / HELD_TOL, f["ramp"] / RAMP_TOL) if not math.isnan(f["held"]) else math.inf
            for f in res.values()
        )
        rows.append((worst, c_n, k_i, res))
        print(f"c_n={c_n:.3f} k_i_xdot={k_i:.3f} worst/tol={worst:.3f}", flush=True)
    rows.sort(key=lambda r: r[0])
    print("\nbest:")
    for worst, c_n, k_i, res in rows[:3]:
        print(f"\nc_n={c_n} k_i_xdot={k_i} worst/tol={worst:.3f}")
        show(res)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--control", action="append", default=[], help="a control override key=value (repeatable)")
    ap.add_argument("--controller", action="append", default=[], help="controllers to run (default: all six)")
    ap.add_argument("--search", action="store_true", help="run the gain grid instead")
    ap.add_argument("--json", help="write the figures to this file")
    a = ap.parse_args()
    control = parse_control(a.control)
    if a.search:
        search(control)
        return
    res = measure(control, tuple(a.controller) or CONTROLLERS)
    show(res)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
