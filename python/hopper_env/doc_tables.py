"""The sections and tables of an environment's docstring (``PneumaticHopperEnv`` unless
another class is named, as for the 3-D card: ``PneumaticHopper3DEnv``).

One reader for both places that use them: tests/env/test_schema.py checks the tables against
the core's layout tables, and the documentation site's environment cards
(scripts/mkdocs_hooks.py) are built from them, so a card shows what the tests check
(docs/install.md, The documentation site).
"""

from __future__ import annotations

import inspect
import re
from typing import Any


def _cls(cls: Any) -> Any:
    if cls is None:
        from .env import PneumaticHopperEnv

        return PneumaticHopperEnv
    return cls


def sections(cls: Any = None) -> list[tuple[str, str]]:
    """The docstring's ``## Title`` sections in order, as (title, body) pairs."""
    doc = inspect.getdoc(_cls(cls)) or ""
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^## ([^\n]+)\n(.*?)(?=^## |\Z)", doc, re.M | re.S)]


def section(title: str, cls: Any = None) -> str:
    """The body of the section ``## title``; ``ValueError`` when there is none."""
    for name, body in sections(cls):
        if name == title:
            return body
    raise ValueError(f"no '## {title}' section in the {_cls(cls).__name__} docstring")


def table(title: str, cls: Any = None) -> list[list[str]]:
    """The cells of the markdown table in a section, without its header and rule;
    ``ValueError`` when the section has no table."""
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in section(title, cls).splitlines()
        if line.strip().startswith("|")
    ]
    if len(rows) <= 2 or set(rows[1][0]) != {"-"}:
        raise ValueError(f"no table in '## {title}' of the {_cls(cls).__name__} docstring")
    return rows[2:]


def header(title: str, cls: Any = None) -> list[str]:
    """The header cells of the markdown table in a section."""
    first = next(line for line in section(title, cls).splitlines() if line.strip().startswith("|"))
    return [c.strip() for c in first.strip().strip("|").split("|")]
