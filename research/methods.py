"""Steps and vector-field evaluations per hop that other integration methods need for
the accuracy constraint of docs/integrator.md, Accuracy (apex heights within 1e-7 m of a
core run at rtol 1e-11), measured on the independent scipy model of
``tests/reference/scipy_reference.py`` (the same plant, so the counts carry over to the core; its times
do not, and are not reported).

    python -m research.methods [--hops 20] [--out results/perf/methods.json]

For each scipy method (RK45 = Dormand-Prince 5(4) as the core's, DOP853, and the stiff
Radau and BDF with finite-difference Jacobians) and each rtol of a sweep (atol = rtol / 10,
atol of the foot entries and the pitch rate = 10 rtol, the core's default ratios), it
records per hop: accepted steps, right-hand-side evaluations, Jacobian evaluations, LU
decompositions, and the largest apex deviation from the core at rtol 1e-11.

It also records the eigenvalues of the free-flight Jacobian (central differences of the
reference model's vector field) at the apex where the descent of hop 6 starts, with the
setting applied: the modes an integrator has to keep stable (the fast ones) and to
resolve (the slower decaying ones) in flight (docs/integrator.md, Alternatives measured).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import hopper_env
from tests.reference import scipy_reference

SETTING = 0.27
METHODS = ("RK45", "DOP853", "Radau", "BDF")
RTOLS = (1e-5, 1e-6, 1e-7, 1e-8)


class CountingHopper(scipy_reference.ScipyHopper):
    """The reference hopper with a chosen solve_ivp method and work counters."""

    def __init__(self, method: str, *args: Any) -> None:
        super().__init__(*args)
        self.method = method
        self.counts = {"steps": 0, "nfev": 0, "njev": 0, "nlu": 0}

    def _record(self, sol: Any) -> None:
        self.counts["steps"] += len(sol.t) - 1
        for k in ("nfev", "njev", "nlu"):
            self.counts[k] += int(getattr(sol, k))


def run(method: str, scenario: str, hops: int, rtol: float, reference: list[float]) -> dict[str, Any]:
    env = hopper_env.PneumaticHopperEnv(scenario=scenario)
    cfg = json.loads(env.core.config_json())
    sc = json.loads(env.core.scenario_json())
    targets = env.targets
    atol = np.full(10, rtol / 10)
    atol[[3, 4, 7, 8, 9]] = rtol * 10
    h = CountingHopper(method, cfg, sc["initial"]["y0"], rtol, atol, sc["initial"]["xdot0"])
    out: dict[str, Any] = {"method": method, "rtol": rtol, "hops": hops}
    try:
        ys = [h.hop(SETTING, float(targets[k][1])) for k in range(hops)]
    except RuntimeError as e:  # the reference's own failures, e.g. stop chattering
        return {**out, "failed": str(e)}
    out.update({f"{k}_per_hop": v / hops for k, v in h.counts.items()})
    out["max_apex_deviation_m"] = max(abs(a - b) for a, b in zip(ys, reference))
    return out


def flight_eigenvalues(scenario: str, hops: int = 5) -> list[list[float]]:
    """Eigenvalues (real, imaginary; 1/s) of the free-flight Jacobian at the apex after
    `hops` hops of a constant setting, the leg released to that setting; by real part."""
    env = hopper_env.PneumaticHopperEnv(scenario=scenario)
    cfg = json.loads(env.core.config_json())
    sc = json.loads(env.core.scenario_json())
    targets = env.targets
    h = scipy_reference.ScipyHopper(cfg, sc["initial"]["y0"], 1e-10, 1e-11, sc["initial"]["xdot0"])
    for k in range(hops):
        h.hop(SETTING, float(targets[k][1]))
    m, s = h.m, h.s.copy()
    m.l_set, m.xdot_d = SETTING, float(targets[hops][1])
    eps = 1e-7
    jac = np.empty((10, 10))
    for j in range(10):
        e = np.zeros(10)
        e[j] = eps
        jac[:, j] = (m.flight(s + e, False)[0] - m.flight(s - e, False)[0]) / (2 * eps)
    ev = sorted(np.linalg.eigvals(jac), key=lambda z: (z.real, z.imag))
    return [[float(z.real), float(z.imag)] for z in ev]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="lateral_050")
    p.add_argument("--hops", type=int, default=20)
    p.add_argument("--out", type=Path, default=Path("results/perf/methods.json"))
    args = p.parse_args()
    reference, _ = scipy_reference.run_rust(args.scenario, SETTING, args.hops, 1e-11, 1e-12, 1e-12)
    rows = []
    for method in METHODS:
        for rtol in RTOLS:
            r = run(method, args.scenario, args.hops, rtol, reference)
            rows.append(r)
            if "failed" in r:
                print(f"{method:7s} rtol {rtol:.0e}: failed ({r['failed']})", flush=True)
                continue
            print(
                f"{method:7s} rtol {rtol:.0e}: {r['steps_per_hop']:6.1f} steps, {r['nfev_per_hop']:7.1f} f-evals, "
                f"{r['njev_per_hop']:5.1f} Jacobians, {r['nlu_per_hop']:5.1f} LU per hop; "
                f"apex dev. {r['max_apex_deviation_m']:.1e} m",
                flush=True,
            )
    eig = flight_eigenvalues(args.scenario)
    print("free-flight eigenvalues at an apex (1/s):", ", ".join(f"{a:.3g}{b:+.3g}j" for a, b in eig))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    out = {
        "scenario": args.scenario,
        "hops": args.hops,
        "setting_m": SETTING,
        "runs": rows,
        "flight_eigenvalues_at_apex_6": eig,
    }
    args.out.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
