"""All performance figures of docs/performance.md in one run, written to
``results/perf/perf.json``, ``results/perf/perf.md`` and ``results/perf/vector_scaling.png``.

Run from the repository root after building the release extension into a venv
(``pip install ".[test]"``); cargo must be on the PATH for the core figures:

    python -m research.perf [--seconds 1.0] [--out results/perf]

What it measures (constant setting 0.27 m throughout, every figure the best of a few
timed rounds, so a disturbance by other load shows as a lower figure, never a higher one):

- core: ``cargo run --release --example perf_core`` (hops/s and integrator steps per
  hop of ``vertical`` and ``lateral_050`` on one thread, and the tolerance sweep of the
  largest apex deviation of a 150-hop ``lateral_050`` run from the same run at rtol 1e-11);
- the Rust env through the binding (``env.unwrapped.core.step``) and one env through
  ``gymnasium.make`` (with gymnasium's default wrappers);
- the Python-side cost of a step, by difference: the time per hop through the binding or
  through ``gymnasium.make`` minus the time per hop of the core measured in Rust on the
  same scenario (the core's work is identical in both; what remains is argument parsing,
  the observation array, the info dict and, for ``gymnasium.make``, the wrappers);
- the native vector env against ``num_envs`` 1, 8, 64, 512, 4096 and threads 1 and 2,
  with the resident memory per sub-environment (RSS growth from building and resetting
  the vector env, divided by ``num_envs``) and the size of one serialised snapshot;
- the independent ``scipy.integrate.solve_ivp`` reference (``tests/reference/scipy_reference.py``)
  side by side with the core through the binding, at the same tolerances, each with its
  largest apex deviation from a core run at rtol 1e-11 (so the accuracy of both is shown,
  not assumed).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env
from tests.reference import scipy_reference

SETTING = 0.27
ROUNDS = 3
#: Alternate rounds of the 1- and 2-thread vector envs: their ratio is the noisiest figure.
VECTOR_ROUNDS = 5
NUM_ENVS = (1, 8, 64, 512, 4096)
THREADS = (1, 2)
#: The core's default integrator (docs/integrator.md, Accuracy).
DEFAULT_TOLS: dict[str, Any] = {"method": "dop853", "rtol": 1e-6, "atol": 1e-7, "atol_fast": 1e-5}
#: scipy's RK45 at the tolerances at which Dormand-Prince holds the accuracy constraint
#: (the core's previous default), so that both sides hold it.
SCIPY_TOLS = {"rtol": 3e-8, "atol": 3e-9, "atol_fast": 3e-7}
#: The reference both are measured against.
TIGHT_TOLS: dict[str, Any] = {"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}


def sh(*cmd: str) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> dict[str, Any]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average_at_start": list(os.getloadavg()),
        "platform": platform.platform(),
        "rustc": sh("rustc", "--version"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
        "hopper_env": hopper_env.__version__,
        "git_commit": sh("git", "rev-parse", "HEAD"),
        "git_dirty": sh("git", "status", "--porcelain", "--untracked-files=no") not in ("", "unknown"),
    }


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def one_round(run: Any, seconds: float) -> float:
    """Hops/s of one round of about `seconds`; `run()` does some hops and returns how many."""
    hops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        hops += run()
    return hops / (time.perf_counter() - start)


def best_rate(run: Any, seconds: float) -> float:
    """Best hops/s over ROUNDS rounds of `seconds` (see `one_round`)."""
    return max(one_round(run, seconds) for _ in range(ROUNDS))


def gym_make_rate(scenario: str, seconds: float) -> float:
    env = gym.make(hopper_env.ENV_ID, scenario=scenario)
    action = np.array([SETTING], dtype=np.float32)
    env.reset(seed=0)

    def run() -> int:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return 100

    rate = best_rate(run, seconds)
    env.close()
    return rate


def binding_rate(scenario: str, seconds: float) -> float:
    core = gym.make(hopper_env.ENV_ID, scenario=scenario).unwrapped.core  # type: ignore[attr-defined]
    core.reset(0)

    def run() -> int:
        for _ in range(100):
            _, _, terminated, truncated, _ = core.step(SETTING)
            if terminated or truncated:
                core.reset(None)
        return 100

    return best_rate(run, seconds)


class ZeroWorkCore:
    """Stands in for the binding's core: `step` returns a recorded result at once, so a
    `gymnasium.make` step on it costs only the Python layer (wrappers, the env's
    `step`, action parsing), without the binding's conversion."""

    def __init__(self, core: Any) -> None:
        self._result = core.step(SETTING)
        self._obs = core.observation32()

    def step(self, _action: float) -> Any:
        return self._result

    def observation32(self) -> Any:
        return self._obs


def zero_work_step_us(scenario: str) -> float:
    """µs of one `gymnasium.make` step whose core does no work (best of rounds)."""
    env = gym.make(hopper_env.ENV_ID, scenario=scenario)
    env.reset(seed=0)
    action = np.array([SETTING], dtype=np.float32)
    env.step(action)  # gymnasium's passive checker looks at the first step only
    inner = env.unwrapped
    inner._core = ZeroWorkCore(inner._core)  # type: ignore[attr-defined]
    n = 20_000
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(n):
            env.step(action)
        best = min(best, (time.perf_counter() - start) / n)
    return best * 1e6


def vector_env(scenario: str, num_envs: int, threads: int) -> Any:
    envs = gym.make_vec(
        hopper_env.ENV_ID,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        num_threads=threads,
    )
    envs.reset(seed=0)
    return envs


#: Hops of one vector-env round: each round resets the env and steps it this many hops
#: (at least two steps), so both envs of a pair do the same hops (see `vector_pair`).
VECTOR_ROUND_HOPS = 8192


def vector_pair(scenario: str, num_envs: int) -> list[dict[str, Any]]:
    """The vector env on one thread and on two, timed in alternate rounds so that a slow
    drift of the machine falls on both alike; each keeps its best round, and the
    two-thread point also carries the per-round ratios two / one. A round resets the env
    (seed 0, untimed) and times a fixed number of steps, so that both envs fly the same
    hops: rounds of a fixed time would leave the faster env further into its episodes,
    among the costlier hops at speed."""
    before = rss_bytes()
    one = vector_env(scenario, num_envs, 1)
    grown = rss_bytes() - before
    two = vector_env(scenario, num_envs, 2)
    actions = np.full((num_envs, 1), SETTING, dtype=np.float32)
    steps = max(2, VECTOR_ROUND_HOPS // num_envs)

    def timed(envs: Any) -> float:
        envs.reset(seed=0)
        hops = 0
        start = time.perf_counter()
        for _ in range(steps):
            _, _, _, _, info = envs.step(actions)
            hops += int(info["_hop"].sum())  # autoreset steps are not hops
        return hops / (time.perf_counter() - start)

    rates: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(VECTOR_ROUNDS):
        rates[1].append(timed(one))
        rates[2].append(timed(two))
    snapshot = len(one.unwrapped.core.get_state(0))
    one.close()
    two.close()
    ratios = [b / a for a, b in zip(rates[1], rates[2])]
    return [
        {
            "num_envs": num_envs,
            "threads": th,
            "steps_per_round": steps,
            "hops_per_s": max(rates[th]),
            "rss_growth_per_env_bytes": grown / num_envs,
            "snapshot_json_bytes": snapshot,
            **({"ratio_per_round": ratios, "ratio_median": float(np.median(ratios))} if th == 2 else {}),
        }
        for th in THREADS
    ]


def cpu_steal_ticks() -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs so far (/proc/stat): the time the host ran
    something else while this VM's CPUs wanted to run."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    except (OSError, ValueError, IndexError):
        return (0, 0)
    return (fields[7] if len(fields) > 7 else 0, sum(fields))


def scipy_side_by_side(scenario: str, hops: int) -> dict[str, Any]:
    s, t = SCIPY_TOLS, DEFAULT_TOLS
    ys_s, t_s = scipy_reference.run_scipy(scenario, SETTING, hops, s["rtol"], s["atol"], s["atol_fast"])
    core = (scenario, SETTING, hops, t["rtol"], t["atol"], t["atol_fast"], t["method"])
    t_r = min(scipy_reference.run_rust(*core)[1] for _ in range(20))
    ys_r = scipy_reference.run_rust(*core)[0]
    tight = TIGHT_TOLS
    ys_ref = scipy_reference.run_rust(
        scenario, SETTING, hops, tight["rtol"], tight["atol"], tight["atol_fast"], tight["method"]
    )[0]
    return {
        "scenario": scenario,
        "hops": hops,
        "tolerances": t,
        "scipy_tolerances": s,
        "scipy_method": "RK45",
        "scipy_hops_per_s": hops / t_s,
        "core_hops_per_s": hops / t_r,
        "speedup_per_hop": t_s / t_r,
        "scipy_max_apex_deviation_m": max(abs(a - b) for a, b in zip(ys_s, ys_ref)),
        "core_max_apex_deviation_m": max(abs(a - b) for a, b in zip(ys_r, ys_ref)),
    }


def core_figures(seconds: float) -> dict[str, Any]:
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--release", "-p", "hopper_env", "--example", "perf_core", "--", str(seconds)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return result


def plot(points: list[dict[str, Any]], path: Path, scenario: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for th in THREADS:
        pts = [p for p in points if p["threads"] == th]
        ax.plot([p["num_envs"] for p in pts], [p["hops_per_s"] for p in pts], "o-", label=f"{th} thread(s)")
    ax.axhline(150_000, color="grey", ls="--", lw=1, label="target, 2 threads")
    ax.set_xscale("log", base=2)
    ax.set_xlabel("num_envs")
    ax.set_ylabel("hops/s")
    ax.set_title(f"native vector env, {scenario}, constant setting {SETTING} m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def ratio_cell(ratios: list[float]) -> str:
    if not ratios:
        return "-"
    return f"{float(np.median(ratios)):.2f} ({min(ratios):.2f}-{max(ratios):.2f})"


def markdown(r: dict[str, Any]) -> str:
    m = r["machine"]
    core = r["core"]["core"]
    lines = [
        "# Performance figures",
        "",
        "Written by `python -m research.perf`; targets and methods in docs/performance.md.",
        "",
        f"Measured {m['date_utc']} on {m['cpu']}, {m['cores']} cores, {m['platform']}; {m['rustc']}, "
        f"Python {m['python']}, numpy {m['numpy']}, gymnasium {m['gymnasium']}; hopper_env {m['hopper_env']} "
        f"at commit `{m['git_commit'][:12]}`{' (with uncommitted changes)' if m['git_dirty'] else ''}. "
        f"Load average at the start {', '.join(f'{v:.1f}' for v in m['load_average_at_start'])} "
        f"on {m['cores']} cores; every figure is the best of a few rounds, so other load shows as a lower "
        "figure, never a higher one.",
        "",
        f"Constant setting {r['setting_m']} m, default integrator ({DEFAULT_TOLS['method'].upper()}, rtol "
        f"{DEFAULT_TOLS['rtol']:g}, atol {DEFAULT_TOLS['atol']:g}, atol_fast {DEFAULT_TOLS['atol_fast']:g}).",
        "",
    ]
    mc = r["core"].get("method_comparison")
    if mc:
        prev = mc["previous_default"]
        pi = prev["integrator"]
        lines += [
            "## Against the previous integrator",
            "",
            f"{mc['scenario']}, alternating rounds ({mc['rounds']}), best of each:",
            "",
            "| integrator | µs per hop | hops/s |",
            "|---|---|---|",
            f"| previous default ({pi['method'].upper()}, rtol {pi['rtol']:g}, atol {pi['atol']:g}, atol_fast "
            f"{pi['atol_fast']:g}) | {prev['us_per_hop']:.1f} | {prev['hops_per_s']:,.0f} |",
            f"| default | {mc['default']['us_per_hop']:.1f} | {mc['default']['hops_per_s']:,.0f} |",
            "",
            f"The default is **{mc['speed_up']:.2f}x** the previous one, and more accurate (the sweep below).",
            "",
        ]
    lines += [
        "## Single environment",
        "",
        "| what | vertical | lateral_050 | target |",
        "|---|---|---|---|",
        f"| core (Rust, one thread), hops/s | {core['vertical']['hops_per_s']:,.0f} | "
        f"{core['lateral_050']['hops_per_s']:,.0f} | 100,000 (lateral_050) |",
        f"| core, µs per hop | {core['vertical']['us_per_hop']:.1f} | {core['lateral_050']['us_per_hop']:.1f} | 10 |",
        f"| integrator steps per hop | {core['vertical']['steps_per_hop']:.1f} | "
        f"{core['lateral_050']['steps_per_hop']:.1f} | |",
        f"| Rust env through the binding (`core.step`), hops/s | {r['binding']['vertical']:,.0f} | "
        f"{r['binding']['lateral_050']:,.0f} | |",
        f"| `gymnasium.make`, hops/s | {r['gym_make']['vertical']:,.0f} | "
        f"{r['gym_make']['lateral_050']:,.0f} | 30,000 |",
        f"| Python cost of a binding step (µs, by difference) | {r['python_overhead_us']['binding']['vertical']:.1f} | "
        f"{r['python_overhead_us']['binding']['lateral_050']:.1f} | |",
        f"| Python cost of a `gymnasium.make` step (µs, by difference) | "
        f"{r['python_overhead_us']['gym_make']['vertical']:.1f} | "
        f"{r['python_overhead_us']['gym_make']['lateral_050']:.1f} | 2 |",
        "",
        "The Python cost is the time per hop through the binding (or `gymnasium.make`) minus "
        "the core's time per hop measured in Rust: both run the same hops, so the difference "
        "is the conversion and wrapper work of one step, with the timing noise of both (on a "
        "loaded machine that noise is larger than the cost itself).",
        "",
        f"A `gymnasium.make` step on a zero-work core (the env's core replaced by a stand-in "
        f"that returns a recorded result, so only gymnasium's wrappers, the env's `step` and "
        f"the action parsing run): {r['zero_work_gym_make_step_us']:.2f} µs (target for the "
        "whole Python side: 2 µs). The binding's own conversion (observation array, info dict) "
        "is the rest of the by-difference figure.",
        "",
        f"## Native vector env ({r['vector_scenario']})",
        "",
        f"Each row times the 1-thread and the 2-thread vector env in alternate rounds, each round "
        f"{VECTOR_ROUND_HOPS:,} hops from a reset (at least two steps), so that both fly the same hops; the "
        "hops/s are the best round of each, `2 / 1` their ratio, and `per round` the median "
        "(and range) of the ratios of rounds run side by side in time.",
        "",
        "| num_envs | 1 thread, hops/s | 2 threads, hops/s | 2 / 1 | per round, median (range) | RSS per env, kB |",
        "|---|---|---|---|---|---|",
    ]
    for n in NUM_ENVS:
        one = next(p for p in r["vector"] if p["num_envs"] == n and p["threads"] == 1)
        two = next(p for p in r["vector"] if p["num_envs"] == n and p["threads"] == 2)
        lines.append(
            f"| {n} | {one['hops_per_s']:,.0f} | {two['hops_per_s']:,.0f} | "
            f"{two['hops_per_s'] / one['hops_per_s']:.2f} | {ratio_cell(two.get('ratio_per_round', []))} | "
            f"{one['rss_growth_per_env_bytes'] / 1024:.1f} |"
        )
    if "vector_cpu_steal_fraction" in r:
        lines += [
            "",
            f"CPU steal over these runs (/proc/stat: time the host ran something else while this "
            f"VM wanted its CPUs): {100 * r['vector_cpu_steal_fraction']:.1f} %.",
        ]
    snap = r["vector"][0]["snapshot_json_bytes"]
    rust_vec = r["core"].get("rust_vector_scaling")
    if rust_vec:
        lines += [
            "",
            "The same vector env in Rust alone (`perf_core`, no Python), and the machine's ceiling "
            "for it: two threads each stepping its own vector env of num_envs / 2 on one thread "
            "(no sharing, no synchronisation), against the 1-thread env. Both pairs in alternate "
            "rounds, each the same hops from a reset:",
            "",
            "| num_envs | 1 thread, hops/s | 2 threads, hops/s | 2 / 1 | per round | ceiling 2 / 1 "
            "| ceiling per round | share of ceiling |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for p in rust_vec:
            c = p["ceiling"]
            lines.append(
                f"| {p['num_envs']} | {p['one_thread_hops_per_s']:,.0f} | {p['two_threads_hops_per_s']:,.0f} | "
                f"{p['ratio_of_best']:.2f} | {ratio_cell(p['ratio_per_round'])} | {c['ratio_of_best']:.2f} | "
                f"{ratio_cell(c['ratio_per_round'])} | "
                f"{p['two_threads_hops_per_s'] / c['two_independent_hops_per_s']:.0%} |"
            )
    lb = r["core"].get("load_balance_64")
    if lb:
        lines += [
            "",
            f"What the spread of hop times costs a 2-thread step, free of the machine's noise "
            f"(`perf_core`, `load_balance_64`: the hops of {lb['num_envs']} envs timed one by one "
            f"on one thread over {lb['steps']:,} steps, the slower thread's time over half the "
            f"total): fixed halves, as the vector env stepped before, "
            f"+{100 * lb['fixed_halves_excess']:.1f} %; taking from either end until the threads "
            f"meet, as it does now, +{100 * lb['two_ended_excess']:.1f} %.",
        ]
    lines += [
        "",
        f"Target: 150,000 hops/s with 64 envs on 2 threads, 2 / 1 at least 1.9. RSS per env is the "
        f"resident-memory growth from building and resetting the vector env over num_envs (small "
        f"counts are dominated by allocator granularity); one serialised snapshot is {snap:,} bytes "
        "of JSON. Plot: `vector_scaling.png`.",
        "",
        "## Against the scipy reference",
        "",
        "| scenario | hops | scipy RK45, hops/s | core (binding), hops/s | speed-up per hop | "
        "scipy apex dev. from rtol 1e-11 | core apex dev. | target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in r["scipy"]:
        lines.append(
            f"| {s['scenario']} | {s['hops']} | {s['scipy_hops_per_s']:,.1f} | {s['core_hops_per_s']:,.0f} | "
            f"{s['speedup_per_hop']:,.0f}x | {s['scipy_max_apex_deviation_m']:.1e} m | "
            f"{s['core_max_apex_deviation_m']:.1e} m | 1,000x |"
        )
    lines += [
        "",
        f"The core at its default; scipy's RK45 at rtol {SCIPY_TOLS['rtol']:g}, atol {SCIPY_TOLS['atol']:g} "
        f"(atol_fast {SCIPY_TOLS['atol_fast']:g} on the fast components), where Dormand-Prince holds the "
        "accuracy constraint. The deviations show the accuracy of each against a core run with DOPRI5 at "
        "rtol 1e-11.",
        "",
        "## Accuracy against cost (core, lateral_050, 150 hops)",
        "",
        "Largest apex-height deviation of 150-hop runs (`vertical`: its 100) from the same run "
        "with DOPRI5 at rtol 1e-11 (atol 1e-12, atol_fast 1e-12); the constraint is 1e-7 m on all "
        "three. Steps and evaluations of the vector field per hop, and µs per hop (one short round "
        "each, so noisier than the tables above), on lateral_050.",
        "",
        "| method | rtol | atol | atol_fast | h_max | steps per hop | f evaluations per hop | µs per hop "
        "| vertical | lateral_050 | lateral_045 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in r["core"]["tolerance_sweep"]:
        i = s["integrator"]
        dev = s.get("max_apex_deviation_m_by_scenario", {"lateral_050": s["max_apex_deviation_m"]})
        devs = " | ".join(f"{dev[k]:.1e} m" if k in dev else "-" for k in ("vertical", "lateral_050", "lateral_045"))
        lines.append(
            f"| {s['method']} | {i['rtol']:.0e} | {i['atol']:.0e} | {i['atol_fast']:.0e} | "
            f"{1e3 * i.get('h_max', 0.02):g} ms | {s['steps_per_hop']:.1f} | "
            f"{s.get('f_evals_per_hop', float('nan')):.0f} | {s['us_per_hop']:.1f} | "
            f"{devs} |"
        )
    stiff = r["core"].get("stiff_plant")
    if stiff:
        lines += [
            "",
            "## A stiff plant (core)",
            "",
            "`vertical` with `plant.m_u = 1e-4, plant.k_p_len = 1e6, plant.k_d_len = 1e5` (inside the "
            "documented ranges), up to 20 hops at the constant setting; best of 5 repetitions "
            "(docs/integrator.md, Rodas5P in the core).",
            "",
            "| integrator | hops flown | steps per hop | f evaluations per hop | µs per hop | ended by |",
            "|---|---|---|---|---|---|",
        ]
        for row in stiff:
            run = row["run"]
            lines.append(
                f"| {json.dumps(row['integrator'])} | {run['hops']} | {run['steps_per_hop']:.1f} | "
                f"{run['f_evals_per_hop']:.0f} | {run['us_per_hop']:,.0f} | {run['failure'] or '-'} |"
            )
    methods = r.get("methods")
    if methods:
        lines += [
            "",
            f"## Other methods (scipy, same plant, first {methods['hops']} hops of {methods['scenario']})",
            "",
            "From `python -m research.methods` (`methods.json`): work per hop and the largest apex "
            "deviation from the core at rtol 1e-11; runs where scipy's stop handling chattered are left out. "
            "Discussion: docs/integrator.md, Alternatives measured.",
            "",
            "| method | rtol | steps | f evaluations | Jacobians | LU | max apex deviation |",
            "|---|---|---|---|---|---|---|",
        ]
        for m in methods["runs"]:
            if "failed" in m:
                continue
            lines.append(
                f"| {m['method']} | {m['rtol']:.0e} | {m['steps_per_hop']:.1f} | {m['nfev_per_hop']:.0f} | "
                f"{m['njev_per_hop']:.1f} | {m['nlu_per_hop']:.0f} | {m['max_apex_deviation_m']:.1e} m |"
            )
    lines.append("")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=1.0, help="length of one timed round")
    p.add_argument("--out", type=Path, default=Path("results/perf"))
    p.add_argument("--vector-scenario", default="lateral_050")
    p.add_argument("--scipy-hops", type=int, default=30)
    p.add_argument(
        "--markdown-only", action="store_true", help="rewrite perf.md from the existing perf.json, measure nothing"
    )
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    methods_path = args.out / "methods.json"
    methods = json.loads(methods_path.read_text()) if methods_path.exists() else None
    if args.markdown_only:
        r0: dict[str, Any] = json.loads((args.out / "perf.json").read_text())
        r0["methods"] = methods
        (args.out / "perf.md").write_text(markdown(r0))
        return
    r: dict[str, Any] = {"machine": machine(), "setting_m": SETTING}
    print("core (cargo run --release --example perf_core) ...", flush=True)
    r["core"] = core_figures(args.seconds / 2)
    scenarios = ("vertical", "lateral_050")
    print("binding and gymnasium.make ...", flush=True)
    r["binding"] = {s: binding_rate(s, args.seconds) for s in scenarios}
    r["gym_make"] = {s: gym_make_rate(s, args.seconds) for s in scenarios}
    core_us = {s: r["core"]["core"][s]["us_per_hop"] for s in scenarios}
    r["python_overhead_us"] = {k: {s: 1e6 / r[k][s] - core_us[s] for s in scenarios} for k in ("binding", "gym_make")}
    r["zero_work_gym_make_step_us"] = zero_work_step_us("lateral_050")
    print("vector env ...", flush=True)
    r["vector_scenario"] = args.vector_scenario
    steal0 = cpu_steal_ticks()
    r["vector"] = [p for n in NUM_ENVS for p in vector_pair(args.vector_scenario, n)]
    steal1 = cpu_steal_ticks()
    r["vector_cpu_steal_fraction"] = (steal1[0] - steal0[0]) / max(1, steal1[1] - steal0[1])
    print("scipy reference ...", flush=True)
    r["scipy"] = [scipy_side_by_side(s, args.scipy_hops) for s in ("lateral_050", "vertical")]
    r["machine"]["load_average_at_end"] = list(os.getloadavg())
    (args.out / "perf.json").write_text(json.dumps(r, indent=2) + "\n")
    r["methods"] = methods
    (args.out / "perf.md").write_text(markdown(r))
    plot(r["vector"], args.out / "vector_scaling.png", args.vector_scenario)
    print((args.out / "perf.md").read_text())


if __name__ == "__main__":
    main()
