"""The referee side: the environments, the per-hop rows, the metrics and the verdict,
in a process that never imports user code (docs/harness.md, The referee and the
contestant).

`fly` runs the episodes of one policy spec. A spec of the project's own (a baseline
name, ``tuned:PATH``, ``learned:PATH``: the project's code on a data file) is called
here, as trusted code; the builtin oracles read the referee's own simulator. Any other
spec (``module:attr``, ``sb3:PATH``, whose pickle may run code) is user code: it is
imported and called in a contestant process (contestant.py), which is sent float32
observations and returns settings, over the protocol of protocol.py; one policy
instance per episode, every episode's observation in one message. A user policy that
declares ``needs_env`` is privileged: it is sent a copy of each episode's simulator
state to read, its results are marked ``privileged`` and its board rows stand apart.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np

from hopper_env.bench import contestant as contestant_side
from hopper_env.bench import forkserver, protocol
from hopper_env.bench.action_mode import ACTION_MODES
from hopper_env.bench.episode import EpisodeTimeout, RunResult, ask, deadline, hop_row, make_env, model_plant_of
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.metrics import compute_metrics
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.provenance import scenario_hash
from hopper_env.bench.seeds import check_held_out
from hopper_env.scenarios import resolve_scenario

#: Seconds a contestant has to load its policy when the command gives no timeout.
LOAD_TIMEOUT_S: float | None = None

#: Seconds a contestant may take to leave after ``close`` before it is killed.
CLOSE_WAIT_S = 0.5

#: Environment arguments a policy may declare (action_mode.env_kwargs).
_ENV_KWARGS = frozenset({"env_version", "residual_base", "residual_scale"})


def is_trusted(spec: str) -> bool:
    """Whether `spec` is the project's own code (a baseline name, ``tuned:``,
    ``learned:``), run by the referee; anything else runs in a contestant."""
    return spec.startswith(("tuned:", "learned:")) or ":" not in spec


class _Forked:
    """A process this one forked (os.fork), with the part of multiprocessing.Process's
    interface the referee uses; its sentinel is a pidfd, readable once it has exited."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.exitcode: int | None = None
        self.sentinel = os.pidfd_open(pid) if hasattr(os, "pidfd_open") else -1

    def join(self, timeout: float | None = None) -> None:
        end = None if timeout is None else time.monotonic() + timeout
        while self.exitcode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:
                self.exitcode = -signal.SIGKILL
                break
            if pid:
                self.exitcode = os.waitstatus_to_exitcode(status)
                break
            if end is not None and time.monotonic() >= end:
                return
            time.sleep(0.002)
        if self.sentinel >= 0:
            with contextlib.suppress(OSError):
                os.close(self.sentinel)
            self.sentinel = -1

    def kill(self) -> None:
        if self.exitcode is None:
            with contextlib.suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)


class Contestant:
    """A contestant process and the referee's end of its pipe."""

    def __init__(self, proc: Any, conn: Connection, spec: str = "?") -> None:
        self.proc = proc
        self.conn = conn
        self.spec = spec
        #: What its policy's load reported, and the ``--action-mode`` flag it was
        #: loaded with, once loaded (`load`).
        self.loaded: tuple[protocol.Loaded, str | None] | None = None

    @classmethod
    def fork(cls, limits: contestant_side.Limits | None = None) -> Contestant:
        """A contestant forked from this process: for a referee worker, whose memory
        holds nothing of any task yet (docs/harness.md, The referee and the contestant)."""
        import multiprocessing

        mine, theirs = multiprocessing.Pipe()
        forkserver.flush()
        pid = os.fork()
        if pid == 0:  # the contestant
            code = 1
            try:
                mine.close()
                contestant_side.serve(theirs, limits or contestant_side.default_limits())
            finally:
                os._exit(code)
        theirs.close()
        return cls(_Forked(pid), mine)

    @classmethod
    def start(cls, limits: contestant_side.Limits | None = None) -> Contestant:
        """A new contestant from the forkserver, whose server is a fresh interpreter, so
        that nothing of this process's memory (earlier episodes' rows, targets) is in
        the contestant's: for ``run_episode`` in any process, and the Ray engine."""
        ctx = forkserver.forkserver_context()
        mine, theirs = ctx.Pipe()
        forkserver.flush()
        proc = ctx.Process(target=contestant_side.serve, args=(theirs, limits or contestant_side.default_limits()))
        proc.daemon = True
        forkserver.start(proc)
        theirs.close()
        return cls(proc, mine)

    def ask(self, msg: tuple[Any, ...], deadline: float | None, what: str) -> dict[str, Any]:
        """The reply to `msg`, by `deadline` (time.monotonic; None: no limit); the
        contestant's death, a late or malformed reply, or an error reply is a
        HarnessError (EpisodeTimeout for a late one) naming `what`."""
        try:
            self.conn.send(msg)
        except (BrokenPipeError, OSError):
            pass  # dead: its sentinel says so below
        timeout = None if deadline is None else max(0.0, deadline - time.monotonic())
        ready = wait([self.conn, self.proc.sentinel], timeout)
        if self.conn in ready:
            try:
                data = self.conn.recv_bytes(protocol.REPLY_MAX_BYTES)
            except (EOFError, OSError):
                self.proc.join(1)
                raise HarnessError(
                    f"{what}: the contestant process died without a result ({forkserver.how_ended(self.proc)})"
                ) from None
            try:
                reply = protocol.decode(data)
            except protocol.ProtocolError as e:
                raise HarnessError(f"{what}: the contestant sent {e}") from None
            if reply["t"] == "error":
                raise HarnessError(reply["msg"])
            return reply
        if self.proc.sentinel in ready:
            self.proc.join(1)
            raise HarnessError(
                f"{what}: the contestant process died without a result ({forkserver.how_ended(self.proc)})"
            )
        self.kill()
        raise EpisodeTimeout(f"{what}: no reply within its time limit (the contestant process was killed)")

    def kill(self) -> None:
        # Its process group: the contestant leads one of its own (setsid).
        with contextlib.suppress(Exception):
            if self.proc.pid is not None:
                os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(Exception):
            self.proc.kill()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(("close",))
        self.proc.join(CLOSE_WAIT_S)
        self.kill()
        self.proc.join(1)
        with contextlib.suppress(Exception):
            self.conn.close()


not_dumpable = contestant_side.not_dumpable


@dataclass
class _Episode:
    index: int
    name: str
    text: str
    seed: int
    env: Any = None
    obs: Any = None
    policy: Any = None
    rows: list[dict[str, Any]] = field(default_factory=list)
    hop: int = 0
    done: bool = False
    spent_s: float = 0.0
    model_plant: dict[str, Any] | None = None


def load(
    spec: str,
    action_mode: str | None,
    timeout_s: float | None,
    contestant: Contestant | None = None,
) -> tuple[protocol.Loaded, Contestant | None]:
    """The policy loaded and checked: in the referee for a trusted spec (no
    contestant), else in `contestant` (a new one when None), by `timeout_s`."""
    if is_trusted(spec):
        if contestant is not None:
            contestant.close()
        policy = resolve_policy(spec)
        return contestant_side.loaded_info(policy, spec, action_mode), None
    c = contestant or Contestant.start(_limits(timeout_s, 1))
    if c.loaded is not None and c.spec == spec and c.loaded[1] == action_mode:
        return c.loaded[0], c
    c.spec = spec
    try:
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        try:
            reply = c.ask(("load", spec, action_mode), deadline, f"policy {spec}")
        except EpisodeTimeout:
            raise HarnessError(
                f"policy {spec} did not load within {timeout_s} s (its contestant process was killed)"
            ) from None
        try:
            info = protocol.decode_loaded(reply)
        except protocol.ProtocolError as e:
            raise HarnessError(f"policy {spec}: the contestant sent {e}") from None
        _check_loaded(info, spec, action_mode)
    except BaseException:
        c.close()
        raise
    c.loaded = (info, action_mode)
    return info, c


#: A contestant forked at a command's start (`start_early`), for a run whose episodes
#: all fit one chunk: the driver is then its referee, with no forkserver to start.
_EARLY: list[Contestant] = []


def start_early(spec: str) -> None:
    """Forks a contestant for user policy `spec` now, while this process holds nothing
    but its modules and its command line; `take_early` hands it to the pre-flight and to
    a one-chunk run. Nothing for the project's own policies."""
    if is_trusted(spec) or _EARLY:
        return
    c = Contestant.fork()
    c.spec = spec
    _EARLY.append(c)


def take_early(spec: str) -> Contestant | None:
    """The early contestant of `spec`, if there is one still unused (it stays for the
    next taker until `close_early`)."""
    return next((c for c in _EARLY if c.spec == spec), None)


def close_early() -> None:
    """Ends the early contestant, used or not."""
    while _EARLY:
        _EARLY.pop().close()


def _check_loaded(info: protocol.Loaded, spec: str, flag: str | None) -> None:
    """What a contestant says of its policy, checked again here: it is untrusted."""
    if info.action_mode not in ACTION_MODES or (flag is not None and info.action_mode != flag):
        raise HarnessError(f"policy {spec}: the contestant reported action mode {info.action_mode!r}")
    if not set(info.env_kwargs) <= _ENV_KWARGS:
        raise HarnessError(f"policy {spec}: the contestant reported environment arguments {sorted(info.env_kwargs)}")


def _limits(timeout_s: float | None, episodes: int) -> contestant_side.Limits:
    cpu = None if timeout_s is None else int(math.ceil(timeout_s * (episodes + 1))) + 10
    return contestant_side.default_limits(cpu)


def fly(
    jobs: Sequence[tuple[int, str | Mapping[str, Any], int]],
    spec: str,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
    contestant: Contestant | None = None,
) -> list[tuple[int, RunResult]]:
    """The episodes `jobs` ((index, scenario, seed) each) of policy `spec`, as (index,
    RunResult) in job order. Each episode ends with EpisodeTimeout after `timeout_s`
    seconds (None: no limit) of the wall time of the steps it took part in. `contestant`:
    a contestant started before the jobs were known (a referee worker's), closed here."""
    c: Contestant | None = None
    try:
        info, c = load(spec, action_mode, timeout_s, contestant)
        contestant = None  # closed by load for a trusted spec, else it is `c`
        check_held_out(info, spec, [seed for _, _, seed in jobs])
        eps: list[_Episode] = []
        for index, sc, seed in jobs:
            name, text = resolve_scenario(sc)
            ep = _Episode(index, name, text, int(seed))
            ep.model_plant = model_plant_of(text, spec) if model_knows_plant else None
            ep.env = make_env(text, info.action_mode, spec, dict(info.env_kwargs))
            eps.append(ep)
        privileged = info.needs_env
        if c is None:
            _fly_trusted(eps, spec, timeout_s)
        else:
            batches = [eps] if info.fresh else [[e] for e in eps]
            for batch in batches:
                _fly_contestant(batch, spec, c, info, timeout_s)
    finally:
        for p in (contestant, c):
            if p is not None:
                p.close()
                if p in _EARLY:
                    _EARLY.remove(p)
    out = []
    for ep in eps:
        skip = int(json.loads(ep.text).get("skip_hops", 0))
        metrics = compute_metrics(ep.rows, skip, total_hops=len(ep.env.targets))
        ep.env.close()
        out.append(
            (
                ep.index,
                RunResult(
                    ep.name,
                    scenario_hash(ep.text),
                    spec,
                    ep.seed,
                    ep.rows,
                    skip,
                    metrics,
                    info.action_mode,
                    ep.model_plant,
                    privileged,
                ),
            )
        )
    return out


def run_episode(
    scenario_spec: str | Mapping[str, Any],
    policy_spec: str,
    seed: int,
    timeout_s: float | None = None,
    action_mode: str | None = None,
    model_knows_plant: bool = False,
) -> RunResult:
    """One episode of one policy on one scenario, ended with EpisodeTimeout after
    `timeout_s` seconds (None: no limit), in the policy's action mode (`action_mode`:
    the ``--action-mode`` flag, None for the policy's own or metres). With
    `model_knows_plant` a model baseline is told the scenario's plant overrides; by
    default it models the nominal plant. The environment and the metrics are this
    process's; a user policy runs in a contestant process."""
    [(_, result)] = fly([(0, scenario_spec, seed)], policy_spec, timeout_s, action_mode, model_knows_plant)
    return result


def _step(ep: _Episode, action: float) -> None:
    ep.obs, _reward, terminated, truncated, step_info = ep.env.step(action)
    ep.rows.append(hop_row(ep.hop + 1, action, step_info))
    ep.hop += 1
    ep.done = bool(terminated or truncated)


def _fly_trusted(eps: list[_Episode], spec: str, timeout_s: float | None) -> None:
    """The project's own policy, called here, one episode after another."""
    for ep in eps:

        def late(ep: _Episode = ep) -> str:
            return f"policy {spec} did not finish the episode within {timeout_s} s (stopped at hop {ep.hop})"

        with deadline(timeout_s, late):
            policy = resolve_policy(spec, ep.model_plant)
            ep.obs, _ = ep.env.reset(seed=ep.seed)
            if hasattr(policy, "reset"):
                policy.reset()
            pass_env = ep.env if getattr(policy, "needs_env", False) else None
            while not ep.done:
                _step(ep, ask(policy, spec, ep.hop, ep.obs, pass_env))


def _fly_contestant(
    eps: list[_Episode], spec: str, c: Contestant, info: protocol.Loaded, timeout_s: float | None
) -> None:
    """A user policy in its contestant: every live episode's observation in one
    message, its settings back, each episode charged the wall time of every exchange it
    took part in."""
    ids = [ep.index for ep in eps]
    for ep in eps:
        ep.obs, _ = ep.env.reset(seed=ep.seed)
    what = f"policy {spec} on {eps[0].name} seed {eps[0].seed}" if len(eps) == 1 else f"policy {spec}"
    start = time.monotonic()
    deadline = None if timeout_s is None else start + timeout_s
    if info.needs_env:
        groups: dict[tuple[str, str], list[_Episode]] = {}
        for ep in eps:
            groups.setdefault((ep.text, ep.env.action_mode), []).append(ep)
        for (text, mode), group in groups.items():
            c.ask(
                ("reset_env", [e.index for e in group], text, mode, dict(info.env_kwargs), [e.seed for e in group]),
                deadline,
                f"{what} in reset()",
            )
    else:
        c.ask(("reset", ids), deadline, f"{what} in reset()")
    for ep in eps:
        ep.spent_s += time.monotonic() - start
    while True:
        live = [ep for ep in eps if not ep.done]
        if not live:
            return
        obs = [np.asarray(ep.obs, dtype=np.float32) for ep in live]
        states = [ep.env.get_state() for ep in live] if info.needs_env else None
        t0 = time.monotonic()
        deadline = None if timeout_s is None else t0 + max(0.0, timeout_s - max(ep.spent_s for ep in live))
        try:
            reply = c.ask(("act", [ep.index for ep in live], obs, states, [ep.hop for ep in live]), deadline, what)
        except EpisodeTimeout:
            slow = max(live, key=lambda e: e.spent_s)
            raise EpisodeTimeout(
                f"policy {spec} on {slow.name} seed {slow.seed} did not finish the episode within {timeout_s} s "
                f"(stopped at hop {slow.hop}; its contestant process was killed)"
            ) from None
        dt = time.monotonic() - t0
        try:
            actions = protocol.decode_actions(reply, len(live))
        except protocol.ProtocolError as e:
            raise HarnessError(f"policy {spec}: the contestant sent {e}") from None
        for ep, a in zip(live, actions):
            ep.spent_s += dt
            _step(ep, a)
