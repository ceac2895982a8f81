"""One list of built-in scenarios (CONTRIBUTING.md, Adding a scenario): the names the
core embeds are the files of configs/, and the hand-written lists name exactly them."""

from __future__ import annotations

import json
import re
from pathlib import Path

import hopper_env

ROOT = Path(__file__).resolve().parents[2]
BUILTIN = hopper_env.builtin_scenarios()


def scenario_table() -> list[str]:
    """The names in the first column of the table of docs/environment.md, Scenarios, in order."""
    section = (ROOT / "docs" / "environment.md").read_text().split("\n## Scenarios\n", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    return [name for row in rows for name in re.findall(r"`([a-z0-9_]+)`", row.split("|")[1])]


def test_the_builtins_are_the_scenario_files() -> None:
    files = sorted(p.stem for p in (ROOT / "configs").glob("*.json"))
    assert sorted(BUILTIN) == files, "a configs/*.json file without its line in BUILTIN (scenario.rs), or the reverse"
    assert len(set(BUILTIN)) == len(BUILTIN)
    for name in BUILTIN:
        assert json.loads((ROOT / "configs" / f"{name}.json").read_text())["name"] == name


def test_the_scenario_table_of_the_docs_names_each_builtin_once() -> None:
    table = scenario_table()
    assert len(table) == len(set(table)), f"named twice: {sorted({n for n in table if table.count(n) > 1})}"
    assert set(table) == set(BUILTIN), (
        f"missing: {sorted(set(BUILTIN) - set(table))}, unknown: {sorted(set(table) - set(BUILTIN))}"
    )


def test_the_env_docstring_lists_no_scenario_of_its_own() -> None:
    # It points to hopper_env.builtin_scenarios() and the docs' table instead of a third list.
    doc = hopper_env.PneumaticHopperEnv.__doc__ or ""
    item = doc.split("- `scenario`:", 1)[1].split("\n    - `", 1)[0]
    assert "builtin_scenarios()" in item and "docs/environment.md, Scenarios" in item
    assert not set(re.findall(r"`([a-z0-9_]+)`", item)) & set(BUILTIN)
