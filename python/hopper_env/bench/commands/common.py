"""What several commands share: the policy pre-flight check, the clipped-action
warnings and the files the harness manages in ``--out``."""

from __future__ import annotations

import dataclasses
import functools
import sys
from collections.abc import Iterable, Sequence
from typing import Any

from hopper_env.bench import extras, forkserver, referee, worker
from hopper_env.bench.action_mode import clipped_warnings
from hopper_env.bench.leaderboard import FILES as LEADERBOARD_FILES
from hopper_env.bench.output import RUN_FILES, Owner, writes
from hopper_env.bench.paper import READINGS_FILES, REPRODUCE_SCENARIOS
from hopper_env.bench.paper3d import FILES_3D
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
    its ``train_seeds``, as ints, and whether it reads the simulator (``needs_env``: the
    privileged track). The policy object itself never leaves its contestant."""

    train_seeds: tuple[int, ...]
    privileged: bool = False


#: What the forkserver imports once when an ``sb3:`` policy is to be scored: torch and
#: SB3, which every contestant would import again otherwise.
SB3_PRELOAD = ("hopper_env.sb3",)


def _check_policy(
    spec: str, action_mode: str | None, timeout_s: float | None, contestant: referee.Contestant | None = None
) -> PolicyInfo:
    # In a referee worker (a user policy) or here (the project's own): loading a user
    # policy is running untrusted code, which happens in its contestant only.
    info, c = referee.load(spec, action_mode, timeout_s, contestant)
    if c is not None:
        c.close()
    return PolicyInfo(info.train_seeds, info.needs_env)


def preflight(
    spec: str,
    action_mode: str | None = None,
    seeds: Iterable[int] = (),
    where: str = "",
    timeout_s: float | None = None,
) -> PolicyInfo:
    """A policy checked before any episode runs, so that a bad one is one line: it
    loads, its action mode and declared environment arguments are valid, and none of
    `seeds` is one it was tuned or trained on (`where` as for ``check_held_out``). A
    user policy is loaded in a contestant process (docs/harness.md, The referee and the
    contestant), stopped after `timeout_s` seconds (None: no limit)."""
    if spec.startswith("sb3:"):
        what = "--policy sb3:PATH needs stable-baselines3 and torch"
        extras.check_installed(what, "rl", "stable_baselines3", "torch")
        forkserver.preload(SB3_PRELOAD)
    early = referee.take_early(spec)
    if referee.is_trusted(spec):
        info = _check_policy(spec, action_mode, timeout_s)
    elif early is not None:
        # Loaded in the contestant forked at the command's start, which stays for the run.
        loaded, _ = referee.load(spec, action_mode, timeout_s, early)
        info = PolicyInfo(loaded.train_seeds, loaded.needs_env)
    else:
        fn = functools.partial(_check_policy, spec, action_mode, timeout_s)
        limit = None if timeout_s is None else timeout_s + worker.GRACE_S
        info = worker.run_one(worker.Task(fn, (), f"policy {spec}", limit, contestant=True))
    check_held_out(info, spec, seeds, where)
    return info


def warn_clipped(results: Sequence[Any]) -> None:
    """One warning on stderr per policy whose actions the environment clipped, summed
    over its runs (docs/harness.md, Action mode and clipped actions)."""
    for w in clipped_warnings(results):
        print(w, file=sys.stderr)
