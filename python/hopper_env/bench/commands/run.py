"""``hopper-bench run``: one scenario with one policy over seeds (docs/harness.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopper_env.bench import referee
from hopper_env.bench.commands.common import check_out, preflight, warn_clipped
from hopper_env.bench.engine import run_many
from hopper_env.bench.escape import printable
from hopper_env.bench.output import locked, write_results
from hopper_env.bench.reports import fmt, metrics_table
from hopper_env.scenarios import resolve_scenario


def main(args: argparse.Namespace) -> int:
    try:
        return _main(args)
    finally:
        referee.close_early()


def _main(args: argparse.Namespace) -> int:
    if args.engine == "local":
        # A user policy's contestant, forked before this process reads any scenario.
        referee.start_early(args.policy)
    resolve_scenario(args.scenario)
    preflight(args.policy, args.action_mode, timeout_s=args.timeout_s)
    jobs = [(args.scenario, args.policy, s) for s in args.seeds]
    out = Path(args.out)
    with locked(out, check_out):
        results = run_many(
            jobs,
            workers=args.workers,
            progress=not args.quiet,
            timeout_s=args.timeout_s,
            action_mode=args.action_mode,
            model_knows_plant=args.model_knows_plant,
            engine=args.engine,
            address=args.address,
        )
        write_results(results, out, extra={"table.md": metrics_table(results)}, check=check_out)
    for r in results:
        m = r.metrics
        print(
            f"{printable(r.scenario)} {printable(r.policy)} seed {r.seed}: "
            f"tracking score {fmt(m['tracking_score_cm'])} cm, "
            f"mean abs {fmt(m['mean_abs_error_cm'])} cm, "
            f"rel {fmt(m['mean_rel_error_pct'])} %, max {fmt(m['max_abs_error_cm'])} cm, falls {m['falls']}, "
            f"clipped {m['clipped_actions']}"
        )
    warn_clipped(results)
    print(f"wrote {printable(str(out))}")
    return 0
