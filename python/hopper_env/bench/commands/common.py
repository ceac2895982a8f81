"""What several commands share: the policy pre-flight check, the clipped-action
warnings and the files the harness manages in ``--out``."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from typing import Any

from hopper_env.bench.action_mode import clipped_warning, env_kwargs, policy_action_mode
from hopper_env.bench.leaderboard import FILES as LEADERBOARD_FILES
from hopper_env.bench.output import RUN_FILES, Owner, writes
from hopper_env.bench.paper import READINGS_FILES, REPRODUCE_SCENARIOS
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.seeds import check_held_out

#: What ``run``, ``reproduce`` and ``leaderboard`` write into ``--out`` (one set, so
#: that each may replace the others' output); anything else there is the user's and
#: makes the harness refuse the directory rather than replace it (docs/harness.md, Output).
MANAGED_FILES = frozenset(
    {
        *RUN_FILES,
        "table_iv.md",
        *(f"{s}.png" for s in REPRODUCE_SCENARIOS),
        *READINGS_FILES,
        *LEADERBOARD_FILES,
    }
)


#: The writer of ``run``, ``reproduce`` and ``leaderboard`` outputs: it refuses an `out`
#: holding anything it did not write (docs/harness.md, Output files).
check_out: Owner = writes(MANAGED_FILES)
#: ``score --out``'s writer: its own family, so that no other command replaces a
#: baseline it wrote.
check_score_out: Owner = writes({"summary.json"}, family="score")


def preflight(spec: str, action_mode: str | None = None, seeds: Iterable[int] = (), where: str = "") -> Any:
    """A policy checked in the driver before any episode runs, so that a bad one is one
    line: it loads, its action mode and declared environment arguments are valid, and
    none of `seeds` is one it was tuned or trained on (`where` as for ``check_held_out``)."""
    policy = resolve_policy(spec)
    env_kwargs(policy, spec, policy_action_mode(policy, spec, action_mode))
    check_held_out(policy, spec, seeds, where)
    return policy


def warn_clipped(results: Sequence[Any]) -> None:
    """One warning on stderr per run whose actions the environment clipped."""
    for r in results:
        w = clipped_warning(
            r.policy, r.scenario, r.seed, r.metrics["clipped_actions"], r.metrics["hops"], r.action_mode
        )
        if w:
            print(w, file=sys.stderr)
