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
import hashlib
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

#: The manifest in every output directory: the harness's token, the writer's family
#: and one line per file written (docs/harness.md, Output files: ownership).
MANIFEST = ".hopper-bench-manifest.jsonl"
TOKEN = "hopper-bench-output"
MANIFEST_FORMAT = "hopper_env.manifest/1"
#: Work directories beside ``--out`` are named ``.<out>.<WORK>-new-<pid>`` /
#: ``-old-<pid>``: the token in the name keeps the clean-up off a user's ``.<out>.old-2023``.
WORK = "hopper-bench"
#: Per-hop CSV names (``csv_name``): what a directory written before manifests may hold in ``csv/``.
CSV_NAME = re.compile(r"[A-Za-z0-9._+=-]+__[A-Za-z0-9._+=-]+__seed\d+\.csv")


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
    if res.privileged:
        # The policy read the simulator: the privileged track (docs/harness.md).
        rec["privileged"] = True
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
    check: Owner | None = None,
) -> dict[str, Any]:
    """Publishes the CSVs, ``summary.json`` and the `extra` files as `out`; the summary.
    `check` as for ``publish``."""
    files, summary = result_files(results)
    publish(out, {**files, **(extra or {})}, check)
    return summary


# --- Ownership --------------------------------------------------------------------


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def manifest_header(family: str) -> str:
    """The manifest's first line: the token and the writer's family."""
    return json.dumps({"token": TOKEN, "format": MANIFEST_FORMAT, "writer": family}) + "\n"


def manifest_line(rel: str, data: str | bytes) -> str:
    """One written file's manifest line: its path in the directory and its digest."""
    raw = data.encode() if isinstance(data, str) else data
    return json.dumps({"path": rel, "sha256": digest(raw)}) + "\n"


def read_manifest(out: Path) -> tuple[str, dict[str, set[str]]] | None:
    """The writer's family and, by path, every digest the manifest of directory `out`
    lists (a path rewritten in place has several); None without a manifest of ours."""
    return read_manifest_file(out / MANIFEST)


def read_manifest_file(path: Path) -> tuple[str, dict[str, set[str]]] | None:
    """As ``read_manifest``, of the manifest file `path`. A torn last line (a kill
    while appending) is skipped."""
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    try:
        head = json.loads(lines[0])
        if head.get("token") != TOKEN or not isinstance(head.get("writer"), str):
            return None
    except (ValueError, IndexError, AttributeError):
        return None
    listed: dict[str, set[str]] = {}
    for ln in lines[1:]:
        try:
            rec = json.loads(ln)
            listed.setdefault(str(rec["path"]), set()).add(str(rec["sha256"]))
        except (ValueError, KeyError, TypeError):
            continue
    return head["writer"], listed


def record(out: Path, family: str, rel: str, data: str | bytes) -> None:
    """Lists `rel` with `data`'s digest in the manifest of `out`, before the file is
    written: a kill between the two leaves a listed name, never an unlisted file."""
    path = out / MANIFEST
    out.mkdir(parents=True, exist_ok=True)
    fresh = not path.exists()
    with open(path, "a") as f:
        if fresh:
            f.write(manifest_header(family))
        f.write(manifest_line(rel, data))
        f.flush()
        os.fsync(f.fileno())


def adopt(out: Path, family: str) -> None:
    """Lists every file of `out`, a directory written before manifests existed (accepted
    by its writer's ``Owner``), in a new manifest of `family`, so that a writer adding
    files one by one (``sweep``, ``train``, ``zoo``) leaves none of them unlisted. The
    caller holds ``locked(out)``."""
    out = resolve_out(out)
    if not out.is_dir() or read_manifest(out) is not None:
        return
    for p in sorted(q for q in out.rglob("*") if q.is_file() and not q.is_symlink() and q.name != MANIFEST):
        record(out, family, str(p.relative_to(out)), p.read_bytes())


def write_listed(out: Path, family: str, rel: str, data: str | bytes) -> None:
    """Writes `rel` under `out` atomically, listed in the manifest first (``record``)."""
    record(out, family, rel, data)
    atomic_write(out / rel, data)


def _is_ours(p: Path, rel: str, listed: Mapping[str, set[str]]) -> bool:
    if p.is_symlink() or not p.is_file():
        return False
    if rel in listed:
        return digest(p.read_bytes()) in listed[rel]
    # An atomic_write temp file of a listed file, left by a kill.
    tmp = stale_temp(p.name)
    return bool(tmp) and str(Path(rel).parent / tmp).removeprefix("./") in listed


def resolve_out(out: Path) -> Path:
    """`out` made absolute (``--out .`` has no name to swap or lock beside) and, when it
    is a symlink to a directory, followed: its target is written, the link kept."""
    out = Path(os.path.abspath(out))
    return Path(os.path.realpath(out)) if out.is_symlink() else out


class Owner:
    """The writer of an output directory: its family (``run``, ``score``, ``sweep``;
    ``run``, ``reproduce`` and ``leaderboard`` share one) and, for a directory written
    before manifests existed, the names it wrote (`files`, and `dirs`: name -> pattern
    of every file in it) and its key file `key` (``name:field``: a JSON object with that
    field), which such a directory must hold. `kept`: names of files that other tools
    write at the top of this writer's directory (``results/paper/``'s research outputs):
    accepted whatever they hold, never replaced, carried over by ``publish``. Calling it
    refuses an `out` it may not overwrite (docs/harness.md, Output files)."""

    def __init__(
        self, family: str, files: Iterable[str], dirs: Mapping[str, str], key: str, kept: Iterable[str] = ()
    ) -> None:
        self.family = family
        self.files = frozenset(files)
        self.dirs = dict(dirs)
        self.key = key
        self.kept = frozenset(kept)

    def kept_files(self, out: Path) -> list[Path]:
        """The `kept` files `out` holds (regular files, not symlinks)."""
        return [out / n for n in sorted(self.kept) if (out / n).is_file() and not (out / n).is_symlink()]

    def __call__(self, out: Path) -> None:
        out = resolve_out(out)
        if not out.exists():
            return
        if not out.is_dir():
            raise HarnessError(f"--out {out} is a file, not a directory")
        skip = {MANIFEST, *(p.name for p in self.kept_files(out))}
        found = sorted(p for p in out.rglob("*") if p.name not in skip or p.parent != out)
        files = [p for p in found if not p.is_dir() or p.is_symlink()]
        if not files:
            return
        man = read_manifest(out)
        if man is None:
            self._legacy(out)
            return
        family, listed = man
        if family != self.family:
            raise HarnessError(
                f"--out {out} holds the output of hopper-bench {family}, not of {self.family}; "
                "choose a new or empty directory"
            )
        for p in files:
            rel = str(p.relative_to(out))
            if not _is_ours(p, rel, listed):
                raise HarnessError(
                    f"--out {out} holds '{rel}', which hopper-bench did not write (or it was changed since); "
                    "choose a new or empty directory"
                )

    def _legacy(self, out: Path) -> None:
        """A directory without a manifest (written before manifests existed): accepted
        only when it holds its key file and nothing but the names this writer writes."""
        check_written_by(out, self.files | self.kept, self.dirs, f"hopper-bench {self.family}")
        name, _, field = self.key.partition(":")
        try:
            doc = json.loads((out / name).read_text())
            ok = isinstance(doc, dict) and field in doc
        except (OSError, ValueError):
            ok = False
        if not ok:
            first = next(str(p.relative_to(out)) for p in sorted(out.rglob("*")) if not p.is_dir())
            raise HarnessError(
                f"--out {out} holds '{first}' but no manifest and no hopper-bench {name}, so hopper-bench "
                "did not write it; choose a new or empty directory"
            )


def sidecar(path: Path) -> Path:
    """The manifest of a file output (``tune --out X.json``): ``.X.hopper-bench-manifest.jsonl`` beside it."""
    return path.parent / f".{path.stem}{MANIFEST}"


class FilesOwner:
    """The writer of files beside each other (``tune``: ``X.json``, ``X.csv``, ``X.png``),
    listed in a manifest beside them (``sidecar``). Calling it on the first path refuses
    to overwrite any of them it did not write; one written before manifests existed is
    accepted when ``X.json`` holds the JSON object field `key` names."""

    def __init__(self, family: str, suffixes: Sequence[str], key: str) -> None:
        self.family = family
        self.suffixes = tuple(suffixes)
        self.key = key

    def paths(self, out: Path) -> list[Path]:
        return [out.with_suffix(s) for s in self.suffixes]

    def __call__(self, out: Path) -> None:
        out = resolve_out(out)
        existing = [p for p in self.paths(out) if p.exists() or p.is_symlink()]
        if not existing:
            return
        man = read_manifest_file(sidecar(out))
        if man is not None:
            family, listed = man
            ok = family == self.family and all(_is_ours(p, p.name, listed) for p in existing)
        else:
            try:
                doc = json.loads(out.read_text())
                ok = isinstance(doc, dict) and self.key in doc and all(p.is_file() for p in existing)
            except (OSError, ValueError):
                ok = False
        if not ok:
            names = ", ".join(p.name for p in existing)
            raise HarnessError(
                f"--out {out}: {names} in {out.parent} were not written by hopper-bench {self.family} "
                "(or were changed since); choose another --out"
            )

    def write(self, out: Path, files: Mapping[str, str | bytes]) -> None:
        """Writes `files` (suffix -> content), each listed in the sidecar manifest first."""
        out = resolve_out(out)
        path = sidecar(out)
        lines = manifest_header(self.family) + "".join(
            manifest_line(out.with_suffix(s).name, d) for s, d in files.items()
        )
        old = path.read_text() if read_manifest_file(path) is not None else ""
        atomic_write(path, lines + "".join(old.splitlines(keepends=True)[1:]))
        for suffix, data in files.items():
            atomic_write(out.with_suffix(suffix), data)


# --- The lock ---------------------------------------------------------------------


def lock_path(out: Path) -> Path:
    """The lock file of an output: beside it (of its absolute path), so that it outlives the swap."""
    out = resolve_out(out)
    return out.parent / f".{out.name}.lock"


@contextlib.contextmanager
def locked(out: Path, check: OutCheck | None = None) -> Iterator[None]:
    """Holds the lock of `out`; a second writer gets a HarnessError naming the holder's pid.
    `check` refuses an `out` holding files the command did not write (default: those
    of ``write_results`` without extra files). Commands take it before any work.

    The lock is an flock on the lock file, so that a writer that died (even by SIGKILL)
    leaves no lock behind, only a file that the next writer takes over.
    """
    import fcntl

    out = resolve_out(out)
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
    """Work directories of earlier writers of `out` ("new" or "old"), e.g. left by a
    kill: only those named with the harness's token and a pid, and (a "new" one) holding
    a manifest of ours, so a user's ``.<out>.old-2023`` is never touched."""
    if not out.parent.is_dir():
        return []
    pat = re.compile(re.escape(f".{out.name}.{WORK}-{kind}-") + r"\d+")
    found = sorted(p for p in out.parent.iterdir() if pat.fullmatch(p.name) and p.is_dir() and not p.is_symlink())
    if kind == "new":
        found = [p for p in found if read_manifest(p) is not None]
    return found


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
    (name -> a pattern every file name in it matches), or their atomic_write temp
    files: replacing the directory would lose it. `writer` names the command in the error."""
    if not out.exists():
        return
    if not out.is_dir():
        raise HarnessError(f"--out {out} is a file, not a directory")
    for p in sorted(out.iterdir()):
        ours = p.is_file() and not p.is_symlink() and (p.name in files or stale_temp(p.name) in files)
        pat = dirs.get(p.name)
        if pat is not None and p.is_dir() and not p.is_symlink():
            bad = [q for q in sorted(p.iterdir()) if not _named(q, pat)]
            if bad:
                p = bad[0]
            else:
                ours = True
        if not ours:
            raise HarnessError(
                f"--out {out} holds '{p.relative_to(out)}', which {writer} did not write; "
                "choose a new or empty directory"
            )


def _named(q: Path, pat: str) -> bool:
    return (
        q.is_file()
        and not q.is_symlink()
        and (re.fullmatch(pat, q.name) is not None or re.fullmatch(pat, stale_temp(q.name)) is not None)
    )


def writes(files: Iterable[str], family: str = "run", kept: Iterable[str] = ()) -> Owner:
    """The writer of `files` and per-hop CSVs under ``csv/`` (key file ``summary.json``),
    keeping other tools' `kept` files (``Owner``)."""
    return Owner(family, files, {MANAGED_DIR: CSV_NAME.pattern}, "summary.json:runs", kept)


def publish(out: Path, files: Mapping[str, str | bytes], check: Owner | None = None) -> None:
    """Makes `out` hold exactly `files` (relative path -> content) and their manifest,
    all at once, and the writer's `kept` files as they were (not in the manifest).
    `check` refuses an `out` holding what its writer did not write (default: a
    ``run``'s ``summary.json``, ``table.md``, ``csv/`` and `files`).

    The caller holds ``locked(out)``.
    """
    out = resolve_out(out)
    owner = check or writes(RUN_FILES | {f for f in files if "/" not in f})
    owner(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    new = out.parent / f".{out.name}.{WORK}-new-{os.getpid()}"
    shutil.rmtree(new, ignore_errors=True)
    try:
        os.mkdir(new)
        # The manifest first: it is the token that lets _recover remove this directory.
        manifest = manifest_header(owner.family) + "".join(manifest_line(r, d) for r, d in files.items())
        for rel, data in {MANIFEST: manifest, **files}.items():
            path = new / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "xb") as f:
                f.write(data.encode() if isinstance(data, str) else data)
                f.flush()
                os.fsync(f.fileno())
        for p in owner.kept_files(out) if out.exists() else []:
            if p.name not in files:
                shutil.copy2(p, new / p.name)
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
    old = out.parent / f".{out.name}.{WORK}-old-{os.getpid()}"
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
