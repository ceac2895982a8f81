"""The sections and tables of the environment's docstring (``PneumaticHopperEnv``).

One reader for both places that use them: tests/env/test_schema.py checks the tables against
the core's layout tables, and the documentation site's environment cards
(scripts/mkdocs_hooks.py) are built from them, so a card shows what the tests check
(docs/install.md, The documentation site).
"""

from __future__ import annotations

import inspect
import re


def sections() -> list[tuple[str, str]]:
    """The docstring's ``## Title`` sections in order, as (title, body) pairs."""
    from .env import PneumaticHopperEnv

    doc = inspect.getdoc(PneumaticHopperEnv) or ""
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^## ([^\n]+)\n(.*?)(?=^## |\Z)", doc, re.M | re.S)]


def section(title: str) -> str:
    """The body of the section ``## title``; ``ValueError`` when there is none."""
    for name, body in sections():
        if name == title:
            return body
    raise ValueError(f"no '## {title}' section in the PneumaticHopperEnv docstring")


def table(title: str) -> list[list[str]]:
    """The cells of the markdown table in a section, without its header and rule;
    ``ValueError`` when the section has no table."""
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in section(title).splitlines()
        if line.strip().startswith("|")
    ]
    if len(rows) <= 2 or set(rows[1][0]) != {"-"}:
        raise ValueError(f"no table in '## {title}' of the PneumaticHopperEnv docstring")
    return rows[2:]


def header(title: str) -> list[str]:
    """The header cells of the markdown table in a section."""
    first = next(line for line in section(title).splitlines() if line.strip().startswith("|"))
    return [c.strip() for c in first.strip().strip("|").split("|")]
