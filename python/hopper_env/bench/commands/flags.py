"""Argument types and the flags several commands share, for bench/cli.py's parser."""

from __future__ import annotations

import argparse
import math
import sys

from hopper_env.bench.action_mode import ACTION_MODES
from hopper_env.bench.engine import ENGINES
from hopper_env.bench.seeds import SEEDS_MAX, parse_seeds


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
