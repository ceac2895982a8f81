"""Check that the interpreter holds exactly the locked version of every package in a lock.

Usage: python3 scripts/lock_check.py requirements/test-py311.txt

Run by scripts/check.sh after installing from the lock, so that the test command's verdict
comes from the locked tools and nothing else (CONTRIBUTING.md, The test lock). Prints one
line per mismatch and exits 1 if there is any.
"""

from __future__ import annotations

import re
import sys
from importlib import metadata

PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;#]+)")


def normalize(name: str) -> str:
    """PEP 503 name normalization: case and runs of -_. do not distinguish packages."""
    return re.sub(r"[-_.]+", "-", name).lower()


def pins(path: str) -> dict[str, str]:
    """The name==version lines of a lock file (comments and markers ignored)."""
    out = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = PIN.match(line.strip())
            if m:
                out[normalize(m.group(1))] = m.group(2)
    return out


def mismatches(locked: dict[str, str]) -> list[str]:
    installed = {normalize(d.metadata["Name"]): d.version for d in metadata.distributions()}
    lines = []
    for name, version in sorted(locked.items()):
        have = installed.get(name)
        if have != version:
            lines.append(f"{name}: locked {version}, installed {have or 'nothing'}")
    return lines


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: lock_check.py LOCKFILE", file=sys.stderr)
        return 2
    locked = pins(argv[1])
    if not locked:
        print(f"{argv[1]}: no name==version line", file=sys.stderr)
        return 2
    bad = mismatches(locked)
    for line in bad:
        print(line, file=sys.stderr)
    if bad:
        print(f"{len(bad)} of {len(locked)} locked packages differ from {argv[1]}", file=sys.stderr)
        return 1
    print(f"lock check: all {len(locked)} packages at the versions of {argv[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
