"""Input files opened with a type and size check (docs/harness.md, Guarantees): a file
a user names (a scenario, a baseline or compared ``summary.json``, a tuned parameter
file, an actor ``.npz``, an SB3 zip, ``train.json``) must be a regular file no larger
than the cap of its kind, so that a FIFO cannot hang a command and ``/dev/zero`` or a
huge file is not read whole; anything else is one ValueError naming the file, what it
is and the cap."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

MIB = 2**20
#: Largest scenario JSON file: the shipped ones are about 1 KiB; a profile of ten
#: thousand segments still fits.
SCENARIO_BYTES_MAX = 1 * MIB
#: Largest ``summary.json`` read as a baseline or by ``compare``: the leaderboard's
#: (about 3 MiB, the largest the harness writes) twenty times over.
SUMMARY_BYTES_MAX = 64 * MIB
#: Largest small JSON file of parameters (a tuned parameter file, ``train.json``, a
#: ``--config``): the shipped ones are a few KiB.
PARAMS_BYTES_MAX = 1 * MIB
#: Largest actor ``.npz`` (about 30 KiB shipped); its entries are bounded again, one by
#: one, by ``learned.ENTRY_BYTES_MAX``.
ACTOR_BYTES_MAX = 256 * MIB
#: Largest SB3 model zip (about 300 KiB shipped); it is read whole by SB3.
SB3_BYTES_MAX = 256 * MIB

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _check(st: os.stat_result, p: Path, what: str, cap: int) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{what} {p} is {_kind(st.st_mode)}, not a regular file")
    if st.st_size > cap:
        raise ValueError(f"{what} {p} is {st.st_size} bytes, more than the cap of {cap} bytes")


def open_regular(path: str | os.PathLike[str], what: str, cap: int) -> BinaryIO:
    """`path` opened for reading in binary, once it is known to be a regular file of at
    most `cap` bytes: checked before the open (a device is never opened) and again on
    the open descriptor (nothing can be swapped in between). Opened non-blocking, so
    that a FIFO put in its place meanwhile is refused rather than waited on."""
    p = Path(path)
    try:
        _check(os.stat(p), p, what, cap)
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise ValueError(f"cannot read {what} {p}: {e.strerror or e}") from None
    try:
        _check(os.fstat(fd), p, what, cap)
        # Regular files ignore O_NONBLOCK; reads block as usual.
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], what: str, cap: int) -> bytes:
    """The bytes of the regular file `path`, at most `cap` of them (see
    `open_regular`); a file that grew past the cap while read is refused as well."""
    with open_regular(path, what, cap) as f:
        try:
            data = f.read(cap + 1)
        except OSError as e:
            raise ValueError(f"cannot read {what} {Path(path)}: {e.strerror or e}") from None
    if len(data) > cap:
        raise ValueError(f"{what} {Path(path)} is more than the cap of {cap} bytes")
    return data


def read_text(path: str | os.PathLike[str], what: str, cap: int) -> str:
    """The UTF-8 text of the regular file `path` (see `read_bytes`)."""
    data = read_bytes(path, what, cap)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{what} {Path(path)} is not UTF-8 text (byte {e.start})") from None
