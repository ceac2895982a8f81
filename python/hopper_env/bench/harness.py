"""Run scenarios x policies x seeds and score them (SPEC sec. 5).

The harness is independent of how a controller is written: a policy is anything
callable on the float32 observation that returns the leg setting in metres. Policies
that need the simulator itself (the oracle) declare ``needs_env = True`` and are
called as ``policy(obs, env=env)``.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np


class HarnessError(Exception):
    """A user-facing problem (unknown policy, bad scenario, bad threshold)."""


#: Per-hop CSV columns, in order.
CSV_COLUMNS = (
    "hop",
    "target_height",
    "apex_height",
    "error",
    "target_speed",
    "speed",
    "action",
    "action_applied",
    "l_td",
    "theta_td",
    "theta_lo",
    "t_stance",
    "failure",
)


def resolve_scenario(spec: str) -> tuple[str, str]:
    """(name, validated JSON text) of a builtin name or a path to a JSON file."""
    from hopper_env.scenarios import scenario_json

    try:
        text = scenario_json(spec)
    except (ValueError, TypeError, OSError) as e:
        raise HarnessError(f"scenario '{spec}': {e}") from None
    return str(json.loads(text)["name"]), text


def resolve_policy(spec: str) -> Callable[..., float]:
    """A baseline name, or ``module:attribute`` naming a callable (or a class to
    instantiate with no arguments)."""
    from hopper_env import baselines

    if ":" not in spec:
        if spec not in baselines.NAMES:
            raise HarnessError(
                f"unknown policy '{spec}'; baselines: {', '.join(baselines.NAMES)}, "
                "or give module:callable"
            )
        return baselines.make(spec)
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as e:  # any import-time failure is the user's module's
        raise HarnessError(f"cannot import module '{module_name}': {type(e).__name__}: {e}") from None
    target: Any = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise HarnessError(f"module '{module_name}' has no attribute '{attr}'")
        target = getattr(target, part)
    if isinstance(target, type):
        try:
            target = target()
        except Exception as e:
            raise HarnessError(f"cannot instantiate {spec}: {type(e).__name__}: {e}") from None
    if not callable(target):
        raise HarnessError(f"{spec} is not callable")
    return target


@dataclasses.dataclass
class RunResult:
    scenario: str
    scenario_hash: str
    policy: str
    seed: int
    rows: list[dict[str, Any]]
    skip_hops: int
    metrics: dict[str, Any]


def run_episode(scenario_spec: str, policy_spec: str, seed: int) -> RunResult:
    """One episode of one policy on one scenario."""
    from hopper_env import PneumaticHopperEnv, _core

    name, text = resolve_scenario(scenario_spec)
    policy = resolve_policy(policy_spec)
    env = PneumaticHopperEnv(scenario=json.loads(text))
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    needs_env = bool(getattr(policy, "needs_env", False))
    rows: list[dict[str, Any]] = []
    hop = 0
    while True:
        try:
            action = float(policy(obs, env=env.unwrapped) if needs_env else policy(obs))
        except HarnessError:
            raise
        except Exception as e:
            raise HarnessError(f"policy {policy_spec} failed at hop {hop}: {type(e).__name__}: {e}") from None
        if not math.isfinite(action):
            raise HarnessError(f"policy {policy_spec} returned a non-finite setting {action} at hop {hop}")
        obs, _reward, terminated, truncated, info = env.step(action)
        rows.append(
            {
                "hop": hop + 1,
                "target_height": info["target_height"],
                "apex_height": info["apex_height"],
                "error": info["error"],
                "target_speed": info["target_speed"],
                "speed": info["speed"],
                "action": action,
                "action_applied": info["action_applied"],
                "l_td": info["l_td"],
                "theta_td": info["theta_td"],
                "theta_lo": info["theta_lo"],
                "t_stance": info["t_stance"],
                "failure": info.get("failure") or "",
            }
        )
        hop += 1
        if terminated or truncated:
            break
    skip = int(json.loads(text).get("skip_hops", 0))
    metrics = compute_metrics(rows, skip, total_hops=len(env.unwrapped.targets))
    env.close()
    return RunResult(name, _core.scenario_hash(text), policy_spec, seed, rows, skip, metrics)


def _settle_hops(rows: Sequence[dict[str, Any]], band: float = 0.01, hold: int = 3) -> list[int | None]:
    """Hops after each target change until |error| < band for `hold` hops in a row."""
    out: list[int | None] = []
    targets = [r["target_height"] for r in rows]
    changes = [i for i in range(1, len(rows)) if abs(targets[i] - targets[i - 1]) > 1e-9]
    for c in changes:
        end = next((j for j in changes if j > c), len(rows))
        settled = None
        run = 0
        for j in range(c, end):
            e = rows[j]["error"]
            if isinstance(e, float) and math.isfinite(e) and abs(e) < band:
                run += 1
                if run >= hold:
                    settled = j - hold + 1 - c + 1
                    break
            else:
                run = 0
        out.append(settled)
    return out


def compute_metrics(rows: Sequence[dict[str, Any]], skip: int, total_hops: int) -> dict[str, Any]:
    """SPEC sec. 5 metrics over the hops after the first `skip`."""
    fell = any(r["failure"] for r in rows)
    scored = [r for r in rows[skip:] if not r["failure"]]
    err = np.array([r["error"] for r in scored], dtype=float)
    tgt = np.array([r["target_height"] for r in scored], dtype=float)
    spd = np.array([r["speed"] - r["target_speed"] for r in scored], dtype=float)
    nan = float("nan")
    m: dict[str, Any] = {
        "hops": len(rows),
        "hops_scored": int(err.size),
        "completed": (not fell) and len(rows) == total_hops,
        "falls": int(fell),
        "failure": next((r["failure"] for r in rows if r["failure"]), None),
        "mean_abs_error_cm": float(np.mean(np.abs(err)) * 100) if err.size else nan,
        "mean_rel_error_pct": float(np.mean(np.abs(err) / tgt) * 100) if err.size else nan,
        "rms_error_cm": float(np.sqrt(np.mean(err**2)) * 100) if err.size else nan,
        "max_abs_error_cm": float(np.max(np.abs(err)) * 100) if err.size else nan,
        "mean_abs_speed_error_mps": float(np.mean(np.abs(spd))) if spd.size else nan,
        "settle_hops": _settle_hops(rows),
    }
    return m


def git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write to a temporary file beside `path`, then rename over it: an interrupted
    run never leaves a half-written file and never damages the previous one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def rows_to_csv(rows: Iterable[dict[str, Any]]) -> str:
    lines = [",".join(CSV_COLUMNS)]
    for r in rows:
        cells = []
        for c in CSV_COLUMNS:
            v = r[c]
            cells.append(repr(float(v)) if isinstance(v, float) else str(v))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def summary_record(res: RunResult) -> dict[str, Any]:
    from hopper_env import __version__

    return {
        "package_version": __version__,
        "git_commit": git_commit(),
        "scenario": res.scenario,
        "scenario_hash": res.scenario_hash,
        "policy": res.policy,
        "seed": res.seed,
        "skip_hops": res.skip_hops,
        "metrics": res.metrics,
    }


def _job(args: tuple[str, str, int]) -> RunResult:
    return run_episode(*args)


def run_many(jobs: Sequence[tuple[str, str, int]], workers: int | None = None, progress: bool = True) -> list[RunResult]:
    """Runs the jobs across processes (one per core by default), in job order."""
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    bar = _progress(len(jobs), progress)
    results: list[RunResult] = []
    if workers <= 1 or len(jobs) <= 1:
        for j in jobs:
            results.append(_job(j))
            bar(1)
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap(_job, jobs):
                results.append(r)
                bar(1)
    bar(0, close=True)
    return results


def _progress(total: int, enabled: bool) -> Callable[..., None]:
    if not enabled or total < 2:
        return lambda n, close=False: None
    try:
        from tqdm import tqdm
    except ImportError:
        return lambda n, close=False: None
    bar = tqdm(total=total, unit="run", leave=False)

    def update(n: int, close: bool = False) -> None:
        if n:
            bar.update(n)
        if close:
            bar.close()

    return update
