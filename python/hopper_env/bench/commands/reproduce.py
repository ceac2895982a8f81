"""``hopper-bench reproduce``: the paper's experiments, the readings table and the
stability figure into ``results/paper/`` (docs/harness.md, Reproduce)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopper_env import _core
from hopper_env.bench import paper3d, plots, readings, stability_figure
from hopper_env.bench.commands.common import MANAGED_FILES, check_out
from hopper_env.bench.engine import Job, run_many
from hopper_env.bench.extras import require
from hopper_env.bench.output import (
    MANAGED_DIR,
    csv_name,
    locked,
    publish,
    result_files,
    rows_to_csv,
    strict_json,
    write_results,
)
from hopper_env.bench.paper import PLOT_TITLES, REPRODUCE_POLICIES, REPRODUCE_SCENARIOS
from hopper_env.bench.provenance import package_version
from hopper_env.bench.reports import table_iv


def main(args: argparse.Namespace) -> int:
    require("reproduce draws PNG plots and needs matplotlib", "plot", "matplotlib")
    if args.three_d:
        return main3d(args)
    out = Path(args.out or "results/paper")
    policies = list(REPRODUCE_POLICIES)
    jobs: list[Job] = [(sc, pol, 0) for sc in REPRODUCE_SCENARIOS for pol in policies]
    # The readings table's runs beyond those (same seed, same bits, so not run twice).
    jobs += [j for j in readings.reading_jobs() if j not in jobs]
    plant_jobs = readings.plant_jobs()
    with locked(out, check_out):
        results = run_many(jobs, workers=args.workers, progress=not args.quiet)
        plant_results = run_many(plant_jobs, workers=args.workers, progress=not args.quiet, model_knows_plant=True)
        table_runs = results[: len(policies) * len(REPRODUCE_SCENARIOS)]
        tables = readings.build(results, plant_results)
        sweeps = [stability_figure.sweep(p) for p in stability_figure.POLICIES]
        why = readings.why_table_iv(tables, stability_figure.stability_maps(sweeps))
        extra: dict[str, str | bytes] = {
            "table_iv.md": table_iv(table_runs) + "\n" + why,
            "readings.md": readings.readings_md(tables),
            "readings.json": readings.readings_json(
                strict_json(tables), {"package_version": package_version(), "plant_version": _core.PLANT_VERSION}
            ),
            "readings.csv": readings.readings_csv(tables),
            "stability.png": stability_figure.figure(sweeps),
            "stability.md": stability_figure.stability_md(stability_figure.summary_lines(sweeps)),
        }
        for sc in REPRODUCE_SCENARIOS:
            runs = [r for r in table_runs if r.scenario == sc]
            extra[f"{sc}.png"] = plots.apex_plot(runs, title=PLOT_TITLES[sc])
        # summary.json holds the six policies of Table IV; the readings' runs are in
        # readings.json, their per-hop rows under csv/ beside the others.
        extra.update(
            {f"{MANAGED_DIR}/{csv_name(r)}": rows_to_csv(r.rows) for r in results[len(table_runs) :] + plant_results}
        )
        write_results(table_runs, out, extra=extra, check=check_out)
    print(f"wrote {out}: " + ", ".join(sorted(n for n in MANAGED_FILES if (out / n).exists())) + ", csv/")
    return 0


def main3d(args: argparse.Namespace) -> int:
    """``reproduce --3d``: the baselines on the 3-D scenarios into ``results/paper3d/``."""
    out = Path(args.out or "results/paper3d")
    with locked(out, check_out):
        results = run_many(paper3d.jobs(), workers=args.workers, progress=not args.quiet)
        meta = {"package_version": package_version(), "plant_version": _core.PLANT_VERSION}
        extra: dict[str, str | bytes] = {"table3d.md": paper3d.table3d(results, meta)}
        for sc in paper3d.SCENARIOS_3D:
            runs = [r for r in results if r.scenario == sc and r.seed == 0]
            extra[f"{sc}.png"] = plots.apex_plot(runs, title=f"{sc}, seed 0 (docs/environment3d.md)")
            # Per-hop rows of the plotted runs only: summary.json holds every run's metrics.
            extra.update({f"{MANAGED_DIR}/{csv_name(r)}": rows_to_csv(r.rows) for r in runs})
        files, _ = result_files(results, per_hop=False)
        publish(out, {**files, **extra}, check_out)
    print(f"wrote {out}: " + ", ".join(sorted(n for n in MANAGED_FILES if (out / n).exists())) + ", csv/")
    return 0
