"""``hopper-bench``: run, reproduce and score height controllers.

Exit codes: 0 success (or a passing score), 1 a failing score, 2 a usage or input
error (printed as one line, never a traceback): a bad argument, scenario or policy, a
policy that fails in any way or runs past ``--timeout-s``, a run with nothing scored in
``score``, an ``--out`` another writer holds; 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hopper_env.bench.engine import run_many
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import locked, write_results
from hopper_env.bench.paper import PLOT_TITLES, REPRODUCE_SCENARIOS
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.report import fmt, metrics_table, table_iv
from hopper_env.bench.scenario import resolve_scenario

#: Per-episode time limit of ``score`` (s): far beyond any scenario's run time (a few
#: seconds), so that only a hanging policy meets it.
SCORE_TIMEOUT_S = 600.0


def _parse_seeds(text: str) -> list[int]:
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part[1:]:
            a, b = part.split("-", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(part)
            seeds.extend(range(lo, hi + 1))
        else:
            seeds.append(int(part))
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(text)
    return seeds


def cmd_run(args: argparse.Namespace) -> int:
    seeds = args.seeds
    resolve_scenario(args.scenario)
    resolve_policy(args.policy)
    jobs = [(args.scenario, args.policy, s) for s in seeds]
    out = Path(args.out)
    with locked(out):
        results = run_many(jobs, workers=args.workers, progress=not args.quiet, timeout_s=args.timeout_s)
        write_results(results, out, extra={"table.md": metrics_table(results)})
    for r in results:
        m = r.metrics
        print(
            f"{r.scenario} {r.policy} seed {r.seed}: mean abs {fmt(m['mean_abs_error_cm'])} cm, "
            f"rel {fmt(m['mean_rel_error_pct'])} %, max {fmt(m['max_abs_error_cm'])} cm, falls {m['falls']}"
        )
    print(f"wrote {out}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from hopper_env import baselines
    from hopper_env.bench import plots

    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise HarnessError("reproduce draws PNG plots and needs matplotlib: pip install 'hopper_env[plot]'") from None
    out = Path(args.out)
    policies = list(baselines.NAMES)
    jobs = [(sc, pol, 0) for sc in REPRODUCE_SCENARIOS for pol in policies]
    with locked(out):
        results = run_many(jobs, workers=args.workers, progress=not args.quiet)
        extra: dict[str, str | bytes] = {"table_iv.md": table_iv(results)}
        for sc in REPRODUCE_SCENARIOS:
            runs = [r for r in results if r.scenario == sc]
            extra[f"{sc}.png"] = plots.apex_plot(runs, title=PLOT_TITLES[sc])
        write_results(results, out, extra=extra)
    print(f"wrote {out}: table_iv.md, summary.json, csv/, " + ", ".join(f"{s}.png" for s in REPRODUCE_SCENARIOS))
    return 0


def cmd_score(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.max_abs_error_cm) and args.max_abs_error_cm > 0):
        raise HarnessError(f"--max-abs-error-cm must be a positive number, got {args.max_abs_error_cm}")
    resolve_scenario(args.scenario)
    resolve_policy(args.policy)
    jobs = [(args.scenario, args.policy, s) for s in args.seeds]
    results = run_many(jobs, workers=args.workers, progress=False, timeout_s=args.timeout_s)
    for r in results:
        if r.metrics["hops_scored"] == 0:
            raise HarnessError(
                f"nothing scored for {args.policy} on {args.scenario} seed {r.seed}: {r.metrics['not_scored']}"
            )
    worst = max(r.metrics["mean_abs_error_cm"] for r in results)
    falls = sum(r.metrics["falls"] for r in results)
    ok = falls == 0 and math.isfinite(worst) and worst <= args.max_abs_error_cm
    print(
        f"{'PASS' if ok else 'FAIL'}: {args.policy} on {args.scenario} seeds {','.join(map(str, args.seeds))}: "
        f"mean abs error {fmt(worst)} cm (limit {args.max_abs_error_cm} cm), falls {falls}"
    )
    return 0 if ok else 1


class _OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line and exit code 2."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog="hopper-bench", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def seeds(text: str) -> list[int]:
        try:
            return _parse_seeds(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"seeds must be non-negative integers like 0,1,2 or 0-9, got '{text}'"
            ) from None

    def timeout(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got '{text}'")
        return value

    r = sub.add_parser("run", help="run one scenario with one policy over seeds")
    r.add_argument("--scenario", required=True, help="builtin name or path to a JSON file")
    r.add_argument("--policy", required=True, help="baseline name or module:callable")
    r.add_argument("--seeds", type=seeds, default=[0], help="e.g. 0,1,2 or 0-9 (default 0)")
    r.add_argument("--out", default="results/run", help="output directory")
    r.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--timeout-s", type=timeout, default=None, help="end an episode after this many seconds (default: off)"
    )
    r.set_defaults(func=cmd_run)

    rp = sub.add_parser("reproduce", help="the paper's experiments into results/paper/")
    rp.add_argument("--out", default="results/paper")
    rp.add_argument("--workers", type=int, default=None)
    rp.add_argument("--quiet", action="store_true")
    rp.set_defaults(func=cmd_reproduce)

    s = sub.add_parser("score", help="exit 1 when the policy's mean abs error exceeds a limit or it falls")
    s.add_argument("--scenario", required=True)
    s.add_argument("--policy", required=True)
    s.add_argument("--max-abs-error-cm", type=float, required=True)
    s.add_argument("--seeds", type=seeds, default=[0])
    s.add_argument("--workers", type=int, default=None)
    s.add_argument(
        "--timeout-s",
        type=timeout,
        default=SCORE_TIMEOUT_S,
        help=f"end an episode after this many seconds, a usage error (default {SCORE_TIMEOUT_S:g})",
    )
    s.set_defaults(func=cmd_score)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HarnessError as e:
        print(f"hopper-bench: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError) as e:
        print(f"hopper-bench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hopper-bench: interrupted; earlier results are intact", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
