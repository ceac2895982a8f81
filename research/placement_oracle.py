"""Can a foot placement hold the speed hop by hop under a period-2 height controller,
and what must it add to the neutral point? (docs/model.md, Foot placement; issue 9.)

The plant's placement rule adds ``k_i_xdot * z`` to the foot offset x_f, where z is the
integral state carried in the snapshot (``EnvState.sim.inputs.xdot_err_sum``). Setting
z in a snapshot before a hop therefore shifts that hop's x_f by any constant we like,
which is the one thing a foot-placement loop chooses per hop: where the foot lands.
This script uses that knob as an oracle. At each apex, after the height controller has
chosen its setting, it flies copies of the environment with extra offsets and keeps the
one nearest 0 whose next apex speed lies within ``band`` of the hop's target:

- if the loop's own placement (extra offset 0) already lands within the band, it is kept;
- otherwise the oracle flies a grid of extra offsets (``GRID``, -40 to +40 mm), takes the
  in-band one nearest 0 that does not fail, and bisects toward 0 for the band's edge;
- if no grid offset lands in the band, it bisects the crossing of the target nearest 0
  (the deadbeat band 0), else takes the surviving offset whose speed is nearest the
  target; if every offset fails, the hop is flown with offset 0 (and fails).

The loop's own integral state is carried on as the plant would carry it (the sum of the
apex speed errors, clamped), so the extra offset is the oracle's alone. ``band = inf``
never intervenes and reproduces ``speed_loop.run`` bit for bit; ``band = 0`` is the
deadbeat placement, every hop on target.

It runs the three controllers whose speed alternated under plant version 2 with three
sets of loop gains (``LOOPS``): version 2's (no setting feedforward, k_v,att = 10), whose
gait no placement holds hop by hop on lateral_050; version 2's with the attitude damping
of version 3 (k_v,att = 20), whose gait the oracle holds; and version 3's defaults, which
hold it without the oracle. ``fit`` reads the deadbeat offsets of the second set as the
neutral point's stance-time correction c_N xdot k_ts_l (l_set - l_set,prev) / 2 and
returns the least-squares k_ts_l, the value the default is checked against.

    python -m research.placement_oracle --md results/speed/placement_oracle.md \
        --json results/speed/placement_oracle.json
"""

from __future__ import annotations

import argparse
import json
import math
import platform
from typing import Any, cast

import gymnasium as gym
import numpy as np

import hopper_env
from hopper_env import baselines
from research import speed_loop

#: The controllers whose per-hop ramp figure missed 0.03 m/s under plant version 2.
CONTROLLERS = ("paper_1d", "paper_1d_measured_apex", "paper_2d_theta_ahead_symmetric_lo")
#: Bands (m/s) on each hop's apex-speed error: none (the loop alone), deadbeat, issue 9's
#: ramp figure, and looser.
BANDS = (math.inf, 0.0, 0.03, 0.1)
#: Loop gains flown (control overrides) and the bands each is flown with.
LOOPS: dict[str, tuple[dict[str, float], tuple[float, ...]]] = {
    "v2": ({"k_ts_l": 0.0, "k_v_att": 10.0}, BANDS),
    "v2, k_v_att 20": ({"k_ts_l": 0.0, "k_v_att": 20.0}, BANDS[:3]),
    "v3": ({"k_ts_l": 0.65, "k_v_att": 20.0}, (math.inf,)),
    "v4": ({}, (math.inf,)),
}
#: The loop whose deadbeat offsets `fit` reads.
FIT_LOOP = "v2, k_v_att 20"
#: Extra foot offsets the oracle flies when the loop's own misses the band, m.
GRID = np.linspace(-0.04, 0.04, 33)
#: Bisection steps from the in-band grid offset toward 0 (the edge to about 1e-9 m).
REFINE_STEPS = 25


def _with_offset(state: str, z: float) -> str:
    snap = json.loads(state)
    snap["sim"]["inputs"]["xdot_err_sum"] = z
    return json.dumps(snap)


def run(
    scenario: str, controller: str, band: float, max_hops: int | None = None, control: dict[str, Any] | None = None
) -> dict[str, Any]:
    """One episode with the oracle's per-hop offsets (`control`: overrides of the plant's
    loops, as ``speed_loop.run`` takes them); the record ``speed_loop.figures`` reads, plus
    each hop's extra offset (m), setting (m), apex height (m) and apex pitch (rad)."""
    env = gym.make(hopper_env.ENV_ID, scenario=scenario, overrides={"control": control} if control else None)
    core = cast(hopper_env.PneumaticHopperEnv, env.unwrapped)
    gains = core.config["control"]
    k_i, clip = float(gains["k_i_xdot"]), float(gains["x_f_i_clip"])
    if k_i <= 0.0:
        raise ValueError(f"control.k_i_xdot = {k_i}: the oracle shifts x_f through the integral term, needs > 0")
    policy = baselines.make(controller)
    policy.reset()
    obs, _ = env.reset(seed=0)
    z_loop = 0.0
    speeds: list[float] = []
    targets: list[float] = []
    offsets: list[float] = []
    settings: list[float] = []
    heights: list[float] = []
    pitches: list[float] = []
    failure = ""
    while max_hops is None or len(speeds) < max_hops:
        action = float(policy(obs))
        state = core.get_state()

        def fly(
            extra: float, state: str = state, z_loop: float = z_loop, action: float = action
        ) -> tuple[float, tuple[Any, ...]]:
            """Next apex speed with `extra` m added to x_f (nan if the hop fails), and the
            step's result; the env is left after that hop."""
            core.set_state(_with_offset(state, z_loop + extra / k_i))
            result = env.step(action)
            return (math.nan if result[2] else float(result[4]["speed"])), result

        extra = 0.0
        if band == math.inf:
            result = fly(0.0)[1]
        else:
            v0, result = fly(0.0)
            target = float(result[4]["target_speed"])
            if math.isnan(v0) or abs(v0 - target) > band:
                extra = _choose(fly, target, band)
                # The trials left the env elsewhere: fly the chosen hop.
                result = fly(extra)[1]
        obs, _, terminated, truncated, info = result
        if terminated:
            failure = f"{info['failure']} at hop {len(speeds) + 1}"
            break
        # The plant's own integral update (docs/model.md, Integral term), without the oracle's share.
        z_loop = float(np.clip(z_loop + info["speed"] - info["target_speed"], -clip / k_i, clip / k_i))
        speeds.append(float(info["speed"]))
        targets.append(float(info["target_speed"]))
        offsets.append(extra)
        settings.append(float(info["setting"]))
        heights.append(float(info["apex_height"]))
        pitches.append(float(core.observation64()[2]))
        if truncated:
            break
    env.close()
    return speed_loop.record(
        scenario,
        failure,
        speeds=speeds,
        targets=targets,
        offsets=offsets,
        settings=settings,
        apex_heights=heights,
        apex_pitches=pitches,
    )


def _choose(fly: Any, target: float, band: float) -> float:
    """The extra offset nearest 0 whose hop lands within `band` of `target` (see the docstring)."""
    speeds = np.array([fly(float(x))[0] for x in GRID])
    alive = ~np.isnan(speeds)
    inside = alive & (np.abs(speeds - target) <= band)
    if inside.any():
        x_in, x_out = float(GRID[np.argmin(np.where(inside, np.abs(GRID), np.inf))]), 0.0
        for _ in range(REFINE_STEPS):
            mid = 0.5 * (x_in + x_out)
            v = fly(mid)[0]
            if not math.isnan(v) and abs(v - target) <= band:
                x_in = mid
            else:
                x_out = mid
        return x_in
    # A band narrower than the grid's steps (the deadbeat band 0): bisect the crossing nearest 0.
    err = speeds - target
    crossings = [i for i in range(len(GRID) - 1) if alive[i] and alive[i + 1] and err[i] * err[i + 1] < 0.0]
    if crossings:
        i = min(crossings, key=lambda j: abs(GRID[j] + GRID[j + 1]))
        lo, hi, e_lo = float(GRID[i]), float(GRID[i + 1]), float(err[i])
        for _ in range(REFINE_STEPS + 15):
            mid = 0.5 * (lo + hi)
            v = fly(mid)[0]
            if math.isnan(v):
                break
            if (v - target) * e_lo > 0.0:
                lo, e_lo = mid, v - target
            else:
                hi = mid
        v_hi = fly(hi)[0]
        return hi if not math.isnan(v_hi) and abs(v_hi - target) < abs(e_lo) else lo
    if alive.any():
        return float(GRID[np.argmin(np.where(alive, np.abs(err), np.inf))])
    return 0.0


def summary(r: dict[str, Any]) -> dict[str, Any]:
    """``speed_loop.figures`` of the run, plus the largest extra offset and the hops flown."""
    f = speed_loop.figures(r)
    f["hops"] = len(r["speeds"])
    f["max_offset_mm"] = 1e3 * max((abs(x) for x in r["offsets"]), default=0.0)
    f["interventions"] = sum(1 for x in r["offsets"] if x != 0.0)
    return f


def table(res: dict[str, dict[str, Any]]) -> list[str]:
    lines = [
        "| loop gains | scenario | controller | band | hops flown | end | held | ramp, per hop (lag) "
        "| ramp, stride | hops moved | largest offset (mm) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, f in res.items():
        loop, sc, ctl, band = key.split("/")
        held = "-" if math.isnan(f["held"]) else f"{f['held']:+.4f}"
        ramp = "-" if math.isnan(f["ramp"]) else f"{f['ramp']:.4f} ({f['lag']})"
        stride = "-" if math.isnan(f["stride"]) else f"{f['stride']:.4f}"
        lines.append(
            f"| {loop} | {sc} | `{ctl}` | {band} | {f['hops']} | {f['failure'] or '-'} | {held} | {ramp} | {stride} "
            f"| {f['interventions']} | {f['max_offset_mm']:.1f} |"
        )
    return lines


def default_gains() -> dict[str, Any]:
    """The plant's default loop gains (the configuration's `control` section)."""
    env = gym.make(hopper_env.ENV_ID)
    gains: dict[str, Any] = cast(hopper_env.PneumaticHopperEnv, env.unwrapped).config["control"]
    env.close()
    return gains


def fit(records: list[dict[str, Any]], c_n: float, skip: int = 6) -> tuple[float, float]:
    """Least-squares k_ts_l (s/m) and the rms residual (m) of deadbeat offsets read as
    c_N xdot k_ts_l (l_set - l_set,prev) / 2, xdot the apex speed before the hop."""
    x: list[float] = []
    y: list[float] = []
    for r in records:
        v, a, o = r["speeds"], r["settings"], r["offsets"]
        for k in range(max(skip, 1), len(o)):
            x.append(0.5 * c_n * v[k - 1] * (a[k] - a[k - 1]))
            y.append(o[k])
    xs, ys = np.array(x), np.array(y)
    k_ts_l = float(xs @ ys / (xs @ xs))
    return k_ts_l, float(np.sqrt(np.mean((ys - k_ts_l * xs) ** 2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", help="write the figures and per-hop records to this file")
    ap.add_argument("--md", help="write the tables, with how they were made, to this markdown file")
    a = ap.parse_args()
    res: dict[str, dict[str, Any]] = {}
    records: dict[str, dict[str, Any]] = {}
    for loop, (control, bands) in LOOPS.items():
        for sc in speed_loop.SCENARIOS:
            for ctl in CONTROLLERS:
                for band in bands:
                    key = f"{loop}/{sc}/{ctl}/{'none' if band == math.inf else band}"
                    r = run(sc, ctl, band, control=control)
                    res[key] = summary(r)
                    records[key] = r
                    print(table({key: res[key]})[-1], flush=True)
    defaults = default_gains()
    c_n, default = float(defaults["c_n"]), float(defaults["k_ts_l"])
    deadbeat = [
        r for k, r in records.items() if k.startswith(FIT_LOOP + "/") and k.endswith("/0.0") and not r["failure"]
    ]
    k_ts_l, rms = fit(deadbeat, c_n)
    fit_line = (
        f"Fit of the deadbeat offsets of `{FIT_LOOP}` ({len(deadbeat)} runs, hops 7-150) as c_N xdot k_ts_l "
        f"(l_set - l_set,prev) / 2: k_ts_l = {k_ts_l:.3f} s/m, rms residual {1e3 * rms:.2f} mm "
        f"(the default is {default} s/m)."
    )
    print(fit_line)
    cmd = "python -m research.placement_oracle" + "".join(
        f" --{k} {v}" for k, v in (("md", a.md), ("json", a.json)) if v
    )
    if a.json:
        with open(a.json, "w") as fh:
            meta = {
                "command": cmd,
                "hopper_env": hopper_env.__version__,
                "plant_version": hopper_env.PLANT_VERSION,
                "python": platform.python_version(),
                "numpy": np.__version__,
                "seed": 0,
                "grid_m": [float(x) for x in GRID],
                "loops": {k: v[0] for k, v in LOOPS.items()},
                "fit": {"loop": FIT_LOOP, "k_ts_l": k_ts_l, "rms_m": rms, "runs": len(deadbeat)},
            }
            json.dump({"meta": meta, "figures": res, "runs": records}, fh, indent=1)
    if a.md:
        head = [
            "# Foot-placement oracle: the per-hop speed under the period-2 height controllers",
            "",
            f"Written by `{cmd}` (hopper_env {hopper_env.__version__}, plant version {hopper_env.PLANT_VERSION}, "
            "seed 0; method in the script's docstring and docs/model.md, Foot placement). At each apex the "
            "oracle adds to the loop's foot offset the extra offset nearest 0 (within -40 ... +40 mm) whose hop "
            "lands within `band` m/s of the target speed, found by flying copies of the environment; `none` is "
            "the loop alone (as in `speed_loop.md`), `0` the deadbeat placement. Loop gains: `v2` is plant "
            "version 2's (k_ts_l = 0, k_v_att = 10), `v2, k_v_att 20` the same with version 3's attitude "
            "damping, `v3` version 3's (k_ts_l = 0.65, k_v_att = 20), `v4` the defaults. Figures as in "
            "`speed_loop.md` (m/s): `held` over hops 121-150, the ramp "
            "figures over hops 6-120 (none for a run that fell before hop 120). `hops moved`: hops the oracle "
            "changed; `largest offset`: its largest extra offset.",
            "",
        ]
        with open(a.md, "w") as fh:
            fh.write("\n".join(head + table(res) + ["", fit_line]) + "\n")


if __name__ == "__main__":
    main()
