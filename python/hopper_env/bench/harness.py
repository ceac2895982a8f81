"""The harness in one import: run scenarios x policies x seeds and score them.

Each concern lives in its own module; this one gathers their public names:
policy loading (``policies``), scenario resolution (``hopper_env.scenarios``), the episode loop
(``episode``), the metrics (``metrics``), provenance (``provenance``), file writing
(``output``) and the local process pool (``engine``).
"""

from __future__ import annotations

from hopper_env.bench.engine import Job, run_many
from hopper_env.bench.episode import CSV_COLUMNS, RunResult
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.metrics import LOST_HOP_CAP_CM, compute_metrics
from hopper_env.bench.output import atomic_write, rows_to_csv, summary_record, write_results
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.provenance import git_commit, package_version, scenario_hash
from hopper_env.bench.referee import run_episode
from hopper_env.scenarios import resolve_scenario

__all__ = [
    "CSV_COLUMNS",
    "LOST_HOP_CAP_CM",
    "HarnessError",
    "Job",
    "RunResult",
    "atomic_write",
    "compute_metrics",
    "git_commit",
    "package_version",
    "resolve_policy",
    "resolve_scenario",
    "rows_to_csv",
    "run_episode",
    "run_many",
    "scenario_hash",
    "summary_record",
    "write_results",
]
