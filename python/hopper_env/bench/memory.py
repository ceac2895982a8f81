"""Sizes refused before they are allocated: the memory cap and the estimates of what
``train`` (buffers, networks, sub-environments) and ``tune`` (a generation's
sub-environments and records) would allocate (docs/harness.md, Guarantees).

An estimate is rough and errs high; it only has to tell a size that fits from one
that cannot (``buffer_size=2147483647``, ``net_arch [100000, 100000]``,
``--popsize 1000000``), so that such a size is one line and exit 2 rather than a
MemoryError, a torch allocation error or the kernel's OOM killer mid-run.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from hopper_env.bench.errors import HarnessError

#: The cap: this fraction of the machine's physical memory (the machine may be shared).
CAP_FRACTION = 0.5
#: Without ``os.sysconf`` (not Linux): the cap is this many bytes.
FALLBACK_CAP = 8 * 2**30
#: One sub-environment of the native vector environment, bytes (measured 2.2-3.3 KiB).
ENV_BYTES = 4096
#: One hop's record of one sub-environment in a tune rollout, bytes (measured 0.3-0.5 KiB).
HOP_BYTES = 1024
#: Observation and action sizes assumed by the training estimate: the 3-D plant's
#: (the larger), so that one estimate holds for both plants.
OBS_DIM = 23
ACT_DIM = 4
#: A float32 and, per network parameter, its weight, gradient and Adam's two moments.
F32 = 4
PARAM_COPIES = 4
#: SB3's default net_arch by algorithm, when ``policy_kwargs`` names none.
SB3_NET_ARCH = {"ppo": [64, 64], "sac": [256, 256], "td3": [400, 300]}


def cap_bytes() -> int:
    """The most memory a size may need: `CAP_FRACTION` of physical memory."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return FALLBACK_CAP
    return int(total * CAP_FRACTION) if total > 0 else FALLBACK_CAP


def gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def largest(fits: Callable[[int], bool], hi: int) -> int:
    """The largest n in [1, hi] with `fits(n)` (monotone), 0 when even 1 does not fit."""
    lo, top = 0, hi
    while lo < top:
        mid = (lo + top + 1) // 2
        if fits(mid):
            lo = mid
        else:
            top = mid - 1
    return lo


def refuse(what: str, need: int, allowed: str) -> HarnessError:
    cap = cap_bytes()
    return HarnessError(
        f"{what} needs about {gib(need)} of memory, more than the cap of {gib(cap)} "
        f"({CAP_FRACTION:g} of this machine's memory); {allowed}"
    )


# --- train ------------------------------------------------------------------------


def _mlp(n_in: int, widths: Sequence[int], n_out: int) -> int:
    sizes = [n_in, *widths, n_out]
    return sum((a + 1) * b for a, b in zip(sizes, sizes[1:]))


def _arch(net_arch: Any, algo: str) -> tuple[list[int], list[int]]:
    """The actor's and the critic's (or value net's) hidden widths."""
    if isinstance(net_arch, dict):
        other = net_arch.get("vf" if algo == "ppo" else "qf", SB3_NET_ARCH[algo])
        return list(net_arch.get("pi", SB3_NET_ARCH[algo])), list(other)
    return list(net_arch), list(net_arch)


def train_bytes(algo: str, hyper: Mapping[str, Any], n_envs: int) -> dict[str, int]:
    """What a training run allocates, by part (bytes): the sub-environments, the
    rollout or replay buffer, one batch (its samples and activations, three copies:
    forward, backward, gradient) and the networks' parameters (each with its
    gradient and the optimizer's two moments)."""
    pi, vf = _arch(hyper.get("policy_kwargs", {}).get("net_arch", SB3_NET_ARCH[algo]), algo)
    batch = int(hyper.get("batch_size", 64))
    if algo == "ppo":
        nets = _mlp(OBS_DIM, pi, 2 * ACT_DIM) + _mlp(OBS_DIM, vf, 1)
        step = (OBS_DIM + ACT_DIM + 6) * F32
        buffer = int(hyper["n_steps"]) * n_envs * step
        batch = min(batch, int(hyper["n_steps"]) * n_envs)  # a minibatch is at most the rollout
        widths = sum(pi) + sum(vf)
    else:
        n_actors = 1 if algo == "sac" else 2  # TD3 keeps a target actor
        nets = n_actors * _mlp(OBS_DIM, pi, 2 * ACT_DIM) + 4 * _mlp(OBS_DIM + ACT_DIM, vf, 1)  # 2 critics, 2 targets
        step = (2 * OBS_DIM + ACT_DIM + 3) * F32
        buffer = int(hyper["buffer_size"]) * step
        widths = n_actors * sum(pi) + 4 * sum(vf)
    return {
        "n_envs": n_envs * ENV_BYTES,
        "buffer": buffer,
        "batch_size": batch * step + 3 * max(batch, n_envs) * widths * F32,
        "net_arch": nets * F32 * PARAM_COPIES,
    }


def check_train(algo: str, hyper: Mapping[str, Any], n_envs: int) -> None:
    """Refuses a training run whose estimate (``train_bytes``) is over the cap, naming
    the size that needs the most of it and the range of that size that fits."""
    parts = train_bytes(algo, hyper, n_envs)
    need = sum(parts.values())
    cap = cap_bytes()
    if need <= cap:
        return
    worst = max(parts, key=lambda k: parts[k])

    def fits(change: Mapping[str, Any], envs: int = n_envs) -> bool:
        return sum(train_bytes(algo, {**hyper, **change}, envs).values()) <= cap

    if worst == "n_envs":
        top = largest(lambda n: fits({}, n), n_envs)
        raise refuse(f"--n-envs {n_envs}", need, f"--n-envs must be in [1, {top}] here")
    if worst in ("buffer", "batch_size"):
        key = worst if worst == "batch_size" else ("n_steps" if algo == "ppo" else "buffer_size")
        top = largest(lambda n: fits({key: n}), int(hyper[key]))
        raise refuse(f"--hyper {key}={hyper[key]}", need, f"{key} must be in [1, {top}] here")
    arch = hyper.get("policy_kwargs", {}).get("net_arch", SB3_NET_ARCH[algo])
    layers = max(len(w) for w in _arch(arch, algo)) or 1
    top = largest(lambda n: fits({"policy_kwargs": {"net_arch": [n] * layers}}), 2**31 - 1)
    raise refuse(
        f"--hyper policy_kwargs.net_arch {json.dumps(arch)}",
        need,
        f"with {layers} layers each width must be in [1, {top}] here",
    )


# --- tune -------------------------------------------------------------------------


def tune_bytes(popsize: int, n_seeds: int, hops: Sequence[int]) -> int:
    """A generation's sub-environments (one vector env per scenario, all kept) and
    the records of the longest scenario's rollout."""
    return popsize * n_seeds * (len(hops) * ENV_BYTES + max(hops) * HOP_BYTES)


def check_tune(popsize: int, n_seeds: int, hops: Sequence[int]) -> None:
    need = tune_bytes(popsize, n_seeds, hops)
    if need > cap_bytes():
        top = largest(lambda n: tune_bytes(n, n_seeds, hops) <= cap_bytes(), popsize)
        raise refuse(
            f"--popsize {popsize} x {n_seeds} training seeds",
            need,
            f"--popsize must be in [2, {top}] with these seeds and scenarios",
        )
