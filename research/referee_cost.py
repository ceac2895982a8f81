"""The cost of the referee/contestant boundary: the shipped leaderboard and one-seed
``score`` runs, under two installs side by side (docs/harness.md, The referee and the
contestant).

    python -m research.referee_cost --before /tmp/venv_before/bin/python \\
        --after /tmp/venv_after/bin/python [--repeats 3] [--score-repeats 7] [--out results/perf]

`--before` and `--after` are interpreters, each with hopper_env installed (not
editable) from the commit to compare: the design before the boundary (every episode in
a reused worker process beside its policy) and after it. Each command runs in a fresh
interpreter from the repository root, the two installs alternated run by run so that
both see the same share of a machine that other processes load unevenly; a run's wall
time is the median over its repeats (the best is recorded too). The commands:

- ``hopper-bench leaderboard --policy apex_feedback:ApexFeedback`` (the shipped board,
  ``PYTHONPATH=python/examples``), its output into a temporary directory;
- ``hopper-bench score --scenario vertical_short --seeds 0 --max-abs-error-cm 5`` with
  ``paper_1d`` (the project's own policy) and with ``controller:policy`` from
  examples/ci (a user policy, in a contestant after the boundary).

Writes referee.json and referee.md into --out with the targets (the board at most
1.25 times the time before, a one-seed score at most 0.3 s slower), the machine's load
average before and after, and each install's version and commit.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

#: The targets of the boundary's cost (docs/harness.md, The referee and the contestant).
BOARD_RATIO_MAX = 1.25
SCORE_EXTRA_MAX_S = 0.3

ROOT = Path(__file__).resolve().parents[1]


def _commands(out: Path) -> dict[str, tuple[list[str], dict[str, str]]]:
    base = dict(os.environ)
    base.pop("PYTHONPATH", None)
    examples = dict(base, PYTHONPATH=str(ROOT / "python" / "examples"))
    ci = dict(base, PYTHONPATH=str(ROOT / "examples" / "ci"))
    score = ["score", "--scenario", "vertical_short", "--seeds", "0", "--max-abs-error-cm", "5"]
    return {
        "leaderboard": (
            ["leaderboard", "--policy", "apex_feedback:ApexFeedback", "--quiet", "--out", str(out)],
            examples,
        ),
        "score paper_1d": ([*score, "--policy", "paper_1d"], base),
        "score controller:policy": ([*score, "--policy", "controller:policy"], ci),
    }


def _timed(python: str, argv: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([python, "-m", "hopper_env.bench.cli", *argv], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"{python} {' '.join(argv)}: exit {p.returncode}: {p.stderr.strip()[-400:]}")
    return wall


def _install(python: str) -> dict[str, Any]:
    code = (
        "import json, hopper_env, hopper_env.bench.provenance as p; "
        "print(json.dumps({'version': p.package_version(), 'file': hopper_env.__file__}))"
    )
    info: dict[str, Any] = json.loads(
        subprocess.run([python, "-c", code], capture_output=True, text=True, check=True).stdout
    )
    # The install's own tree, when it was made from a checkout (its commit); else unknown.
    info["python"] = python
    return info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="interpreter with the install before the boundary")
    ap.add_argument("--after", required=True, help="interpreter with the install after it")
    ap.add_argument("--before-commit", default=None, help="the commit the --before install was built from")
    ap.add_argument("--after-commit", default=None, help="the commit the --after install was built from")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--score-repeats", type=int, default=7)
    ap.add_argument("--out", default="results/perf")
    args = ap.parse_args()
    load_before = os.getloadavg()
    walls: dict[str, dict[str, list[float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (argv, env) in _commands(Path(tmp) / "board").items():
            repeats = args.repeats if name == "leaderboard" else args.score_repeats
            walls[name] = {"before": [], "after": []}
            # One warm-up run each (the page cache, the forkserver's imports), not kept.
            for side in ("before", "after"):
                _timed(getattr(args, side), argv, env)
            for _ in range(repeats):
                for side in ("before", "after"):
                    walls[name][side].append(_timed(getattr(args, side), argv, env))
    load_after = os.getloadavg()
    rows = []
    for name, w in walls.items():
        b, a = statistics.median(w["before"]), statistics.median(w["after"])
        row: dict[str, Any] = {"command": name, "before_s": b, "after_s": a, "ratio": a / b, "extra_s": a - b}
        row["best_before_s"], row["best_after_s"] = min(w["before"]), min(w["after"])
        row["runs"] = w
        if name == "leaderboard":
            row["target"] = f"ratio <= {BOARD_RATIO_MAX}"
            row["meets_target"] = a / b <= BOARD_RATIO_MAX
        else:
            row["target"] = f"extra <= {SCORE_EXTRA_MAX_S} s"
            row["meets_target"] = a - b <= SCORE_EXTRA_MAX_S
        rows.append(row)
    doc = {
        "command": "python -m research.referee_cost --before BEFORE --after AFTER "
        f"--before-commit {args.before_commit} --after-commit {args.after_commit} "
        f"--repeats {args.repeats} --score-repeats {args.score_repeats}",
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "load_average_before": load_before,
        "load_average_after": load_after,
        "before": {**_install(args.before), "commit": args.before_commit},
        "after": {**_install(args.after), "commit": args.after_commit},
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "referee.json").write_text(json.dumps(doc, indent=2) + "\n")
    (out / "referee.md").write_text(markdown(doc))
    print((out / "referee.md").read_text())


def markdown(doc: dict[str, Any]) -> str:
    """referee.md from referee.json's document."""
    lines = [
        "# The cost of the referee/contestant boundary",
        "",
        f"Generated by `{doc['command']}` (research/referee_cost.py; docs/harness.md, The referee and the",
        "contestant). Wall time of each command in a fresh interpreter, the two installs alternated run by",
        "run; the median over the runs (the best in brackets). Before: every episode in a reused worker",
        f"beside its policy (commit {doc['before']['commit']}); after: the referee flies the episodes and a",
        f"user policy runs in a contestant (commit {doc['after']['commit']}). {doc['machine']['cpus']} cores,"
        f" load average {doc['load_average_before'][0]:.2f} before and {doc['load_average_after'][0]:.2f} after.",
        "",
        "| command | before (s) | after (s) | after / before | after - before (s) | target | met |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for r in doc["rows"]:
        lines.append(
            f"| `{r['command']}` | {r['before_s']:.3f} [{r['best_before_s']:.3f}] | "
            f"{r['after_s']:.3f} [{r['best_after_s']:.3f}] | {r['ratio']:.3f} | {r['extra_s']:+.3f} | "
            f"{r['target']} | {'yes' if r['meets_target'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
