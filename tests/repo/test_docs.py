"""The documentation site builds with warnings as errors (mkdocs.yml; docs/install.md, The
documentation site), with its generated pages: the CLI reference from the parser, the
environment cards from the docstring tables test_schema.py checks, the API reference."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from hopper_env import OBS_NAMES, doc_tables

REPO = Path(__file__).resolve().parents[2]


def _hooks() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mkdocs_hooks", REPO / "scripts" / "mkdocs_hooks.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return out


def test_the_cli_page_holds_every_commands_help(site: Path) -> None:
    page = (site / "cli" / "index.html").read_text()
    hooks = _hooks()
    commands = hooks.cli_commands(hooks.cli_help(["--help"]))
    assert {"run", "score", "reproduce", "leaderboard", "compare"} <= set(commands)
    for cmd in commands:
        assert f'id="{cmd}"' in page, cmd
    assert "--max-abs-error-cm" in page and "usage: hopper-bench reproduce" in page


@pytest.mark.parametrize("slug", ["pneumatic-hopper-v0", "pneumatic-hopper-v1"])
def test_each_env_id_has_a_card_with_the_checked_tables_and_a_frame(site: Path, slug: str) -> None:
    page = (site / "envs" / slug / "index.html").read_text()
    for title in ("Action Space", "Observation Space", "Rewards", "Starting State", "Episode End", "Arguments"):
        assert title in page, title
    for name in OBS_NAMES:
        assert f"<code>{name}</code>" in page, name
    for row in doc_tables.table("Info"):
        assert row[-1].split()[0] in page, row
    assert "Leaderboard" in page and "<code>oracle</code>" in page
    assert (site / "envs" / f"{slug}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"env_version={slug[-1]}" in page


def test_the_api_reference_comes_from_the_docstrings(site: Path) -> None:
    env = (site / "api" / "env" / "index.html").read_text()
    assert "PneumaticHopperEnv" in env and "Hopping-height control of a planar pneumatic one-legged hopper" in env
    assert "VectorPneumaticHopperEnv" in (site / "api" / "vector" / "index.html").read_text()
    assert "make" in (site / "api" / "baselines" / "index.html").read_text()
    assert "run_episode" in (site / "api" / "harness" / "index.html").read_text()


def test_links_outside_docs_point_to_the_repository_and_missing_files_are_reported() -> None:
    hooks = _hooks()
    md = (
        "[readme](../README.md#set-up) [perf](../results/perf/perf.md) [in](model.md#apex) "
        "[gone](../no_such_file.md) [web](https://example.org/x)\n```\n[code](../nope.md)\n```\n"
    )
    text, missing = hooks.outside_links(md, "install.md", REPO / "docs", "https://example.invalid/hopper_env")
    assert "(https://example.invalid/hopper_env/blob/main/README.md#set-up)" in text
    assert "(https://example.invalid/hopper_env/blob/main/results/perf/perf.md)" in text
    assert "(model.md#apex)" in text and "(https://example.org/x)" in text and "[code](../nope.md)" in text
    assert missing == ["../no_such_file.md"]


def test_without_a_repo_url_links_outside_docs_name_the_file_and_link_nowhere() -> None:
    # mkdocs.yml has no repo_url (no published repository address): no placeholder link.
    hooks = _hooks()
    md = "[readme](../README.md#set-up) [the\ntable](../results/perf/perf.md) [in](model.md#apex) [gone](../nope.md)\n"
    text, missing = hooks.outside_links(md, "install.md", REPO / "docs", "")
    assert text == "readme (`README.md`) the\ntable (`results/perf/perf.md`) [in](model.md#apex) [gone](../nope.md)\n"
    assert missing == ["../nope.md"]
    assert hooks.outside_links("[`README.md`](../README.md)", "install.md", REPO / "docs", "")[0] == "`README.md`"
    assert not re.search(r"^repo_(url|name):", (REPO / "mkdocs.yml").read_text(), flags=re.M)


def test_the_3d_id_has_a_card_with_its_observation_table_and_the_3d_board(site: Path) -> None:
    from hopper_env import PneumaticHopper3DEnv

    page = (site / "envs" / "pneumatic-hopper3d-v1" / "index.html").read_text()
    for title in ("Action Space", "Observation Space", "Rewards", "Starting State", "Episode End", "Arguments"):
        assert title in page, title
    for row in doc_tables.table("Observation Space", PneumaticHopper3DEnv):
        assert f"<code>{row[1].strip('`')}</code>" in page, row
    assert "OBS3D_LOW" in page and "(23,)" in page
    assert "3-D section of the leaderboard" in page and "<code>oracle</code>" in page
    assert (site / "envs" / "pneumatic-hopper3d-v1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
