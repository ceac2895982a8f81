"""File writing: per-hop CSVs and ``summary.json``, published all at once under a lock.

A run's files are written into a fresh sibling directory of ``--out`` and swapped in
whole (see docs/harness.md, Output): a reader sees the old output or the new one,
never a mix, and a killed run leaves the old output in place. One writer at a time
holds a lock file beside ``--out`` with its pid.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import math
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from collections.abc import Set as AbstractSet
from pathlib import Path
from typing import Any

from hopper_env import _core
from hopper_env.bench.episode import CSV_COLUMNS, RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.provenance import git_commit, package_version

#: What ``write_results`` writes into ``--out`` beside its extra files; each command
#: names all it writes (bench/commands/common.py), and anything else there is the
#: user's and makes the harness refuse the directory rather than replace it.
RUN_FILES = frozenset({"summary.json", "table.md"})
#: The per-hop CSVs' directory.
MANAGED_DIR = "csv"

#: Refuses an ``--out`` holding files its writer did not write (``check_written_by``).
OutCheck = Callable[[Path], None]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write to a temporary file beside `path`, then rename over it: an interrupted
    run never leaves a half-written file and never damages the previous one. The file
    gets the umask's usual mode (mkstemp alone would leave it 0600)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def rows_to_csv(rows: Iterable[dict[str, Any]]) -> str:
    lines = [",".join(CSV_COLUMNS)]
    for r in rows:
        cells = []
        for c in CSV_COLUMNS:
            v = r[c]
            cells.append(repr(float(v)) if isinstance(v, float) else str(v))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def summary_record(res: RunResult) -> dict[str, Any]:
    rec = {
        "package_version": package_version(),
        "plant_version": _core.PLANT_VERSION,
        "git_commit": git_commit(),
        "scenario": res.scenario,
        "scenario_hash": res.scenario_hash,
        "policy": res.policy,
        "seed": res.seed,
        "skip_hops": res.skip_hops,
        "action_mode": res.action_mode,
        "metrics": res.metrics,
    }
    if res.model_plant is not None:
        # Only with --model-knows-plant: the plant overrides the model was told.
        rec["model_plant"] = res.model_plant
    return rec


def path_part(name: str) -> str:
    """`name` made safe as part of a file name: no separators, no leading dot."""
    safe = re.sub(r"[^A-Za-z0-9._+=-]", "_", name)
    return re.sub(r"^\.+", lambda m: "_" * len(m.group()), safe)


def csv_name(res: RunResult) -> str:
    """The per-hop CSV's file name of a run."""
    return f"{path_part(res.scenario)}__{path_part(res.policy)}__seed{res.seed}.csv"


def _strict(value: Any) -> Any:
    """`value` with every non-finite float as None: JSON has no NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    return value


def strict_json(value: Any) -> Any:
    """`value` with every non-finite float as None, for strict JSON."""
    return _strict(value)


def result_files(results: Sequence[RunResult], per_hop: bool = True) -> tuple[dict[str, str | bytes], dict[str, Any]]:
    """The per-hop CSVs (unless not `per_hop`) and ``summary.json`` of `results` by
    relative path, and the summary."""
    files: dict[str, str | bytes] = {}
    records = []
    for r in results:
        if per_hop:
            files[f"{MANAGED_DIR}/{csv_name(r)}"] = rows_to_csv(r.rows)
        records.append(summary_record(r))
    summary = _strict({"runs": records})
    files["summary.json"] = summary_json(records)
    return files, summary


def summary_json(records: Sequence[dict[str, Any]]) -> str:
    """``summary.json``'s text: strict JSON, every non-finite number as null."""
    return json.dumps(_strict({"runs": list(records)}), indent=2, allow_nan=False) + "\n"


def write_results(
    results: Sequence[RunResult],
    out: Path,
    extra: Mapping[str, str | bytes] | None = None,
    check: OutCheck | None = None,
) -> dict[str, Any]:
    """Publishes the CSVs, ``summary.json`` and the `extra` files as `out`; the summary.
    `check` as for ``publish``."""
    files, summary = result_files(results)
    publish(out, {**files, **(extra or {})}, check)
    return summary


# --- The lock ---------------------------------------------------------------------


def lock_path(out: Path) -> Path:
    """The lock file of an output directory: beside it, so that it outlives the swap
    (of the absolute path: ``--out .`` has no name, and its lock would fall inside it)."""
    out = Path(os.path.abspath(out))
    return out.parent / f".{out.name}.lock"


@contextlib.contextmanager
def locked(out: Path, check: OutCheck | None = None) -> Iterator[None]:
    """Holds the lock of `out`; a second writer gets a HarnessError naming the holder's pid.
    `check` refuses an `out` holding files the command did not write (default: those
    of ``write_results`` without extra files).

    The lock is an flock on the lock file, so that a writer that died (even by SIGKILL)
    leaves no lock behind, only a file that the next writer takes over.
    """
    import fcntl

    out = Path(os.path.abspath(out))
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise HarnessError(
                f"{out} is being written by another hopper-bench (pid {holder}); "
                f"wait for it or choose another --out (lock file {path})"
            ) from None
        # The previous holder may have removed the file between our open and flock.
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        _recover(out)
        (check or writes(RUN_FILES))(out)
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        os.close(fd)


# --- Publishing -------------------------------------------------------------------


def _siblings(out: Path, kind: str) -> list[Path]:
    """Work directories of earlier writers of `out` ("new" or "old"), e.g. left by a kill."""
    if not out.parent.is_dir():
        return []
    prefix = f".{out.name}.{kind}-"
    return sorted(p for p in out.parent.iterdir() if p.name.startswith(prefix))


def _recover(out: Path) -> None:
    """Completes or undoes a swap a killed writer left half-done, and removes its work
    directories. Called under the lock, so no other writer is using them."""
    old = _siblings(out, "old")
    if old and not out.exists():
        os.rename(old[-1], out)  # the kill fell between the two renames of the fallback
    for p in _siblings(out, "old") + _siblings(out, "new"):
        shutil.rmtree(p, ignore_errors=True)


def stale_temp(name: str) -> str:
    """The file an atomic_write temp file (``.<name>.<random>.tmp``) was for, else ""."""
    m = re.fullmatch(r"\.(.+)\.[^.]+\.tmp", name)
    return m.group(1) if m else ""


def check_written_by(out: Path, files: AbstractSet[str], dirs: Mapping[str, str], writer: str = "hopper-bench") -> None:
    """Refuses an `out` that holds anything but `files` and the directories `dirs`
    (name -> the suffix of every file in it), or their atomic_write temp files:
    replacing the directory would lose it. `writer` names the command in the error."""
    if not out.exists():
        return
    if not out.is_dir():
        raise HarnessError(f"--out {out} is a file, not a directory")
    for p in sorted(out.iterdir()):
        ours = p.is_file() and (p.name in files or stale_temp(p.name) in files)
        ext = dirs.get(p.name)
        if ext is not None and p.is_dir():
            ours = all(q.is_file() and (q.suffix == ext or stale_temp(q.name).endswith(ext)) for q in p.iterdir())
        if not ours:
            raise HarnessError(
                f"--out {out} holds '{p.relative_to(out)}', which {writer} did not write; "
                "choose a new or empty directory"
            )


def writes(files: Iterable[str]) -> OutCheck:
    """The check of a writer of `files` and per-hop CSVs under ``csv/``."""
    names = frozenset(files)

    def check(out: Path) -> None:
        check_written_by(out, names, {MANAGED_DIR: ".csv"})

    return check


def publish(out: Path, files: Mapping[str, str | bytes], check: OutCheck | None = None) -> None:
    """Makes `out` hold exactly `files` (relative path -> content), all at once.
    `check` refuses an `out` holding what its writer did not write (default: anything
    but `files`, ``summary.json``, ``table.md`` and ``csv/``).

    The caller holds ``locked(out)``.
    """
    out = Path(os.path.abspath(out))  # as locked(): ``.`` has no name to swap beside
    (check or writes(RUN_FILES | {f for f in files if "/" not in f}))(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    new = out.parent / f".{out.name}.new-{os.getpid()}"
    shutil.rmtree(new, ignore_errors=True)
    try:
        os.mkdir(new)
        for rel, data in files.items():
            path = new / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "xb") as f:
                f.write(data.encode() if isinstance(data, str) else data)
                f.flush()
                os.fsync(f.fileno())
        _swap_in(new, out)
    finally:
        shutil.rmtree(new, ignore_errors=True)


def _swap_in(new: Path, out: Path) -> None:
    """Puts directory `new` at `out`; afterwards `new` holds the old output, if any."""
    if not out.exists():
        os.rename(new, out)
        return
    if _exchange(new, out):
        return
    # Without an atomic exchange: two renames, undone by _recover if killed between.
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    os.rename(out, old)
    os.rename(new, out)
    os.rename(old, new)


def _exchange(a: Path, b: Path) -> bool:
    """Swaps two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))
