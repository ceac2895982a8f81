"""The recipes' one output format (results/learned/own_training_*.md)."""

from __future__ import annotations

import sys


def write_md(path: str, title: str, command: str, line: str, scores: list[float], packages: tuple[str, ...]) -> None:
    """The run's result as a committed results file: its command, versions and scores."""
    from hopper_env.bench.provenance import versions

    per = ", ".join(f"{s:.3f}" for s in scores)
    text = (
        f"# {title}\n\nWritten by `{command}` ({', '.join(f'{k} {v}' for k, v in versions(*packages).items())}).\n\n"
        f"{line}\n\nPer seed (cm): {per}.\n"
    )
    with open(path, "w") as f:
        f.write(text)


def finish(script: str, title: str, line: str, scores: list[float], packages: tuple[str, ...], md: str | None,
           argv: list[str] | None) -> None:  # fmt: skip
    """Prints the result line and, with `md`, writes it with the command that made it."""
    print(line)
    if md:
        command = " ".join(["python", f"examples/own_training/{script}", *(argv if argv is not None else sys.argv[1:])])
        write_md(md, title, command, line, scores, packages)
