"""``hopper-bench``: run, sweep, reproduce, score, tune, leaderboard, train, zoo and compare.

Declares the commands and their flags, and dispatches to ``main(args)`` of ``bench/commands/<command>.py``.

Exit codes: 0 success (or a passing score), 1 a failing score, 2 a usage or input
error (printed as one line, never a traceback): a bad argument, scenario or policy, a
policy that fails in any way or runs past ``--timeout-s``, a run with nothing scored in
``score`` without a fall (a fall fails the gate), an ``--out`` another writer holds; 130
on Ctrl-C.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import Any

from hopper_env.bench.commands import flags
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.escape import printable
from hopper_env.bench.seeds import TRAIN_SEED_MIN

#: Per-episode time limit of ``score`` (s): far beyond any scenario's run time (a few
#: seconds), so that only a hanging policy meets it.
SCORE_TIMEOUT_S = 600.0


class _OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line and exit code 2."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {printable(message)}\n")


def _run(sub: Any) -> None:
    r = sub.add_parser("run", help="run one scenario with one policy over seeds")
    r.add_argument("--scenario", required=True, help="builtin name or path to a JSON file")
    r.add_argument("--policy", required=True, type=flags.policy, help=flags.POLICY_HELP)
    r.add_argument("--seeds", type=flags.seeds, default=[0], help="e.g. 0,1,2 or 0-9 (default 0)")
    r.add_argument("--out", default="results/run", help="output directory")
    r.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--timeout-s", type=flags.timeout, default=None, help="end an episode after this many seconds (default: off)"
    )
    flags.add_action_mode_flag(r)
    flags.add_model_flag(r)
    flags.add_engine_flags(r)


def _sweep(sub: Any) -> None:
    sw = sub.add_parser("sweep", help="run a sweep file's grid of scenario variants x policies x seeds")
    sw.add_argument("file", help="sweep JSON file (docs/harness.md, Sweeps)")
    sw.add_argument("--out", required=True, help="output directory")
    sw.add_argument("--workers", type=int, default=None, help="processes or local Ray CPUs (default: cores)")
    sw.add_argument("--resume", action="store_true", help="keep the cells already in --out; run only the missing")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    flags.add_engine_flags(sw)


def _reproduce(sub: Any) -> None:
    rp = sub.add_parser("reproduce", help="the paper's experiments into results/paper/")
    rp.add_argument("--out", default=None, help="default results/paper, with --3d results/paper3d")
    rp.add_argument(
        "--3d", dest="three_d", action="store_true", help="the baselines on the 3-D scenarios into results/paper3d/"
    )
    rp.add_argument("--workers", type=int, default=None)
    rp.add_argument("--quiet", action="store_true")


def _score(sub: Any) -> None:
    s = sub.add_parser(
        "score",
        help="exit 1 when the policy's mean abs error exceeds a limit or it falls, "
        "or when its tracking score is worse than a baseline's",
    )
    s.add_argument("--scenario", action="append", help="repeatable; default with --baseline: the baseline's")
    s.add_argument("--policy", required=True, type=flags.policy, help=flags.POLICY_HELP)
    s.add_argument("--max-abs-error-cm", type=float, default=None)
    s.add_argument("--baseline", metavar="PATH", help="summary.json or results directory to compare against")
    s.add_argument("--baseline-policy", help="the baseline's policy, when it holds several")
    s.add_argument("--seeds", type=flags.seeds, default=None, help="default 0, or with --baseline the baseline's")
    s.add_argument("--out", help="also write the run's summary.json here (a baseline for later runs)")
    s.add_argument("--workers", type=int, default=None)
    s.add_argument(
        "--timeout-s",
        type=flags.timeout,
        default=SCORE_TIMEOUT_S,
        help=f"end an episode after this many seconds, a usage error (default {SCORE_TIMEOUT_S:g})",
    )
    flags.add_model_flag(s)
    flags.add_gate_flags(s)
    flags.add_action_mode_flag(s)


def _tune(sub: Any) -> None:
    from hopper_env.tuned import FAMILIES

    t = sub.add_parser("tune", help="CMA-ES over a controller family's parameters on training seeds")
    t.add_argument("--family", required=True, choices=sorted(FAMILIES))
    t.add_argument("--scenario", action="append", required=True, help="repeatable; the cost is the mean over all")
    t.add_argument(
        "--train-seeds",
        type=flags.seeds,
        required=True,
        help=f"e.g. 100-103; each >= {TRAIN_SEED_MIN} (0-99 are scored)",
    )
    t.add_argument("--generations", type=flags.integer, default=30)
    t.add_argument("--popsize", type=flags.integer, default=12)
    t.add_argument("--cma-seed", type=flags.integer, default=1, help="seed of CMA-ES's sampling (default 1)")
    t.add_argument("--sigma0", type=float, default=1.0, help="initial step, in units of each parameter's scale")
    t.add_argument("--out", required=True, help="parameter file PATH.json; PATH.csv and PATH.png beside it")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--workers", type=int, default=None, help="with --engine ray: tasks per generation (default: CPUs)")
    flags.add_engine_flags(t)


def _leaderboard(sub: Any) -> None:
    from hopper_env.bench import leaderboard as lb

    lbp = sub.add_parser("leaderboard", help="every shipped policy x scenarios x held-out seeds, ranked")
    lbp.add_argument(
        "--policy",
        action="append",
        type=flags.policy,
        help="repeatable; scored after the shipped policies (baselines, results/*/); " + flags.POLICY_HELP,
    )
    lbp.add_argument("--no-shipped", action="store_true", help="score only the --policy ones")
    lbp.add_argument("--scenario", action="append", help=f"repeatable (default: {', '.join(lb.SCENARIOS)})")
    lbp.add_argument(
        "--seeds",
        type=flags.seeds,
        default=list(lb.DEFAULT_SEEDS),
        help=f"held-out seeds, at least {lb.MIN_SEEDS} (default 0-9)",
    )
    lbp.add_argument("--out", default="results/leaderboard")
    lbp.add_argument("--workers", type=int, default=None)
    lbp.add_argument("--quiet", action="store_true")
    lbp.add_argument(
        "--timeout-s", type=flags.timeout, default=SCORE_TIMEOUT_S, help="per episode (default %(default)g)"
    )
    flags.add_engine_flags(lbp)


def _train(sub: Any) -> None:
    from hopper_env.bench import train as tr

    tr_ = sub.add_parser("train", help="PPO, SAC or TD3 (stable-baselines3, the [rl] extra) on the native vector env")
    tr_.add_argument("--config", help="hyperparameter file (configs/rl/*.json); flags given override it")
    tr_.add_argument("--algo", choices=tr.ALGOS, default=None, help="default ppo")
    tr_.add_argument(
        "--scenario",
        action="append",
        help="repeatable; sub-environments are split over them (default: the leaderboard's six, drop not seeded)",
    )
    tr_.add_argument(
        "--timesteps",
        type=flags.integer,
        default=None,
        help=f"hops in all (default {tr.DEFAULT_TIMESTEPS})",
    )
    tr_.add_argument(
        "--seed", type=flags.integer, default=100, help=f"training seed >= {TRAIN_SEED_MIN}; env i gets seed + i (100)"
    )
    tr_.add_argument("--n-envs", type=flags.integer, default=None, help="sub-environments (default 12)")
    tr_.add_argument("--out", required=True, help="output directory")
    tr_.add_argument(
        "--eval-every", type=flags.integer, default=None, help="steps between evaluations (default: a tenth)"
    )
    tr_.add_argument(
        "--eval-seeds",
        type=flags.seeds,
        default=list(tr.DEFAULT_EVAL_SEEDS),
        help="held-out evaluation seeds (default 90-94; the leaderboard scores 0-9)",
    )
    tr_.add_argument("--eval-scenario", action="append", help="repeatable (default: the training scenarios)")
    tr_.add_argument(
        "--action",
        choices=("residual", "normalized"),
        default=None,
        help="environment v1's residual on exact_td_1d (default) or its normalized setting",
    )
    tr_.add_argument("--residual-scale", type=float, help=f"m per unit action (default {tr.DEFAULT_RESIDUAL_SCALE})")
    tr_.add_argument(
        "--fall-penalty",
        type=float,
        default=None,
        help="override the training scenarios' fall_penalty (default: each scenario's own; "
        "v1's reward already charges a failure the hops it loses)",
    )
    tr_.add_argument(
        "--reward-scale",
        type=float,
        default=None,
        help=f"reward multiplier (default {tr.DEFAULT_REWARD_SCALE:g}: cm)",
    )
    tr_.add_argument("--keep", choices=("best", "last"), default="best", help="which evaluated actor to keep")
    tr_.add_argument("--torch-threads", type=flags.integer, default=1, help="default 1")
    tr_.add_argument("--hyper", action="append", metavar="KEY=VALUE", help="override a hyperparameter (JSON value)")
    tr_.add_argument("--quiet", action="store_true", help="no progress bar")
    tr_.add_argument("--resume", action="store_true", help="continue the stopped run whose checkpoint --out holds")


def _zoo(sub: Any) -> None:
    z = sub.add_parser("zoo", help="every hyperparameter file x training seeds (train), then zoo.md over the seeds")
    flags.add_zoo_flags(z)


def _compare(sub: Any) -> None:
    c = sub.add_parser("compare", help="compare run B against run A on the tracking score (exit 1 when B is worse)")
    c.add_argument("a", help="baseline: summary.json or results directory")
    c.add_argument("b", help="candidate: summary.json or results directory")
    c.add_argument("--policy-a", help="A's policy, when it holds several on a scenario")
    c.add_argument("--policy-b", help="B's policy, when it holds several on a scenario")
    c.add_argument("--out", help="write comparison.md, comparison.json and comparison.png here")
    flags.add_gate_flags(c)


def build_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog="hopper-bench", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    # One entry per command, in the order of --help; its body is commands/<name>.py.
    for add in (_run, _sweep, _reproduce, _score, _tune, _leaderboard, _train, _zoo, _compare):
        add(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(flags.utf8_argv(argv, parser))
    try:
        # The subcommand's module, imported only when it runs (the extras stay lazy).
        command = importlib.import_module(f"hopper_env.bench.commands.{args.command}")
        return int(command.main(args))
    except HarnessError as e:
        print(f"hopper-bench: error: {printable(str(e))}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError) as e:
        print(f"hopper-bench: error: {printable(str(e))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hopper-bench: interrupted; earlier results are intact", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
