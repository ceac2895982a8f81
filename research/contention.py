"""Hops per second of the single and the native vector environment, idle and with one
core held by a competing busy process (docs/performance.md, Vector environment).

    python -m research.contention [--scenario lateral_050] [--seconds 1.0] [--repeats 3] [--out results/perf]

The single environment goes through ``gymnasium.make``; the vector environment through
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` at N in
{1, 8, 64, 512} with ``num_threads=1`` and the default (None), stepped with a constant
setting for `seconds` each; the best of `repeats` is kept. Each repeat runs every
configuration idle, then every one with the busy process, a Python loop the benchmark
starts and kills within the repeat. Writes contention.json and contention.md into --out,
with the machine's load average before and after, and whether the targets of issue 36
are met.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hopper_env

NUM_ENVS = (1, 8, 64, 512)
BUSY_RATIO = 0.95  # default threads against one thread, one core busy, every N
IDLE_RATIO = 1.8  # default threads against one thread, idle, N >= 64


def single_rate(scenario: str, setting: float, seconds: float) -> float:
    env = gym.make(hopper_env.ENV_ID, scenario=scenario)
    action = np.array([setting], dtype=np.float32)
    env.reset(seed=0)
    hops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(action)
            hops += 1
            if terminated or truncated:
                env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return hops / elapsed


def vector_rate(scenario: str, setting: float, seconds: float, num_envs: int, num_threads: int | None) -> float:
    envs = gym.make_vec(
        hopper_env.ENV_ID,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        num_threads=num_threads,
    )
    actions = np.full((num_envs, 1), setting, dtype=np.float32)
    envs.reset(seed=0)
    envs.step(actions)  # starts the worker threads
    hops = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        _, _, _, _, info = envs.step(actions)
        hops += int(info["_hop"].sum())  # autoreset steps are not hops
    elapsed = time.perf_counter() - start
    envs.close()
    return hops / elapsed


def _configs() -> list[tuple[str, int, int | None]]:
    out: list[tuple[str, int, int | None]] = [("single", 1, None)]
    for n in NUM_ENVS:
        out += [("vector", n, 1), ("vector", n, None)]
    return out


def _measure_once(args: argparse.Namespace, rates: dict[tuple[str, int, int | None], list[float]]) -> None:
    for c in _configs():
        kind, n, threads = c
        if kind == "single":
            rates[c].append(single_rate(args.scenario, args.setting, args.seconds))
        else:
            rates[c].append(vector_rate(args.scenario, args.setting, args.seconds, n, threads))


def _measure(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Each repeat runs every configuration idle, then with the busy process, so that a
    drift of the machine's other load falls on both."""
    loads = ("idle", "one core busy")
    rates: dict[str, dict[tuple[str, int, int | None], list[float]]] = {
        load: {c: [] for c in _configs()} for load in loads
    }
    for _ in range(args.repeats):
        _measure_once(args, rates["idle"])
        busy = _busy()
        try:
            time.sleep(0.5)
            _measure_once(args, rates["one core busy"])
        finally:
            busy.kill()
            busy.wait()
    return [
        {"load": load, "env": kind, "num_envs": n, "num_threads": threads, "hops_per_s": max(r), "every_run": r}
        for load in loads
        for (kind, n, threads), r in rates[load].items()
    ]


def _busy() -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="lateral_050")
    ap.add_argument("--setting", type=float, default=0.27, help="constant leg setting, m")
    ap.add_argument("--seconds", type=float, default=1.0, help="duration of each measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="results/perf")
    args = ap.parse_args()
    probe = gym.make_vec(hopper_env.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", scenario=args.scenario)
    default_threads = int(probe.unwrapped._core.num_threads)  # type: ignore[attr-defined]
    probe.close()
    load_before = os.getloadavg()
    rows = _measure(args)
    load_after = os.getloadavg()

    def rate(load: str, kind: str, n: int, threads: int | None) -> float:
        return float(
            next(
                r["hops_per_s"]
                for r in rows
                if (r["load"], r["env"], r["num_envs"], r["num_threads"]) == (load, kind, n, threads)
            )
        )

    checks: list[dict[str, Any]] = []
    for n in NUM_ENVS:
        ratio = rate("one core busy", "vector", n, None) / rate("one core busy", "vector", n, 1)
        checks.append({"load": "one core busy", "num_envs": n, "ratio": ratio, "target": BUSY_RATIO})
    for n in NUM_ENVS:
        if n >= 64:
            ratio = rate("idle", "vector", n, None) / rate("idle", "vector", n, 1)
            checks.append({"load": "idle", "num_envs": n, "ratio": ratio, "target": IDLE_RATIO})
    for c in checks:
        c["met"] = c["ratio"] >= c["target"]
    command = "python -m research.contention" + "".join(
        f" --{k} {v}" for k, v in (("scenario", args.scenario), ("seconds", args.seconds), ("repeats", args.repeats))
    )
    doc = {
        "benchmark": "research/contention.py",
        "command": command,
        "scenario": args.scenario,
        "setting_m": args.setting,
        "seconds": args.seconds,
        "repeats": args.repeats,
        "cpu_count": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)),
        "default_threads": default_threads,
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "versions": {
            "hopper_env": metadata.version("hopper_env"),
            "python": platform.python_version(),
            "gymnasium": gym.__version__,
        },
        "rows": rows,
        "targets": checks,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "contention.json").write_text(json.dumps(doc, indent=2) + "\n")
    lines = [
        "# Contention: the vector environment on a shared machine",
        "",
        f"`{command}` (docs/performance.md, Vector environment): `{args.scenario}` with a constant "
        f"setting of {args.setting} m, each configuration stepped for {args.seconds} s, best of "
        f"{args.repeats}; each repeat runs every configuration idle, then with the busy process. "
        "The single environment "
        "goes through `gymnasium.make`, the vector environment through `gymnasium.make_vec(..., "
        'vectorization_mode="vector_entry_point")`; autoreset steps count no hop. "One core busy": '
        "a Python busy loop the benchmark starts and kills, unpinned.",
        "",
        f"Machine: {os.cpu_count()} cores, {doc['usable_cores']} usable by this process, default "
        f"threads {default_threads}; load average {load_before[0]:.2f} before and {load_after[0]:.2f} "
        "after the run (1-minute, the run's own load and busy process included"
        + ("; above 1 before it, so other processes held part of the cores)." if load_before[0] > 1.0 else ")."),
        "",
        "| load | env | N | threads | hops/s, best | every run |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        threads = "default" if r["num_threads"] is None else str(r["num_threads"])
        if r["env"] == "single":
            threads = "–"
        lines.append(
            f"| {r['load']} | {r['env']} | {r['num_envs']} | {threads} | {r['hops_per_s']:,.0f} "
            f"| {', '.join(f'{x:,.0f}' for x in r['every_run'])} |"
        )
    lines += [
        "",
        "## Targets (issue 36)",
        "",
        f"Default threads against one thread: at least {BUSY_RATIO}x at every N with one core busy, "
        f"at least {IDLE_RATIO}x at N >= 64 idle.",
        "",
        "| load | N | default / one thread | target | met |",
        "|---|---|---|---|---|",
    ]
    for c in checks:
        lines.append(
            f"| {c['load']} | {c['num_envs']} | {c['ratio']:.2f} | >= {c['target']} | {'yes' if c['met'] else 'no'} |"
        )
    (out / "contention.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
