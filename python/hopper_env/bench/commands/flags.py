"""Argument types and the flags several commands share, for bench/cli.py's parser."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

from hopper_env.bench.action_mode import ACTION_MODES
from hopper_env.bench.engine import ENGINES
from hopper_env.bench.escape import printable
from hopper_env.bench.seeds import SEEDS_MAX, parse_seeds


def utf8_argv(argv: Sequence[str] | None, parser: argparse.ArgumentParser) -> list[str]:
    """The command line (`argv`, else ``sys.argv[1:]``), each argument checked to be
    UTF-8 text. A path or policy holding bytes that are not (a file name the interpreter
    decoded with ``surrogateescape``) is refused here, before any episode, as one line
    and exit 2: the records, reports and terminals it would be written to are UTF-8
    (docs/harness.md, Guarantees)."""
    args = list(sys.argv[1:] if argv is None else argv)
    for a in args:
        try:
            a.encode("utf-8")
        except UnicodeEncodeError:
            parser.error(f"argument '{printable(a)}' is not UTF-8 text (a name holding bytes that are not UTF-8)")
    return args


def policy(value: str) -> str:
    """A --policy value, a deprecated baseline name replaced by its new one with a note
    on stderr (docs/baselines.md, Renamed readings), so that records carry the new name."""
    from hopper_env import baselines

    new = baselines.DEPRECATED_ALIASES.get(value)
    if new is None:
        return value
    print(
        f"hopper-bench: policy '{value}' is deprecated, running '{new}' (docs/baselines.md, Renamed readings)",
        file=sys.stderr,
    )
    return new


#: The --policy help of every command taking one (docs/harness.md, Policies: the
#: pickle in an SB3 zip).
POLICY_HELP = (
    "baseline name, tuned:PATH.json, learned:PATH.npz, sb3:PATH.zip or module:callable. "
    "WARNING: sb3: loads a pickle, which runs any code it holds: load only zips from a trusted "
    "source; share models as the numpy-only learned: export"
)


def seeds(text: str) -> list[int]:
    """``--seeds``-like values: 0,1,2 or 0-9."""
    try:
        return parse_seeds(text)
    except ValueError as e:
        shown = text if len(text) <= 40 else text[:40] + "..."
        raise argparse.ArgumentTypeError(
            f"seeds must be integers in [0, 2^64 - 1] like 0,1,2 or 0-9, at most {SEEDS_MAX} ({e}), got '{shown}'"
        ) from None


def timeout(text: str) -> float:
    """``--timeout-s``: a positive number of seconds."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got '{text}'")
    return value


def integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got '{text}'") from None


def add_model_flag(p: argparse.ArgumentParser) -> None:
    """``--model-knows-plant``."""
    p.add_argument(
        "--model-knows-plant",
        action="store_true",
        help="tell the model baselines the scenario's plant overrides (default: they model the nominal plant)",
    )


def add_gate_flags(p: argparse.ArgumentParser) -> None:
    """The tolerances and reports of ``score`` and ``compare`` (docs/ci.md)."""
    from hopper_env.bench import compare

    p.add_argument(
        "--tol-abs-cm",
        type=float,
        default=compare.TOL_ABS_CM,
        help=f"a cell may be worse by this many cm plus --tol-rel x baseline (default {compare.TOL_ABS_CM})",
    )
    p.add_argument(
        "--tol-rel",
        type=float,
        default=compare.TOL_REL,
        help=f"relative part of the tolerance, 0.05 = 5 %% (default {compare.TOL_REL})",
    )
    p.add_argument(
        "--alpha",
        type=float,
        default=compare.ALPHA,
        help=f"level of the one-sided paired Wilcoxon test over seeds, run from "
        f"{compare.MIN_SEEDS_FOR_TEST} changed seeds on (default {compare.ALPHA})",
    )
    p.add_argument("--junit", metavar="FILE", help="write a JUnit XML report (one testcase per scenario x seed)")
    p.add_argument("--json", metavar="FILE", help="write a JSON report")
    p.add_argument(
        "--github",
        action="store_true",
        help="print GitHub Actions annotations; append a job summary to $GITHUB_STEP_SUMMARY",
    )


def add_engine_flags(p: argparse.ArgumentParser) -> None:
    """``--engine`` and ``--address`` (docs/harness.md, Engines)."""
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="local",
        help="local: a process pool on this machine (default); ray: Ray tasks (needs the [ray] extra)",
    )
    p.add_argument(
        "--address",
        default=None,
        help="with --engine ray: the Ray cluster to use, e.g. auto (default: start a local Ray instance)",
    )


def add_action_mode_flag(p: argparse.ArgumentParser) -> None:
    """``--action-mode``."""
    p.add_argument(
        "--action-mode",
        choices=ACTION_MODES,
        default=None,
        help="units of the policy's output, for a policy without an action_mode attribute (default: metres)",
    )


def add_zoo_flags(p: argparse.ArgumentParser) -> None:
    """``zoo``'s flags (docs/harness.md, Zoo): the runs, the overrides of every
    hyperparameter file (for smoke tests), the report's scoring grid, the engine."""
    from hopper_env.bench import leaderboard as lb
    from hopper_env.bench import zoo
    from hopper_env.bench.seeds import TRAIN_SEED_MIN

    p.add_argument("--config", action="append", help="repeatable hyperparameter file (default: configs/rl/*.json)")
    p.add_argument(
        "--seeds",
        type=seeds,
        default=list(zoo.DEFAULT_SEEDS),
        help=f"training seeds, each >= {TRAIN_SEED_MIN} (default {','.join(map(str, zoo.DEFAULT_SEEDS))})",
    )
    p.add_argument("--out", default="results/learned/zoo", help="default results/learned/zoo")
    p.add_argument("--resume", action="store_true", help="skip the runs already finished in --out with the same key")
    p.add_argument("--report-only", action="store_true", help="train nothing; report the finished runs")

    p.add_argument("--timesteps", type=integer, default=None, help="override every file's budget (smoke tests)")
    p.add_argument("--n-envs", type=integer, default=None, help="override every file's sub-environments")
    p.add_argument("--scenario", action="append", help="override the training scenarios (repeatable)")
    p.add_argument("--eval-seeds", type=seeds, default=None, help="evaluation seeds during training (90-94)")
    p.add_argument("--eval-every", type=integer, default=None, help="hops between evaluations (a tenth)")
    p.add_argument("--hyper", action="append", metavar="KEY=VALUE", help="override a hyperparameter in every file")
    p.add_argument(
        "--score-seeds",
        type=seeds,
        default=list(lb.DEFAULT_SEEDS),
        help="held-out seeds the report scores each actor on (default 0-9, the leaderboard's)",
    )
    p.add_argument(
        "--score-scenario",
        action="append",
        help="a scenario the report scores on, repeatable (default: the leaderboard's six; others for smoke tests)",
    )
    p.add_argument("--workers", type=integer, default=None, help="runs at once (default: one per core)")
    p.add_argument("--quiet", action="store_true", help="no progress bar while scoring")
    add_engine_flags(p)
