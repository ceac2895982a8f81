"""The recipes' one output format (results/learned/own_training_*.md)."""

from __future__ import annotations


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
