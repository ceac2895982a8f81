"""What several commands share: the policy pre-flight check, the clipped-action
warnings and the files the harness manages in ``--out``."""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Iterable, Sequence
from typing import Any

from hopper_env.bench import worker
from hopper_env.bench.action_mode import clipped_warnings, env_kwargs, policy_action_mode
from hopper_env.bench.leaderboard import FILES as LEADERBOARD_FILES
from hopper_env.bench.output import RUN_FILES, Owner, writes
from hopper_env.bench.paper import READINGS_FILES, REPRODUCE_SCENARIOS
from hopper_env.bench.paper3d import FILES_3D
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
        *FILES_3D,
    }
)


#: What other tools write into ``reproduce``'s ``results/paper/`` (research/README.md):
#: kept as they are when the directory is written again.
PAPER_COMPANIONS = frozenset(
    {
        f"{stem}.{ext}"
        for stem in ("plant_sensitivity", "claims", "convergence", "oracle_lookahead", "oracle_lookahead_horizons")
        for ext in ("md", "json")
    }
)

#: The writer of ``run``, ``reproduce`` and ``leaderboard`` outputs: it refuses an `out`
#: holding anything it did not write but `PAPER_COMPANIONS` (docs/harness.md, Output files).
check_out: Owner = writes(MANAGED_FILES, kept=PAPER_COMPANIONS)
#: ``score --out``'s writer: its own family, so that no other command replaces a
#: baseline it wrote.
check_score_out: Owner = writes({"summary.json"}, family="score")


@dataclasses.dataclass(frozen=True)
class PolicyInfo:
    """What the driver learns of a policy from its pre-flight: the seeds it lists as
    its ``train_seeds``, as ints (the policy object itself never leaves the worker)."""

    train_seeds: tuple[int, ...]


def _check_policy(spec: str, action_mode: str | None) -> PolicyInfo:
    # Runs in a worker process: importing the policy is running untrusted code.
    policy = resolve_policy(spec)
    env_kwargs(policy, spec, policy_action_mode(policy, spec, action_mode))
    # Plain ints: an object of the policy's own would need its module to unpickle.
    return PolicyInfo(tuple(int(s) for s in getattr(policy, "train_seeds", ())))


def preflight(
    spec: str,
    action_mode: str | None = None,
    seeds: Iterable[int] = (),
    where: str = "",
    timeout_s: float | None = None,
) -> PolicyInfo:
    """A policy checked before any episode runs, so that a bad one is one line: it
    loads, its action mode and declared environment arguments are valid, and none of
    `seeds` is one it was tuned or trained on (`where` as for ``check_held_out``). The
    policy is loaded in a worker process (docs/harness.md, Untrusted controllers),
    stopped after `timeout_s` seconds (None: no limit)."""
    info: PolicyInfo = worker.run_one(worker.Task(_check_policy, (spec, action_mode), f"policy {spec}", timeout_s))
    check_held_out(info, spec, seeds, where)
    return info


def warn_clipped(results: Sequence[Any]) -> None:
    """One warning on stderr per policy whose actions the environment clipped, summed
    over its runs (docs/harness.md, Action mode and clipped actions)."""
    for w in clipped_warnings(results):
        print(w, file=sys.stderr)
