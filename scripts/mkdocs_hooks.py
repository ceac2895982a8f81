"""MkDocs hooks of the documentation site (mkdocs.yml; docs/install.md, The documentation site).

- Generated pages, built from the installed package at every build so that they cannot
  go stale: the CLI reference (`hopper-bench <command> --help`, from the argparse parser
  behind the `hopper-bench` entry point) and one card per environment id in Gymnasium's
  layout (the sections and tables of the `PneumaticHopperEnv` docstring, which
  tests/env/test_schema.py checks, a rendered frame, the leaderboard's top rows).
- Links to files outside docs/ (README.md, results/, source files) point to the file in
  the repository when mkdocs.yml gives its `repo_url`; without one (the project has no
  published repository address) such a link becomes its text and the file's path in the
  repository, with no link. Either way the file must exist: a link to a missing file
  fails `mkdocs build --strict` like a broken link inside the site, which MkDocs itself
  checks.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import re
import warnings
from importlib import metadata
from pathlib import Path, PurePosixPath
from typing import Any

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

log = logging.getLogger("mkdocs.hooks.hopper_env")

ROOT = Path(__file__).resolve().parent.parent
#: Width of the generated --help text, fixed so that the page does not depend on the terminal.
HELP_COLUMNS = "100"
#: Rows of the leaderboard shown on an environment card.
LEADERBOARD_ROWS = 5
#: Docstring sections in Gymnasium's card order; the rest follow in docstring order.
CARD_ORDER = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
)


# ---- CLI reference -----------------------------------------------------------------


def cli_help(argv: list[str]) -> str:
    """What `hopper-bench ARGV` prints, from the console script's own entry point."""
    (ep,) = metadata.entry_points(group="console_scripts", name="hopper-bench")
    main = ep.load()
    out = io.StringIO()
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_COLUMNS
    try:
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            main(argv)
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    return out.getvalue()


def cli_commands(top_help: str) -> list[str]:
    """The subcommands named in the top-level usage line, `{run,sweep,...}`."""
    m = re.search(r"\{([a-z0-9_,-]+)\}", top_help)
    if not m:
        raise ValueError(f"no {{command,...}} list in `hopper-bench --help`:\n{top_help}")
    return m.group(1).split(",")


def cli_page() -> str:
    top = cli_help(["--help"])
    parts = [
        "# `hopper-bench` command line\n",
        "Generated at build time from `hopper-bench --help` and `hopper-bench <command> --help`"
        " (scripts/mkdocs_hooks.py); what each command does and writes is in"
        " [the harness design](harness.md).\n",
        "```text\n" + top + "```\n",
    ]
    for cmd in cli_commands(top):
        parts.append(f"## `{cmd}`\n")
        parts.append("```text\n" + cli_help([cmd, "--help"]) + "```\n")
    return "\n".join(parts)


# ---- Environment cards ---------------------------------------------------------------


def env_slug(env_id: str) -> str:
    """`hopper_env/PneumaticHopper-v1` -> `pneumatic-hopper-v1`."""
    name = env_id.split("/")[-1]
    return re.sub(r"(?<=[a-z])(?=[A-Z])", "-", name).lower()


def env_ids() -> dict[str, tuple[int, str]]:
    """Every registered id with its `env_version` and the scenario of its card's frame."""
    from hopper_env.registration import ENV_ID_3D_V1, ENV_IDS

    return {**{e: (v, "vertical_short") for e, v in ENV_IDS.items()}, ENV_ID_3D_V1: (1, "heading_30_3d")}


def frame_png(env_id: str, scenario: str = "vertical_short") -> bytes:
    """The first hop's end of `scenario`, seed 0, rendered by the env (rgb_array)."""
    import gymnasium as gym
    import matplotlib.image
    import numpy as np

    from hopper_env import baselines

    env = gym.make(env_id, scenario=scenario, render_mode="rgb_array")
    try:
        obs, _ = env.reset(seed=0)
        env.step(np.array([baselines.make("exact_td_1d")(obs[:16])], dtype=np.float32))
        frame = env.render()
    finally:
        env.close()
    buf = io.BytesIO()
    matplotlib.image.imsave(buf, frame, format="png")
    return buf.getvalue()


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table_md(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join([_row(header), _row(["---"] * len(header)), *(_row(r) for r in rows)])


def leaderboard_rows(spatial: bool = False) -> str:
    """The board's top rows: the planar table, or its 3-D section; the observation-only
    track's top rows, then the privileged track's (the policies that read the simulator)."""
    data = json.loads((ROOT / "results/leaderboard/leaderboard.json").read_text(encoding="utf-8"))
    ranking = data["section_3d"]["ranking"] if spatial else data["ranking"]
    shown = [r for r in ranking if r.get("track", "observation") == "observation"][:LEADERBOARD_ROWS]
    shown += [r for r in ranking if r.get("track") == "privileged"]
    rows = [
        [
            str(r["rank"]),
            r.get("track", "observation"),
            f"`{r['policy']}`",
            f"{r['overall_score_cm']:.3f}",
            str(r["falls"]),
            str(r["clipped_actions"]),
        ]
        for r in shown
    ]
    head = ["rank", "track", "policy", "overall score (cm)", "falls", "clipped actions"]
    where = "the 3-D section of the leaderboard" if spatial else "the leaderboard"
    return (
        f"The top {LEADERBOARD_ROWS} observation-only rows and the privileged track (the policies"
        " that read the simulator, ranked apart)"
        f" of [{where}](../../results/leaderboard/leaderboard.md)"
        f" (`{data['command']}`, seeds {data['seeds'][0]}-{data['seeds'][-1]}, plant version"
        f" {data['plant_version']}); the tracking score and its cap are defined in [CI scoring](../ci.md).\n\n"
        + _table_md(head, rows)
        + "\n"
    )


def env_card(env_id: str, version: int, image: str, scenario: str = "vertical_short") -> str:
    """One environment id's page: summary table, frame, the docstring's sections (tables
    re-laid from the rows the schema test checks), the leaderboard's top rows."""
    import gymnasium as gym

    import hopper_env
    from hopper_env import doc_tables

    env = gym.make(env_id)
    cls = type(env.unwrapped)
    spatial = cls is hopper_env.PneumaticHopper3DEnv
    low, high = ("OBS3D_LOW", "OBS3D_HIGH") if spatial else ("OBS_LOW", "OBS_HIGH")
    try:
        summary = [
            ["Action Space", f"`{env.action_space}`"],
            ["Observation Space", f"`Box({low}, {high}, {env.observation_space.shape}, float32)`"],
            ["`lost_hop_cost` default", f"{env.unwrapped.lost_hop_cost} m"],
            ["Import", f'`gym.make("{env_id}")` after `import hopper_env`'],
            ["Package", f"`hopper_env` {hopper_env.__version__}, plant version {hopper_env.PLANT_VERSION}"],
        ]
    finally:
        env.close()
    sections = dict(doc_tables.sections(cls))
    order = [t for t in CARD_ORDER if t in sections] + [t for t in sections if t not in CARD_ORDER]
    parts = [
        f"# `{env_id}`\n",
        f"Generated at build time from the environment (`env_version={version}`) and its class docstring"
        " (scripts/mkdocs_hooks.py); the same page structure as Gymnasium's environment cards.\n",
        _table_md(["", ""], summary) + "\n",
        f"![A frame of {env_id}: {scenario}, seed 0, after one hop]({image})\n",
    ]
    for title in order:
        body = sections[title].strip("\n")
        if title in ("Observation Space", "Info") and any(ln.lstrip().startswith("|") for ln in body.splitlines()):
            # The table from its parsed rows, so that the card shows what test_schema.py checks.
            kept = [ln for ln in body.splitlines() if not ln.strip().startswith("|")]
            text = "\n".join(kept).strip("\n")
            body = text + "\n\n" + _table_md(doc_tables.header(title, cls), doc_tables.table(title, cls))
        if title == "Version History":
            parts.append("## Leaderboard\n\n" + leaderboard_rows(spatial))
        parts.append(f"## {title}\n\n{body}\n")
    return "\n".join(parts)


# ---- Links to files outside docs/ ----------------------------------------------------

LINK = re.compile(r"(!?\[[^\[\]]*\])\(([^)\s#]+)(#[^)\s]*)?\)")


def outside_links(markdown: str, page_src: str, docs_dir: Path, repo_url: str) -> tuple[str, list[str]]:
    """The page with its relative links to files outside docs/ pointed at the repository
    (`repo_url`), or without one made plain text naming the file's path, and the links
    whose file does not exist."""
    missing: list[str] = []
    base = (docs_dir / page_src).parent

    def fix(m: re.Match[str]) -> str:
        target = m.group(2)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("/"):
            return m.group(0)
        resolved = Path(os.path.normpath(base / target))
        try:
            resolved.relative_to(docs_dir)
            return m.group(0)  # inside the site: MkDocs validates it
        except ValueError:
            pass
        try:
            rel = PurePosixPath(resolved.relative_to(ROOT).as_posix())
        except ValueError:
            missing.append(target)
            return m.group(0)
        if not resolved.exists():
            missing.append(target)
            return m.group(0)
        if not repo_url:
            text = m.group(1).removeprefix("!")[1:-1]
            return f"`{rel}`" if text.strip("`") == str(rel) else f"{text} (`{rel}`)"
        kind = "tree" if resolved.is_dir() else "blob"
        return f"{m.group(1)}({repo_url.rstrip('/')}/{kind}/main/{rel}{m.group(3) or ''})"

    # Not inside code: fenced blocks are left as they are.
    pieces = re.split(r"(^```.*?^```)", markdown, flags=re.M | re.S)
    out = [p if i % 2 else LINK.sub(fix, p) for i, p in enumerate(pieces)]
    return "".join(out), missing


# ---- Hooks ---------------------------------------------------------------------------


def on_files(files: Files, config: MkDocsConfig) -> Files:
    files.append(File.generated(config, "cli.md", content=cli_page()))
    for env_id, (version, scenario) in env_ids().items():
        slug = env_slug(env_id)
        with warnings.catch_warnings():
            # Gymnasium's "v0 is out of date": the v0 card is meant.
            warnings.simplefilter("ignore", DeprecationWarning)
            png = frame_png(env_id, scenario)
            card = env_card(env_id, version, f"{slug}.png", scenario)
        files.append(File.generated(config, f"envs/{slug}.png", content=png))
        files.append(File.generated(config, f"envs/{slug}.md", content=card))
    return files


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files, **_: Any) -> str:
    docs_dir = Path(config["docs_dir"]).resolve()
    text, missing = outside_links(markdown, page.file.src_uri, docs_dir, config["repo_url"] or "")
    for target in missing:
        # A warning, so that --strict fails the build (as for a missing page inside the site).
        log.warning("%s links to '%s', which is not a file of the repository", page.file.src_uri, target)
    return text
