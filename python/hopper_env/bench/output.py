"""File writing: per-hop CSVs, ``summary.json``, and writes that never leave half a file."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from hopper_env.bench.episode import CSV_COLUMNS, RunResult
from hopper_env.bench.provenance import git_commit, package_version


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write to a temporary file beside `path`, then rename over it: an interrupted
    run never leaves a half-written file and never damages the previous one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def rows_to_csv(rows: Iterable[dict[str, Any]]) -> str:
    lines = [",".join(CSV_COLUMNS)]
    for r in rows:
        cells = []
        for c in CSV_COLUMNS:
            v = r[c]
            cells.append(repr(float(v)) if isinstance(v, float) else str(v))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def summary_record(res: RunResult) -> dict[str, Any]:
    return {
        "package_version": package_version(),
        "git_commit": git_commit(),
        "scenario": res.scenario,
        "scenario_hash": res.scenario_hash,
        "policy": res.policy,
        "seed": res.seed,
        "skip_hops": res.skip_hops,
        "metrics": res.metrics,
    }


def csv_name(res: RunResult) -> str:
    """The per-hop CSV's file name of a run."""
    return f"{res.scenario}__{res.policy.replace(':', '_').replace('/', '_')}__seed{res.seed}.csv"


def write_results(results: Sequence[RunResult], out: Path) -> dict[str, Any]:
    records = []
    for r in results:
        atomic_write(out / "csv" / csv_name(r), rows_to_csv(r.rows))
        records.append(summary_record(r))
    summary = {"runs": records}
    atomic_write(out / "summary.json", json.dumps(summary, indent=2, allow_nan=True) + "\n")
    return summary
