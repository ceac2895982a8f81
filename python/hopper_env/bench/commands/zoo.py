"""``hopper-bench zoo``: every hyperparameter file x training seeds, trained locally or
as Ray tasks, then ``zoo.md`` / ``.json`` / ``.png`` (bench/zoo.py; docs/harness.md, Zoo)."""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hopper_env.bench import leaderboard as lb
from hopper_env.bench import zoo
from hopper_env.bench.commands.common import preflight
from hopper_env.bench.commands.train import hyperparameters
from hopper_env.bench.engine import run_many
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.extras import require, require_rl
from hopper_env.bench.output import adopt, locked, strict_json, write_listed
from hopper_env.bench.seeds import seeds_text


def main(args: argparse.Namespace) -> int:
    require_rl("zoo")
    require("zoo's report needs scipy and matplotlib", "ci", "matplotlib", "scipy")
    overrides: dict[str, Any] = {
        k: v
        for k, v in {
            "timesteps": args.timesteps,
            "n_envs": args.n_envs,
            "scenarios": args.scenario,
            "eval_every": args.eval_every,
        }.items()
        if v is not None
    }
    if args.eval_seeds is not None:
        overrides["eval_seeds"] = list(args.eval_seeds)
    hyper = hyperparameters(args.hyper or [])
    runs = zoo.plan(zoo.config_paths(args.config), args.seeds, overrides, hyper)
    out = Path(args.out)
    # Locked and checked before any run trains, as every writer (docs/harness.md, Output files).
    with locked(out, zoo.OWNER):
        adopt(out, zoo.FAMILY)
        return _zoo(args, runs, out)


def _zoo(args: argparse.Namespace, runs: list[zoo.Run], out: Path) -> int:
    todo = [r for r in runs if not (args.resume and zoo.finished(r, out))]
    skipped = len(runs) - len(todo)
    if skipped:
        print(f"zoo: {skipped} of {len(runs)} runs already finished in {out} (--resume), skipped")
    if not args.report_only:
        done = [0]

        def report(run: zoo.Run, elapsed: float) -> None:
            done[0] += 1
            print(f"zoo: [{done[0]}/{len(todo)}] {run.label()} done ({elapsed:.0f} s)", flush=True)

        zoo.execute(todo, out, args.engine, args.workers, args.address, report)
    missing = [r.label() for r in runs if not zoo.finished(r, out)]
    if missing:
        raise HarnessError(f"--report-only: {len(missing)} runs are not finished in {out}: {', '.join(missing[:3])}")
    _report(args, runs, out)
    return 0


def _report(args: argparse.Namespace, runs: list[zoo.Run], out: Path) -> None:
    """Scores every kept actor and both anchors on the held-out seeds, writes the report."""
    from hopper_env import _core
    from hopper_env.bench.provenance import git_commit, package_version

    specs = [f"learned:{(r.directory(out) / 'actor.npz').as_posix()}" for r in runs]
    anchors = [lb.NORMALIZED_ZERO, lb.NORMALIZED_ONE]
    all_specs = anchors + specs
    policies = [preflight(s, timeout_s=getattr(args, "timeout_s", None)) for s in all_specs]
    lb.check_seeds(args.score_seeds, policies, all_specs)
    from hopper_env.scenarios import resolve_scenario

    given = list(dict.fromkeys(args.score_scenario or lb.SCENARIOS))
    resolved = [resolve_scenario(sc) for sc in given]
    scenarios = [name for name, _ in resolved]  # results are keyed by the scenario's name
    # As the leaderboard's protocol: a scenario that draws nothing from its seed is scored once.
    per_sc = {sc: lb.scored_seeds(text, args.score_seeds) for sc, (_, text) in zip(given, resolved)}
    jobs = [(sc, spec, s) for spec in all_specs for sc in given for s in per_sc[sc]]
    results = run_many(jobs, workers=args.workers, progress=not args.quiet, engine=args.engine, address=args.address)
    per = zoo.held_out_scores(results, scenarios)
    held_out = {r.label(): per[spec] for r, spec in zip(runs, specs)}
    # Sample efficiency's reference: the upper anchor on the curves' own evaluation seeds.
    reference: dict[tuple[int, ...], float] = {}
    for seeds in dict.fromkeys(zoo.eval_seeds_of(r, out) for r in runs):
        ref_jobs = [(zoo.EFFICIENCY_SCENARIO, lb.NORMALIZED_ONE, s) for s in seeds]
        rs = run_many(ref_jobs, workers=args.workers, progress=False, engine=args.engine, address=args.address)
        reference[seeds] = float(np.mean([r.metrics["tracking_score_cm"] for r in rs]))
    doc = zoo.summarize(runs, out, held_out, {a: per[a] for a in anchors}, reference)
    meta = {
        "command": command_line(args),
        "train_seeds": list(args.seeds),
        "eval_seeds": list(args.score_seeds),
        "package_version": package_version(),
        "plant_version": _core.PLANT_VERSION,
        "git_commit": git_commit(),
        "machine": f"{os.cpu_count()} cores, {platform.machine()}, Python {sys.version.split()[0]}",
    }
    full = {"format": "hopper_env.zoo/1", **meta, **doc}
    write_listed(out, zoo.FAMILY, "zoo.json", json.dumps(strict_json(full), indent=2, allow_nan=False) + "\n")
    write_listed(out, zoo.FAMILY, "zoo.md", zoo.markdown(doc, meta))
    write_listed(out, zoo.FAMILY, "zoo.png", zoo.figure(doc))
    for name, c in sorted(doc["configs"].items(), key=lambda kv: kv[1]["overall_score_cm"]["mean"] or 1e9):
        print(f"{name}: normalized {c['normalized_mean']['mean']}, overall {c['overall_score_cm']['mean']:.4f} cm")
    print(f"wrote {out}: {', '.join(zoo.FILES)} and {len(runs)} run directories")


def command_line(args: argparse.Namespace) -> str:
    parts = ["hopper-bench zoo"] + [f"--config {c}" for c in args.config or ()]
    if list(args.seeds) != list(zoo.DEFAULT_SEEDS):
        parts.append(f"--seeds {seeds_text(args.seeds)}")
    for flag, v in (("--timesteps", args.timesteps), ("--n-envs", args.n_envs), ("--eval-every", args.eval_every)):
        if v is not None:
            parts.append(f"{flag} {v}")
    parts += [f"--scenario {s}" for s in args.scenario or ()]
    if args.eval_seeds is not None:
        parts.append(f"--eval-seeds {seeds_text(args.eval_seeds)}")
    parts += [f"--hyper {h}" for h in args.hyper or ()]
    parts += [f"--score-scenario {s}" for s in args.score_scenario or ()]
    parts.append(f"--out {args.out}")
    return " ".join(parts)
