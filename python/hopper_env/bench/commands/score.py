"""``hopper-bench score``: the CI gate. The fixed gate (``--max-abs-error-cm``) and/or
the baseline gate (``--baseline``): with both, both must pass (docs/ci.md)."""

from __future__ import annotations

import argparse
import contextlib
import math
from pathlib import Path
from typing import Any

from hopper_env.bench import compare, referee, reports
from hopper_env.bench.commands.common import check_score_out, preflight, warn_clipped
from hopper_env.bench.engine import run_many
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.escape import printable
from hopper_env.bench.output import locked, publish, summary_json, summary_record
from hopper_env.bench.reports import fmt
from hopper_env.scenarios import resolve_scenario


def main(args: argparse.Namespace) -> int:
    try:
        return _main(args)
    finally:
        referee.close_early()


def _main(args: argparse.Namespace) -> int:
    limit = args.max_abs_error_cm
    if limit is None and args.baseline is None:
        raise HarnessError("score needs --max-abs-error-cm, --baseline or both")
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise HarnessError(f"--max-abs-error-cm must be a positive number, got {limit}")
    compare.check_settings(args.tol_abs_cm, args.tol_rel, args.alpha)
    # A user policy's contestant, forked before this process reads any scenario.
    referee.start_early(args.policy)
    preflight(args.policy, args.action_mode, timeout_s=args.timeout_s)
    base = None
    if args.baseline is not None:
        base = compare.select_policy(compare.load_run(args.baseline), args.baseline_policy, "--baseline-policy")
        plan = compare.plan_score(base, args.scenario, args.seeds)
    else:
        if not args.scenario:
            raise HarnessError("score needs --scenario (or --baseline to take the baseline's scenarios)")
        plan = [(sc, s) for sc in args.scenario for s in (args.seeds or [0])]
    for sc in dict.fromkeys(sc for sc, _ in plan):
        resolve_scenario(sc)
    jobs = [(sc, args.policy, s) for sc, s in plan]
    with contextlib.ExitStack() as stack:
        if args.out:
            # Locked and checked before any episode, as every writer (docs/harness.md, Output files).
            stack.enter_context(locked(Path(args.out), check_score_out))
        return _score(args, jobs, base)


def _score(args: argparse.Namespace, jobs: list[tuple[str, str, int]], base: Any) -> int:
    results = run_many(
        jobs,
        workers=args.workers,
        progress=False,
        timeout_s=args.timeout_s,
        action_mode=args.action_mode,
        model_knows_plant=args.model_knows_plant,
    )
    warn_clipped(results)
    for r in results:
        # A fall inside the skipped hops is a failed gate (exit 1), not a usage error.
        if r.metrics["hops_scored"] == 0 and not r.metrics["falls"]:
            raise HarnessError(
                f"nothing scored for {args.policy} on {r.scenario} seed {r.seed}: {r.metrics['not_scored']}"
            )
    records = [summary_record(r) for r in results]
    if args.out:
        publish(Path(args.out), {"summary.json": summary_json(records)}, check_score_out)
    return _gate(args, results, records, base)


def _gate(args: argparse.Namespace, results: list[Any], records: list[dict[str, Any]], base: Any) -> int:
    """Prints each gate's lines, writes the reports; 0 when every case passes, else 1."""
    limit = args.max_abs_error_cm
    lines: list[str] = []
    cases: list[reports.Case] = []
    label = reports.policy_label({"policy": args.policy, "privileged": any(r.privileged for r in results)})
    comp = None
    if limit is not None:
        for sc in dict.fromkeys(r.scenario for r in results):
            rs = [r for r in results if r.scenario == sc]
            # None when a fall came before the scored hops: the worst error there is.
            worst = max(math.inf if (e := r.metrics["mean_abs_error_cm"]) is None else e for r in rs)
            falls = sum(r.metrics["falls"] for r in rs)
            ok = falls == 0 and math.isfinite(worst) and worst <= limit
            lines.append(
                f"{'PASS' if ok else 'FAIL'}: {printable(label)} on {printable(sc)} "
                f"seeds {','.join(str(r.seed) for r in rs)}: "
                f"mean abs error {fmt(worst)} cm (limit {limit} cm), falls {falls}"
            )
        cases += reports.threshold_cases(records, limit)
    if base is not None:
        current = compare.Run(f"{args.policy} (this run)", records)
        comp = compare.compare_runs(base, current, args.tol_abs_cm, args.tol_rel, args.alpha, require_all_current=True)
        lines += [s.line() for s in comp.scenarios] + [comp.summary_line()]
        cases += reports.comparison_cases(comp)
    cases = reports.merge_cases(cases)
    for ln in lines:
        print(ln)
    title = f"hopper-bench score {label}"
    reports.write_reports("score", title, cases, lines, comp, args.junit, args.json, args.github)
    return 0 if all(c.ok for c in cases) else 1
