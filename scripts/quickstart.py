"""Runs the README's Python quick start: its first ```python block that imports hopper_env.

Usage: python scripts/quickstart.py [README.md]

Run against an installed wheel by tests/repo/test_wheel.py and by examples/ci/release.yml's
install test (docs/install.md, The wheel), so that the snippet users copy is the one that
is tested. Exits 1 when the README has no such block.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path


def quickstart(readme: str) -> str:
    """The first fenced ```python block of `readme` that imports hopper_env."""
    for block in re.findall(r"^```python\n(.*?)^```", readme, re.M | re.S):
        if re.search(r"^import hopper_env\b", block, re.M):
            return str(block)
    raise ValueError("no ```python block with 'import hopper_env' in the README")


def main(argv: list[str]) -> int:
    path = Path(argv[1] if len(argv) > 1 else Path(__file__).resolve().parent.parent / "README.md")
    try:
        code = quickstart(path.read_text(encoding="utf-8"))
    except ValueError as e:
        print(f"quickstart.py: {path}: {e}", file=sys.stderr)
        return 1
    exec(compile(code, f"{path} (quick start)", "exec"), {"__name__": "__quickstart__"})
    print("quick start: ok")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
