"""JSON input files read strictly (docs/harness.md, Guarantees): every number
finite and in range, the nesting bounded, keys unique, so that a hostile file is one
ValueError naming what is wrong, never an OverflowError, RecursionError or MemoryError
later on."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from . import safe_read

#: Largest integer magnitude an input file may hold: seeds are at most 2^64 - 1, and no
#: parameter needs more; a bigger one would overflow `float()` (10^400) or the core.
INT_MAX = 2**64 - 1
#: Deepest nesting of arrays and objects an input file may hold (ours nest at most 5).
DEPTH_MAX = 64


def _int(s: str) -> int:
    # Checked on the digits, before int() builds a huge number.
    if len(s.lstrip("-")) > len(str(INT_MAX)) or abs(int(s)) > INT_MAX:
        raise ValueError(f"integer {s[:24]}{'...' if len(s) > 24 else ''} is out of range (|n| <= 2^64 - 1)")
    return int(s)


def _float(s: str) -> float:
    v = float(s)
    if v in (float("inf"), float("-inf")):
        raise ValueError(f"number {s[:24]}{'...' if len(s) > 24 else ''} is out of the float range")
    return v


def _constant(c: str) -> Any:
    raise ValueError(f"{c} is not JSON")


def _unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key '{k}'")
        out[k] = v
    return out


def _depth(doc: Any) -> int:
    """Deepest nesting of arrays and objects in `doc`; a walk, not a recursion."""
    deepest = 0
    stack = [(doc, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, (list, dict)):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict) else node))
    return deepest


def loads(text: str | bytes) -> Any:
    """`text` parsed as strict JSON; a ValueError for anything else."""
    try:
        doc = json.loads(text, parse_int=_int, parse_float=_float, parse_constant=_constant, object_pairs_hook=_unique)
    except RecursionError:
        # The parser's own recursion: thousands deep.
        raise ValueError(f"nested more than {DEPTH_MAX} deep") from None
    if _depth(doc) > DEPTH_MAX:
        raise ValueError(f"nested more than {DEPTH_MAX} deep")
    return doc


def load_file(path: str | Path, what: str, cap: int = safe_read.PARAMS_BYTES_MAX) -> Any:
    """The strict JSON document in the file `path`; a ValueError naming `what` (``tuned
    parameter file``) and the file when it cannot be read, is not a regular file of at
    most `cap` bytes (``hopper_env.safe_read``) or is not strict JSON."""
    p = Path(path)
    text = safe_read.read_text(p, what, cap)
    try:
        return loads(text)
    except ValueError as e:
        raise ValueError(f"{what} {p} is not JSON: {e}") from None


def is_finite_number(v: Any) -> bool:
    """Whether `v` is a real number (an int or float, not a bool) that converts to a
    finite float: an int like 10**400 is not, and is refused without an OverflowError."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False
