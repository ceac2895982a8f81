"""The contestant side: the worker process that imports and calls one policy, and sees
nothing but observations (docs/harness.md, The referee and the contestant).

A contestant serves one policy spec for its whole life (never another's), one policy
instance per episode. It holds no environment, snapshot, scenario or target: it is sent
float32 observations and returns settings (protocol.py); a privileged policy (one that
declares ``needs_env``) is also sent a copy of its episodes' simulator to read, and is
marked as such on every board. Before any user code runs the process

- leaves the referee's session (so that the referee kills it and every child it makes as
  one process group) and dies with the referee (PR_SET_PDEATHSIG);
- writes its stdout to its stderr, so that a policy's prints never reach the verdict
  lines, and closes every inherited descriptor but the pipe and stderr;
- takes resource limits (`limits`): address space, CPU seconds, processes;
- on Linux x86_64 and aarch64, installs a seccomp filter that fails with EPERM every
  call that signals or traces another process (kill, tkill, tgkill, rt_sigqueueinfo,
  rt_tgsigqueueinfo, pidfd_send_signal, pidfd_getfd, ptrace, process_vm_readv/writev),
  that makes a process rather than a thread (fork, vfork, clone without CLONE_THREAD;
  clone3 answers ENOSYS, so that the C library makes threads with clone), and that
  opens an AF_UNIX socket (the forkserver's would make an unfiltered process); and it
  drops CAP_SYS_PTRACE, the referee and the driver being not dumpable. So it cannot
  stop, signal, trace or read the referee or the driver, nor leave a child behind.
  Where the filter cannot be installed, `install_seccomp` says why (`FILTER_STATUS`).

It can still read any file, write any file its user may, use the network and the
machine's CPU and memory within its limits: the harness writes its outputs from the
referee's rows after the contestant has ended (docs/harness.md, Guarantees).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import os
import platform
import resource
import signal
import struct
import sys
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from hopper_env.bench import protocol
from hopper_env.bench.forkserver import flush

_PR_SET_PDEATHSIG = 1
_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_SECCOMP = 22
_SECCOMP_MODE_FILTER = 2
_SECCOMP_RET_ALLOW = 0x7FFF0000
_SECCOMP_RET_ERRNO = 0x00050000
_EPERM = 1
_CAP_SYS_PTRACE = 19


@dataclasses.dataclass(frozen=True)
class _Syscalls:
    """One architecture's numbers for the filter (`_seccomp_program`)."""

    audit_arch: int
    #: Refused outright: signalling or tracing another process, forking.
    denied: tuple[int, ...]
    #: Refused unless ``args[0]`` has CLONE_THREAD: a new process, not a thread.
    clone: int
    #: Answered ENOSYS, so that the C library falls back to ``clone``.
    clone3: int
    #: Refused for AF_UNIX (``args[0]``): the forkserver's socket would start an
    #: unfiltered process.
    sockets: tuple[int, ...]


_SYSCALLS: dict[str, _Syscalls] = {
    "x86_64": _Syscalls(
        0xC000003E,
        # kill tkill tgkill rt_sigqueueinfo rt_tgsigqueueinfo ptrace process_vm_readv
        # process_vm_writev pidfd_send_signal pidfd_getfd fork vfork
        (62, 200, 234, 129, 297, 101, 310, 311, 424, 438, 57, 58),
        56,
        435,
        (41, 53),
    ),
    "aarch64": _Syscalls(
        0xC00000B7,
        # kill tkill tgkill rt_sigqueueinfo rt_tgsigqueueinfo ptrace process_vm_readv
        # process_vm_writev pidfd_send_signal pidfd_getfd (no fork or vfork: clone)
        (129, 130, 131, 138, 240, 117, 270, 271, 424, 438),
        220,
        435,
        (198, 199),
    ),
}

_CLONE_THREAD = 0x00010000
_AF_UNIX = 1
_ENOSYS = 38


@dataclasses.dataclass(frozen=True)
class Limits:
    """A contestant's resource limits (None: not limited): address space in bytes, CPU
    seconds, and processes of its user (the kernel does not apply the last to root)."""

    address_space_bytes: int | None = None
    cpu_seconds: int | None = None
    processes: int | None = None


def default_limits(cpu_seconds: int | None = None) -> Limits:
    """Address space: the machine's physical memory (a policy that asks for more fails
    with MemoryError rather than swapping the machine); `cpu_seconds` as given."""
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        mem = None
    return Limits(address_space_bytes=mem, cpu_seconds=cpu_seconds, processes=4096)


def _apply_limits(limits: Limits) -> None:
    for what, value in (
        (resource.RLIMIT_AS, limits.address_space_bytes),
        (resource.RLIMIT_CPU, limits.cpu_seconds),
        (resource.RLIMIT_NPROC, limits.processes),
    ):
        if value is None:
            continue
        with contextlib.suppress(ValueError, OSError):
            _, hard = resource.getrlimit(what)
            v = value if hard == resource.RLIM_INFINITY else min(value, hard)
            resource.setrlimit(what, (v, hard))


def _seccomp_program(s: _Syscalls) -> bytes:
    """The BPF program of the module docstring for one architecture (on another
    architecture, which the first check catches, every call is refused)."""
    ld_abs, jeq, jset, ret = 0x20, 0x15, 0x45, 0x06
    prog: list[tuple[int, Any, Any, int]] = []  # (code, true label, false label, k)

    def at(label: str) -> None:
        prog.append((-1, label, None, 0))

    def arg0() -> None:  # seccomp_data.args[0], low 32 bits
        prog.append((ld_abs, 0, 0, 16))

    prog.append((ld_abs, 0, 0, 4))
    prog.append((jeq, 0, "eperm", s.audit_arch))
    prog.append((ld_abs, 0, 0, 0))
    if s.audit_arch == 0xC000003E:
        prog.append((jset, "eperm", 0, 0x40000000))  # the x32 ABI's numbers
    for nr in s.denied:
        prog.append((jeq, "eperm", 0, nr))
    prog.append((jeq, "clone", 0, s.clone))
    prog.append((jeq, "enosys", 0, s.clone3))
    for nr in s.sockets:
        prog.append((jeq, "socket", 0, nr))
    prog.append((ret, 0, 0, _SECCOMP_RET_ALLOW))
    at("clone")
    arg0()
    prog.append((jset, "allow", "eperm", _CLONE_THREAD))
    at("socket")
    arg0()
    prog.append((jeq, "eperm", "allow", _AF_UNIX))
    at("allow")
    prog.append((ret, 0, 0, _SECCOMP_RET_ALLOW))
    at("eperm")
    prog.append((ret, 0, 0, _SECCOMP_RET_ERRNO | _EPERM))
    at("enosys")
    prog.append((ret, 0, 0, _SECCOMP_RET_ERRNO | _ENOSYS))
    # Labels to instruction indices, then relative jumps.
    labels: dict[str, int] = {}
    code: list[tuple[int, Any, Any, int]] = []
    for ins in prog:
        if ins[0] == -1:
            labels[ins[1]] = len(code)
        else:
            code.append(ins)

    def rel(target: Any, pc: int) -> int:
        if isinstance(target, str):
            off = labels[target] - pc - 1
            if not 0 <= off < 256:
                raise AssertionError(f"seccomp jump of {off}")
            return off
        return int(target)

    return b"".join(struct.pack("HBBI", op, rel(jt, pc), rel(jf, pc), k) for pc, (op, jt, jf, k) in enumerate(code))


def _libc() -> Any:
    return ctypes.CDLL(None, use_errno=True)


def install_seccomp() -> str | None:
    """The filter of the module docstring; None when installed, else why not."""
    if sys.platform != "linux":
        return f"no seccomp on {sys.platform}"
    entry = _SYSCALLS.get(platform.machine())
    if entry is None:
        return f"no seccomp filter for {platform.machine()}"
    code = _seccomp_program(entry)
    n = len(code) // 8
    buf = ctypes.create_string_buffer(code, len(code))

    class SockFprog(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]

    fprog = SockFprog(n, ctypes.cast(buf, ctypes.c_void_p))
    libc = _libc()
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        return f"prctl(PR_SET_NO_NEW_PRIVS) failed: {os.strerror(ctypes.get_errno())}"
    if libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.byref(fprog), 0, 0) != 0:
        return f"prctl(PR_SET_SECCOMP) failed: {os.strerror(ctypes.get_errno())}"
    return None


def drop_ptrace_capability() -> None:
    """CAP_SYS_PTRACE out of this process's effective and permitted sets (and its
    bounding set): with the referee and the driver not dumpable, /proc/PID/mem of either
    is then closed to it."""
    if sys.platform != "linux":
        return
    libc = _libc()
    with contextlib.suppress(Exception):
        libc.prctl(24, _CAP_SYS_PTRACE, 0, 0, 0)  # PR_CAPBSET_DROP
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this process
    data = (ctypes.c_uint32 * 6)()  # two {effective, permitted, inheritable}
    with contextlib.suppress(Exception):
        if libc.capget(header, data) == 0:
            mask = ~(1 << _CAP_SYS_PTRACE) & 0xFFFFFFFF
            data[0] &= mask
            data[1] &= mask
            data[2] &= mask
            libc.capset(header, data)


def not_dumpable() -> None:
    """This process (the referee, the driver) closed to ptrace and /proc/PID/mem from a
    process of the same user without CAP_SYS_PTRACE."""
    if sys.platform == "linux":
        with contextlib.suppress(Exception):
            _libc().prctl(4, 0, 0, 0, 0)  # PR_SET_DUMPABLE


def _close_inherited(keep: set[int]) -> None:
    with contextlib.suppress(Exception):
        fds = [int(f) for f in os.listdir("/proc/self/fd")]
        for fd in fds:
            if fd > 2 and fd not in keep:
                with contextlib.suppress(OSError):
                    os.close(fd)


def harden(conn: Connection, limits: Limits) -> str | None:
    """The process set up as the module docstring says, before any user code; returns
    why the seccomp filter is not installed (None when it is)."""
    with contextlib.suppress(OSError):
        os.setsid()
    if sys.platform == "linux":
        with contextlib.suppress(Exception):
            _libc().prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() == 1:  # the referee died before the death signal was set
        os._exit(1)
    os.dup2(2, 1)
    _close_inherited({conn.fileno()})
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _apply_limits(limits)
    drop_ptrace_capability()
    return install_seccomp()


def serve(conn: Connection, limits: Limits) -> None:
    """The contestant's life: hardened, then messages in, replies out, until ``close``
    or the pipe ends; it leaves with os._exit, so that a thread the policy started cannot
    keep it alive."""
    harden(conn, limits)
    from hopper_env.bench.errors import HarnessError
    from hopper_env.bench.policies import describe

    state = _State()
    while True:
        try:
            msg = conn.recv()
        except BaseException:
            os._exit(0)
        if not isinstance(msg, tuple) or not msg or msg[0] == "close":
            flush()
            os._exit(0)
        try:
            reply = state.handle(msg)
        except HarnessError as e:
            reply = protocol.error_reply(str(e))
        except BaseException as e:  # SystemExit or anything else of the policy's
            reply = protocol.error_reply(f"policy {state.spec} failed: {describe(e)}")
        flush()
        try:
            conn.send_bytes(reply)
        except BaseException:
            os._exit(1)


def loaded_info(policy: Any, spec: str, flag: str | None, fresh: bool = True) -> protocol.Loaded:
    """What a loaded policy declares, checked: its action mode (with the
    ``--action-mode`` flag), its environment arguments, its ``train_seeds`` and
    ``needs_env``; the referee's own policies are described by the same function."""
    from hopper_env.bench.action_mode import env_kwargs, policy_action_mode
    from hopper_env.bench.errors import HarnessError
    from hopper_env.bench.seeds import seed_set

    mode = policy_action_mode(policy, spec, flag)
    kw = env_kwargs(policy, spec, mode)
    try:
        seeds = tuple(sorted(seed_set(getattr(policy, "train_seeds", ()), "train_seeds")))
    except ValueError as e:
        raise HarnessError(f"policy {spec}: {e}") from None
    return protocol.Loaded(mode, kw, seeds, getattr(policy, "needs_env", False) is True, fresh)


class _State:
    """The policy factory, the per-episode instances and, for a privileged policy, the
    per-episode copies of the simulator."""

    def __init__(self) -> None:
        self.spec = "?"
        self.factory: Callable[[], Any] | None = None
        self.policies: dict[int, Any] = {}
        self.envs: dict[int, Any] = {}
        self.needs_env = False

    def handle(self, msg: tuple[Any, ...]) -> bytes:
        kind = msg[0]
        if kind == "load":
            return self._load(msg[1], msg[2])
        if kind == "reset":
            self._reset(msg[1])
            return protocol.ok_reply()
        if kind == "reset_env":
            self._reset_env(*msg[1:])
            return protocol.ok_reply()
        if kind == "act":
            return protocol.actions_reply(self._act(msg[1], msg[2], msg[3], msg[4]))
        raise ValueError(f"unknown message {kind!r}")

    def _load(self, spec: str, flag: str | None) -> bytes:
        from hopper_env.bench.policies import resolve_policy

        self.spec = spec
        first = resolve_policy(spec)
        second = resolve_policy(spec)
        fresh = second is not first
        info = loaded_info(first, spec, flag, fresh)
        self.needs_env = info.needs_env
        spare = [second, first]

        def make() -> Any:
            # The objects made at load serve the first episodes.
            if not fresh:
                return first
            return spare.pop() if spare else resolve_policy(spec)

        self.factory = make
        return protocol.load_reply(info)

    def _reset(self, ids: list[int]) -> None:
        from hopper_env.bench.errors import HarnessError
        from hopper_env.bench.policies import describe

        assert self.factory is not None
        for i in ids:
            policy = self.factory()
            self.policies[i] = policy
            if hasattr(policy, "reset"):
                try:
                    policy.reset()
                except HarnessError:
                    raise
                except BaseException as e:
                    raise HarnessError(f"policy {self.spec} failed in reset(): {describe(e)}") from None

    def _reset_env(self, ids: list[int], text: str, mode: str, kwargs: dict[str, Any], seeds: list[int]) -> None:
        from hopper_env.bench.episode import make_env

        self._reset(ids)
        for i, seed in zip(ids, seeds):
            # The copy is built as the referee builds its own (episode.make_env).
            env = make_env(text, mode, self.spec, dict(kwargs))
            env.reset(seed=seed)
            self.envs[i] = env

    def _act(self, ids: list[int], obs: Any, states: list[str] | None, hops: list[int]) -> list[float]:
        from hopper_env.bench.episode import ask

        out = []
        for k, i in enumerate(ids):
            policy = self.policies[i]
            env = None
            if states is not None:
                env = self.envs[i]
                env.set_state(states[k])
            action = ask(policy, self.spec, hops[k], obs[k], env)
            out.append(action)
        return out
