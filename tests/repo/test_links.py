"""Every relative link in the hand-written Markdown (README.md, CONTRIBUTING.md,
research/README.md, docs/*.md) resolves to a file of the repository, and a ``#anchor``
into a Markdown file to one of its headings, by GitHub's slug rules."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted(
    [ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "research" / "README.md", *(ROOT / "docs").glob("*.md")]
)
FENCE = re.compile(r"^(```|~~~).*?^\1", re.M | re.S)
CODE_SPAN = re.compile(r"(`+).+?\1", re.S)


def _generated_pages() -> set[Path]:
    """The docs pages the site generates at build time (scripts/mkdocs_hooks.py: the CLI
    page and one card per env id): not in the repository, so a link to one is checked by
    `mkdocs build --strict` (tests/repo/test_docs.py), not here."""
    spec = importlib.util.spec_from_file_location("mkdocs_hooks", ROOT / "scripts" / "mkdocs_hooks.py")
    assert spec is not None and spec.loader is not None
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    docs = ROOT / "docs"
    return {docs / "cli.md"} | {docs / "envs" / f"{hooks.env_slug(e)}.md" for e in hooks.env_ids()}


GENERATED = _generated_pages()
#: An inline link or image, `[text](target)` or `[text](target "title")`.
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def prose(text: str) -> str:
    """The text without fenced blocks and code spans, where a bracket is no link."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, markup and punctuation but `-` and `_`
    dropped, spaces to hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text stays
    text = text.replace("`", "").strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The anchors of `page`'s headings; repeats get ``-1``, ``-2``, ... as on GitHub."""
    seen: dict[str, int] = {}
    out = set()
    for line in FENCE.sub("", page.read_text()).splitlines():
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def links(page: Path) -> list[str]:
    return [t for t in LINK.findall(prose(page.read_text())) if not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def test_the_pages_exist_and_link_somewhere() -> None:
    # The checks below could pass on nothing: the pages are there and hold relative links.
    assert all(p.is_file() for p in PAGES)
    assert len(PAGES) >= 10
    assert sum(len(links(p)) for p in PAGES) >= 30


def broken(page: Path) -> list[str]:
    """`page`'s relative links that resolve to no file, or to no heading of a Markdown file."""
    out = []
    for target in links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if dest in GENERATED:
            continue
        if not dest.exists():
            out.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            out.append(f"{target}: no heading with anchor #{anchor}")
    return out


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page: Path) -> None:
    assert not broken(page), f"{page.relative_to(ROOT)}: " + "; ".join(broken(page))


def test_a_missing_file_or_heading_is_found_and_code_is_no_link(tmp_path: Path) -> None:
    (tmp_path / "b.md").write_text("# Title\n\n## Some `code` here\n")
    page = tmp_path / "a.md"
    page.write_text(
        "[ok](b.md) [ok](b.md#some-code-here) [ok](#local) [web](https://example.invalid/x)\n"
        "[gone](c.md) [no heading](b.md#nothing) [self](#nowhere)\n\n## Local\n\n"
        "`[not a link](d.md)`\n\n```\n[not a link](e.md)\n```\n"
    )
    assert broken(page) == [
        "c.md: no such file",
        "b.md#nothing: no heading with anchor #nothing",
        "#nowhere: no heading with anchor #nowhere",
    ]


@pytest.mark.parametrize(
    "heading, anchor",
    [
        ("Why our Table IV differs", "why-our-table-iv-differs"),
        ("Harness: `hopper-bench`", "harness-hopper-bench"),
        ("v1 normalized centre and scale (measured)", "v1-normalized-centre-and-scale-measured"),
        ("Plant (`plant.*`)", "plant-plant"),
        ("exact_td_1d and exact_td_2d", "exact_td_1d-and-exact_td_2d"),
        ("Touch-down", "touch-down"),
    ],
)
def test_slugs_follow_github(heading: str, anchor: str) -> None:
    assert slug(heading) == anchor


def test_a_repeated_heading_gets_a_numbered_anchor(tmp_path: Path) -> None:
    page = tmp_path / "p.md"
    page.write_text("# A\n\n## Notes\n\n```\n# not a heading\n```\n\n## Notes\n")
    assert anchors(page) == {"a", "notes", "notes-1"}
