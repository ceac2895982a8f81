"""The benchmark's seed rule in one place (docs/harness.md, Tuned controllers, Seeds):
seeds 0-99 are scored, never tuned or trained on; tuning and training use 100 and up.

Parsing and printing the ``--seeds`` form, and one check for each side of the rule.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from hopper_env.bench.errors import HarnessError

#: Seeds the leaderboard and the harness score on; tuning and training never use them.
SCORED_SEEDS = range(0, 100)
#: Smallest seed ``hopper-bench tune`` and ``train`` accept.
TRAIN_SEED_MIN = 100


#: Largest seed the environment takes (a u64).
SEED_MAX = 2**64 - 1
#: Most seeds one ``--seeds`` value may list: far more than any run needs, and counted
#: before a range is expanded, so that ``0-100000000000`` is an error, not a MemoryError.
SEEDS_MAX = 100_000


class TooManySeeds(ValueError):
    """More seeds than the caller's bound; raised before any is listed."""

    def __init__(self, count: int, limit: int) -> None:
        super().__init__(f"{count} seeds; at most {limit}")
        self.count = count
        self.limit = limit


def parse_seeds(text: str, limit: int | None = None) -> list[int]:
    """Seeds written as ``--seeds`` takes them (``0,1,2``, ``0-9``, mixed); a ValueError
    naming the rule for anything else: an empty list, a seed outside [0, 2^64 - 1], or
    more than `SEEDS_MAX` seeds in all. With `limit`, more seeds than that are a
    TooManySeeds. Both bounds are counted from the ranges' ends before any range is
    expanded (so ``0-50000000`` costs nothing)."""
    parts: list[range] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part[1:]:
            a, b = part.split("-", 1)
            lo, hi = _seed(a), _seed(b)
            if hi < lo:
                raise ValueError(f"range '{part}' runs backwards")
            parts.append(range(lo, hi + 1))
        else:
            n = _seed(part)
            parts.append(range(n, n + 1))
    count = sum(len(r) for r in parts)
    if limit is not None and count > limit:
        raise TooManySeeds(count, limit)
    if count > SEEDS_MAX:
        raise ValueError(f"more than {SEEDS_MAX} seeds")
    if count == 0:
        raise ValueError("no seed")
    seeds = [s for r in parts for s in r]
    return seeds


def _seed(text: str) -> int:
    # The digits are bounded before int() so that no huge number is ever built.
    t = text.strip()
    if not t.isdigit() or len(t) > len(str(SEED_MAX)) or int(t) > SEED_MAX:
        raise ValueError(f"seed '{t[:24]}' is not an integer in [0, 2^64 - 1]")
    return int(t)


def seed_set(v: Any, field: str) -> frozenset[int]:
    """The seeds of a policy's `field` (``train_seeds``): a list of integers in
    [0, 2^64 - 1]; a string (which would be read character by character), a bool or
    a number out of range is a ValueError naming the field (docs/harness.md,
    Guarantees)."""
    if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple, set, frozenset)):
        raise ValueError(f"field '{field}' must be a list of seeds, got {type(v).__name__}")
    for s in v:
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= SEED_MAX:
            raise ValueError(f"field '{field}' must hold integers in [0, 2^64 - 1], got {s!r}")
    return frozenset(v)


def seeds_text(seeds: Sequence[int]) -> str:
    """Seeds as the ``--seeds`` flag takes them: a range when they run on by one
    (three or more), else comma-separated in their order."""
    s = list(seeds)
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}-{s[-1]}"
    return ",".join(map(str, s))


def check_training_seeds(seeds: Sequence[int], flag: str, verb: str) -> None:
    """Seeds to tune or train on (`flag` names them, `verb` is "tuned" or "trained"):
    none of them scored, none twice."""
    low = sorted(s for s in seeds if s < TRAIN_SEED_MIN)
    if low:
        raise HarnessError(
            f"{flag} must be >= {TRAIN_SEED_MIN}: seeds {SCORED_SEEDS.start}-{SCORED_SEEDS.stop - 1} "
            f"are the scored ones, never {verb} on (got {', '.join(map(str, low))})"
        )
    if len(set(seeds)) != len(seeds):
        raise HarnessError(f"{flag} lists a seed twice")


def check_held_out(policy: Any, policy_spec: str, seeds: Iterable[int], where: str = "") -> None:
    """Seeds to score `policy` on: none of those it lists as its ``train_seeds`` (tuned
    and learned policies do). `where` names the scorer in the error ("the leaderboard");
    empty, the error is the episode's."""
    try:
        trained = seed_set(getattr(policy, "train_seeds", ()), "train_seeds")
    except ValueError as e:
        raise HarnessError(f"policy {policy_spec}: {e}") from None
    used = [s for s in dict.fromkeys(seeds) if s in trained]
    if not used:
        return
    if where:
        raise HarnessError(
            f"policy {policy_spec} was trained or tuned on seed(s) {sorted(used)}; {where} scores held-out seeds only"
        )
    raise HarnessError(
        f"policy {policy_spec} was tuned or trained on seed {used[0]}; seeds a policy was tuned, trained or "
        f"selected on are never scored (score on seeds {SCORED_SEEDS.start}-{SCORED_SEEDS.stop - 1}, "
        f"tune and train on {TRAIN_SEED_MIN} and above)"
    )
