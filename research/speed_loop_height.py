"""Whether the foot placement's speed loop holds a small speed error against the apex
height it hops at (docs/environment3d.md, Scenarios): the planar plant hopping in place
at a target apex held by the oracle, started with a forward speed of 0.05 m/s (the
commanded speed 0), for 60 hops. A loop that holds shrinks the speed; one that does not
grows it hop by hop until the foot slips. Planar on purpose: the 3-D plant's lateral
axis runs the same loop (docs/model3d.md, Low-level loops), and the planar shipped
scenarios never excite it at these heights (every hop of `vertical` starts at rest).

    python -m research.speed_loop_height [--out results/model3d/speed_loop_height]

Writes ``<out>.md`` and ``<out>.json``; about half a minute.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import hopper_env
from hopper_env import _core, baselines
from hopper_env.env import PneumaticHopperEnv

HEIGHTS = (0.45, 0.50, 0.55, 0.60, 0.65, 0.70)
XDOT0 = 0.05
HOPS = 60


def fly(y_d: float) -> dict[str, object]:
    """One episode at target `y_d`: the speeds at the apexes and how it ended."""
    sc = {
        "name": f"hold_{y_d:.2f}",
        "initial": {"y0": y_d, "xdot0": XDOT0},
        "profile": [{"hops": HOPS, "y_d": y_d}],
    }
    env = PneumaticHopperEnv(scenario=sc, env_version=1)
    oracle = baselines.make("oracle")
    obs, _ = env.reset(seed=0)
    speeds: list[float] = []
    failure = None
    for _ in range(HOPS):
        obs, _, term, trunc, info = env.step([oracle(obs, env=env)])
        speeds.append(float(info["speed"]))
        if term:
            failure = info["failure"]
            break
        if trunc:
            break
    s = np.abs(np.array(speeds))
    return {
        "target_m": y_d,
        "hops_flown": len(speeds),
        "failure": failure,
        "max_speed_mps": float(s.max()),
        "last_speed_mps": float(s[-1]),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/model3d/speed_loop_height")
    args = ap.parse_args(argv)
    rows = [fly(y) for y in HEIGHTS]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "command": "python -m research.speed_loop_height",
        "hopper_env": hopper_env.__version__,
        "plant_version": _core.PLANT_VERSION,
        "commit": _core.BUILD_COMMIT,
        "xdot0_mps": XDOT0,
        "hops": HOPS,
    }
    out.with_suffix(".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    lines = [
        "# The speed loop against the apex height",
        "",
        f"Written by `{meta['command']}` (hopper_env {meta['hopper_env']}, plant version "
        f"{meta['plant_version']}, commit {meta['commit']}). The planar plant hops in place at "
        f"the target apex, held by the oracle, from a forward speed of {XDOT0} m/s with "
        f"the commanded speed 0, for {HOPS} hops.",
        "",
        "| target apex (m) | hops flown | ended by | largest speed (m/s) | last speed (m/s) |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['target_m']:.2f} | {r['hops_flown']} | {r['failure'] or 'truncation'} | "
            f"{r['max_speed_mps']:.3g} | {r['last_speed_mps']:.3g} |"
        )
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
