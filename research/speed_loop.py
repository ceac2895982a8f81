"""Forward-speed tracking of the plant's foot-placement loop, and the gain search that
chose its defaults (see docs/model.md, Foot placement).

Figures per controller and scenario (the speed is the apex speed ``info["speed"]``,
the target the hop's ``info["target_speed"]``, m/s):

- ``held``: mean signed speed error over the held part of the profile (the hops after
  the first segment, 121-150 of lateral_050 / lateral_045);
- ``stride``: the mean forward speed along the ramp: the apex speed averaged over each
  hop and the one before (``(xdot_k + xdot_k-1) / 2``, the speed over a stride of two
  hops) against the mean of their targets lagged by L hops, as a mean absolute error
  over hops ``skip_hops + 1`` to the segment's end (6-120), minimised over
  L = 0..``RAMP_MAX_LAG`` (hops before the first are given the first target);
- ``ramp``: the same with each hop's own apex speed, ``min_L mean_k |xdot_k -
  xdot_d,k-L|``; ``lag`` is its minimising L. It differs from ``stride`` only for a
  height controller whose apex alternates hop to hop (the literal ``paper_1d``, whose
  period-2 apex makes the stance and with it the speed alternate: a gait whose period
  is two hops, whose mean speed is the stride's).

Issue 9 asks for ``held`` within 0.02 m/s and the ramp within 0.03 m/s for every
controller that does not fall; each run is marked against both ramp figures (``per hop``
judges ``ramp``, ``stride`` judges ``stride``; docs/model.md, Foot placement).

A controller that fails before the end of the ramp (hop 120) gets no figures; one that
fails in the held part gets ``held`` over the hops it survived (reported with the hop
it fell at).

    python -m research.speed_loop                        # the defaults, every controller
    python -m research.speed_loop --control c_n=0.85 --control k_i_xdot=0
    python -m research.speed_loop --search               # the grid that chose c_n, k_i_xdot
    python -m research.speed_loop --search-feedforward   # the grid that chose k_v_att, k_ts_l

Each search prints its grid and writes the same lines to
``results/speed/speed_loop_search.txt`` / ``speed_loop_search_feedforward.txt``
(``--out`` another file).

The search runs the ``fixed`` (0.27 m) and ``oracle`` controllers, which bracket what
the height controllers do to the apex, over a grid of (``c_n``, ``k_i_xdot``) on both
lateral scenarios and their adiabatic variants (see ``search``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env
from hopper_env import baselines

SCENARIOS = ("lateral_050", "lateral_045")
#: Where the searches write their lines (research/README.md).
RESULTS = Path("results/speed")
#: Every registered baseline (the literal controllers, their readings, the references).
CONTROLLERS = baselines.NAMES
#: Largest lag (hops) allowed between the ramp's target and the speed that follows it.
RAMP_MAX_LAG = 3
#: Acceptance figures of issue 9 (m/s): held mean error and lagged stride-speed error.
HELD_TOL = 0.02
RAMP_TOL = 0.03


class JitterSetting:
    """A tuning workload for the setting feedforward, not a height controller: settings
    that alternate hop to hop with a random amplitude, as a period-2 controller's do,
    ``0.27 + 0.012 (-1)^k u_k + 0.004 n_k`` m (u uniform on [0, 1], n standard normal,
    the env clipping to its action box), drawn from its own seed."""

    needs_env = False

    def __init__(self, seed: int) -> None:
        self.seed = seed
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.k = 0

    def __call__(self, obs: Any) -> float:
        self.k += 1
        sign = 1.0 if self.k % 2 else -1.0
        return float(0.27 + 0.012 * sign * self.rng.uniform() + 0.004 * self.rng.standard_normal())


class NeutralSetting:
    """A workload that stands in for no controller: each hop's setting drawn
    independently, uniform on [``lo``, ``hi``] m, from its own seed (issue 23: no plant
    parameter chosen on a workload that imitates one contestant)."""

    needs_env = False

    def __init__(self, seed: int, lo: float, hi: float) -> None:
        self.seed, self.lo, self.hi = seed, lo, hi
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def __call__(self, obs: Any) -> float:
        return float(self.rng.uniform(self.lo, self.hi))


class ConstantSetting:
    """The same setting (m) at every hop."""

    needs_env = False

    def __init__(self, setting: float) -> None:
        self.setting = setting

    def reset(self) -> None:
        pass

    def __call__(self, obs: Any) -> float:
        return self.setting


def policy_of(name: str) -> Any:
    """A registered baseline, ``jitter:<seed>`` for the tuning workload,
    ``neutral:<seed>:<lo>:<hi>`` for the neutral one, or ``constant:<setting in m>``."""
    if name.startswith("jitter:"):
        return JitterSetting(int(name.split(":", 1)[1]))
    if name.startswith("neutral:"):
        _, seed, lo, hi = name.split(":")
        return NeutralSetting(int(seed), float(lo), float(hi))
    if name.startswith("constant:"):
        return ConstantSetting(float(name.split(":", 1)[1]))
    return baselines.make(name)


def run(scenario: str, controller: str, control: dict[str, Any], seed: int = 0) -> dict[str, Any]:
    """One episode; returns the per-hop speeds, targets, apex heights and settings and
    where it ended."""
    overrides = {"control": control} if control else None
    env = gym.make(hopper_env.ENV_ID, scenario=scenario, overrides=overrides)
    policy = policy_of(controller)
    policy.reset()
    obs, _ = env.reset(seed=seed)
    speeds: list[float] = []
    targets: list[float] = []
    heights: list[float] = []
    settings: list[float] = []
    failure = ""
    while True:
        action = policy(obs, env=env) if policy.needs_env else policy(obs)
        # A float, as the harness passes it (python/hopper_env/bench/episode.py).
        obs, _, terminated, truncated, info = env.step(float(action))
        settings.append(float(info["setting"]))
        if terminated:
            failure = f"{info['failure']} at hop {len(speeds) + 1}"
            break
        speeds.append(float(info["speed"]))
        targets.append(float(info["target_speed"]))
        heights.append(float(info["apex_height"]))
        if truncated:
            break
    env.close()
    return record(scenario, failure, speeds=speeds, targets=targets, apex_heights=heights, settings=settings)


def record(scenario: str, failure: str, **series: list[float]) -> dict[str, Any]:
    """A run's per-hop `series` with where it ended and the scenario's ramp length and
    skipped hops, the record ``figures`` reads."""
    sc = hopper_env.load_scenario(scenario)
    return {
        **series,
        "failure": failure,
        "ramp_hops": int(sc["profile"][0]["hops"]),
        "skip": int(sc.get("skip_hops", 0)),
    }


def figures(r: dict[str, Any]) -> dict[str, Any]:
    """The ``held``, ``stride`` and ``ramp`` figures of one run (see the module docstring)."""
    v, d, n_ramp, skip = r["speeds"], r["targets"], r["ramp_hops"], r["skip"]
    out: dict[str, Any] = {"failure": r["failure"], "held": math.nan, "ramp": math.nan, "lag": -1, "stride": math.nan}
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
    best2 = math.inf
    for lag in range(RAMP_MAX_LAG + 1):
        errs = [
            abs(v[k] + v[k - 1] - d[max(k - lag, 0)] - d[max(k - 1 - lag, 0)]) / 2 for k in range(max(skip, 1), n_ramp)
        ]
        best2 = min(best2, float(np.mean(errs)))
    out["stride"] = best2
    return out


def measure(control: dict[str, Any], controllers: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    return {f"{s}/{c}": figures(run(s, c, control)) for s in SCENARIOS for c in controllers}


def verdict(f: dict[str, Any], ramp_key: str) -> str:
    """``ok`` / ``MISS`` of issue 9's criterion with the ramp figure `ramp_key`; ``fell``
    for a run that did not last (it is not judged)."""
    if f["failure"]:
        return "fell"
    return "ok" if abs(f["held"]) <= HELD_TOL and f[ramp_key] <= RAMP_TOL else "MISS"


def table(res: dict[str, dict[str, Any]]) -> list[str]:
    """The figures as a markdown table, one row per controller and scenario."""
    lines = [
        "| scenario | controller | held | ramp, per hop (lag) | ramp, stride | per hop | stride | end |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, f in res.items():
        sc, ctl = key.split("/", 1)
        held = "-" if math.isnan(f["held"]) else f"{f['held']:+.4f}"
        ramp = "-" if math.isnan(f["ramp"]) else f"{f['ramp']:.4f} ({f['lag']})"
        stride = "-" if math.isnan(f["stride"]) else f"{f['stride']:.4f}"
        marks = ("-", "-") if math.isnan(f["held"]) else (verdict(f, "ramp"), verdict(f, "stride"))
        end = f["failure"] or "-"
        lines.append(f"| {sc} | `{ctl}` | {held} | {ramp} | {stride} | {marks[0]} | {marks[1]} | {end} |")
    return lines


def show(res: dict[str, dict[str, Any]]) -> None:
    print("\n".join(table(res)))


def parse_control(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


#: The search grid and the plants it must hold on (the adiabatic spring is the stiffest
#: plant reading and the first to lose the integral loop's stability).
GRID_C_N = (0.75, 0.8, 0.825, 0.85, 0.875)
GRID_K_I = (0.0, 0.0025, 0.005, 0.0075, 0.01, 0.0125, 0.015, 0.02, 0.03)
SEARCH_SCENARIOS = SCENARIOS + ("configs/lateral_050_adiabatic.json", "configs/lateral_045_adiabatic.json")


def grid_point(ctl: dict[str, Any], workload: tuple[str, ...]) -> tuple[bool, float, list[tuple[str, dict[str, Any]]]]:
    """Flies `workload` on every search scenario under the loop gains `ctl`: whether every
    run survives, the worst figure relative to its tolerance (``held`` and the per-hop
    ramp) over the lateral runs that last, and those runs' figures with their controller."""
    worst, alive = 0.0, True
    lasting: list[tuple[str, dict[str, Any]]] = []
    for sc in SEARCH_SCENARIOS:
        for c in workload:
            f = figures(run(sc, c, ctl))
            alive &= not f["failure"]
            if sc in SCENARIOS and not f["failure"]:
                worst = max(worst, abs(f["held"]) / HELD_TOL, f["ramp"] / RAMP_TOL)
                lasting.append((c, f))
    return alive, worst, lasting


def say(lines: list[str], line: str) -> None:
    """Prints `line` as it comes (a search takes minutes) and keeps it for the file."""
    print(line, flush=True)
    lines.append(line)


def print_best(lines: list[str], ok: list[tuple[float, float, float]], names: tuple[str, str]) -> None:
    """The admissible points (worst/tol, first gain, second gain), best first."""
    ok.sort()
    say(lines, f"\nadmissible (worst/tol, {names[0]}, {names[1]}), best first:")
    for row in ok[:8]:
        say(lines, f"  {row[0]:.3f}  {names[0]}={row[1]}  {names[1]}={row[2]}")


def search(base: dict[str, Any]) -> list[str]:
    """Grid over (c_n, k_i_xdot) with ``fixed`` and ``oracle``. A point is admissible when
    both controllers survive every search scenario at k_i_xdot and at twice it (a gain
    margin of 2 on the integral loop, whose instability is a slow speed oscillation
    growing over 10-20 hops); the default is the admissible point with the smallest
    worst figure relative to its tolerance on the two lateral scenarios. Returns the
    lines it printed."""
    lines: list[str] = []
    survived: dict[tuple[float, float], bool] = {}
    score: dict[tuple[float, float], float] = {}
    for c_n, k_i in itertools.product(GRID_C_N, GRID_K_I):
        alive, worst, _ = grid_point(dict(base, c_n=c_n, k_i_xdot=k_i), ("fixed", "oracle"))
        survived[(c_n, k_i)] = alive
        score[(c_n, k_i)] = worst if alive else math.inf
        say(lines, f"c_n={c_n:.3f} k_i_xdot={k_i:.4f} survives={alive!s:5s} worst/tol={score[(c_n, k_i)]:.3f}")
    ok = []
    for (c_n, k_i), worst in score.items():
        doubled = [k for k in GRID_K_I if k >= 2 * k_i - 1e-12]
        margin = bool(doubled) and survived.get((c_n, doubled[0]), False) if k_i > 0 else False
        if worst < math.inf and margin:
            ok.append((worst, c_n, k_i))
    print_best(lines, ok, ("c_n", "k_i_xdot"))
    return lines


#: The feedforward grid: attitude damping k_v_att (N m s/rad) x stance-time slope k_ts_l
#: (s/m), flown with `fixed`, `oracle` and the jitter workload on its tuning seeds (never
#: the scored seed 0; speed figures are judged per hop).
GRID_K_V_ATT = (10.0, 15.0, 20.0, 25.0, 30.0)
GRID_K_TS_L = (0.0, 0.3, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8)
TUNING_SEEDS = (1001, 1002, 1003)


def search_feedforward(base: dict[str, Any]) -> list[str]:
    """Grid over (k_v_att, k_ts_l). A point is admissible when every run of the workload
    survives every search scenario; the default is the admissible point with the smallest
    worst figure relative to its tolerance (``held`` and the per-hop ramp) on the two
    lateral scenarios. Returns the lines it printed."""
    workload = ("fixed", "oracle") + tuple(f"jitter:{s}" for s in TUNING_SEEDS)
    lines: list[str] = []
    ok = []
    for k_v, k_ts in itertools.product(GRID_K_V_ATT, GRID_K_TS_L):
        alive, worst, lasting = grid_point(dict(base, k_v_att=k_v, k_ts_l=k_ts), workload)
        jitter = [f["ramp"] for c, f in lasting if c.startswith("jitter")]
        score = worst if alive else math.inf
        mean_j = float(np.mean(jitter)) if jitter else math.nan
        say(
            lines,
            f"k_v_att={k_v:5.1f} k_ts_l={k_ts:.2f} survives={alive!s:5s} worst/tol={score:.3f} "
            f"jitter ramp mean={mean_j:.4f}",
        )
        if alive:
            ok.append((score, k_v, k_ts))
    print_best(lines, ok, ("k_v_att", "k_ts_l"))
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--control", action="append", default=[], help="a control override key=value (repeatable)")
    ap.add_argument("--controller", action="append", default=[], help="controllers to run (default: every baseline)")
    ap.add_argument("--search", action="store_true", help="run the (c_n, k_i_xdot) grid instead")
    ap.add_argument("--search-feedforward", action="store_true", help="run the (k_v_att, k_ts_l) grid instead")
    ap.add_argument("--json", help="write the figures to this file")
    ap.add_argument("--md", help="write the table, with how it was made, to this markdown file")
    ap.add_argument("--out", help="with a search: write its lines to this file instead of results/speed/")
    a = ap.parse_args()
    control = parse_control(a.control)
    if a.search or a.search_feedforward:
        lines = search(control) if a.search else search_feedforward(control)
        name = "speed_loop_search.txt" if a.search else "speed_loop_search_feedforward.txt"
        out = Path(a.out) if a.out else RESULTS / name
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("\n".join(lines) + "\n")
        return
    res = measure(control, tuple(a.controller) or CONTROLLERS)
    show(res)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    if a.md:
        head = [
            "# Forward-speed tracking of every baseline",
            "",
            f"Written by `python -m research.speed_loop --md {a.md}` (hopper_env "
            f"{hopper_env.__version__}, plant version {hopper_env.PLANT_VERSION}, seed 0; definitions in the "
            "script's docstring and docs/model.md, "
            "Foot placement). Speeds in m/s: `held` is the mean signed error over hops 121-150; the ramp "
            "figures are mean absolute errors over hops 6-120 against the lagged target, of each hop's "
            "apex speed (`per hop`) and of the mean over the hop and the one before (`stride`). "
            f"Criterion: held within {HELD_TOL} and ramp within {RAMP_TOL}, judged with each ramp figure; "
            "a run that fell is not judged.",
            "",
        ]
        with open(a.md, "w") as fh:
            fh.write("\n".join(head + table(res)) + "\n")


if __name__ == "__main__":
    main()
