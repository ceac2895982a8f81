"""``hopper-bench compare``: run B against run A on the tracking score (docs/ci.md,
Comparing runs); exit 1 when B is worse."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopper_env.bench import compare, reports
from hopper_env.bench.escape import printable
from hopper_env.bench.extras import missing
from hopper_env.bench.output import atomic_write


def main(args: argparse.Namespace) -> int:
    # Without --policy-a/-b, runs holding several policies pair by policy too.
    base, cur = compare.load_run(args.a), compare.load_run(args.b)
    if args.policy_a:
        base = compare.select_policy(base, args.policy_a, "--policy-a")
    if args.policy_b:
        cur = compare.select_policy(cur, args.policy_b, "--policy-b")
    comp = compare.compare_runs(base, cur, args.tol_abs_cm, args.tol_rel, args.alpha)
    lines = [s.line() for s in comp.scenarios] + [comp.summary_line()]
    for ln in lines:
        print(ln)
    for u in comp.unpaired:
        print(f"not compared: {printable(u)}")
    cases = reports.comparison_cases(comp)
    title = f"hopper-bench compare {args.a} {args.b}"
    reports.write_reports("compare", title, cases, lines, comp, args.junit, args.json, args.github)
    if args.out:
        out = Path(args.out)
        atomic_write(out / "comparison.md", reports.markdown(title, lines, cases, comp))
        atomic_write(out / "comparison.json", reports.report_json("compare", cases, lines, comp))
        try:
            atomic_write(out / "comparison.png", reports.comparison_png(comp))
        except ImportError:
            raise missing("compare --out draws a PNG and needs matplotlib", "plot") from None
        print(f"wrote {printable(str(out))}: comparison.md, comparison.json, comparison.png")
    return 0 if comp.ok else 1
