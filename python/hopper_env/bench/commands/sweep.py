"""``hopper-bench sweep``: a sweep file's grid of scenario variants x policies x seeds
(docs/harness.md, Sweeps), resumable cell by cell."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hopper_env.bench import sweep as sweep_mod
from hopper_env.bench import sweep_results
from hopper_env.bench.commands.common import preflight
from hopper_env.bench.engine import iter_engine, run_bar
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import locked


def main(args: argparse.Namespace) -> int:
    sw = sweep_mod.load(args.file)
    if args.engine == "ray":
        from hopper_env.bench.engine_ray import import_ray

        import_ray()
    # Every policy once in the driver, so that a bad one is one line before any cell runs.
    for g in sw.grids:
        for pol in g.policies:
            preflight(pol, seeds=g.seeds, timeout_s=getattr(args, "timeout_s", None))
    out = Path(args.out)
    with locked(out, check=sweep_results.check_ours):
        store = sweep_results.Store(out, sw, resume=args.resume)
        n = len(sw.cells)
        code = _run_cells(args, sw, store, out)
        if code:
            return code
        summary = store.finish()
    falls = sum(r["falls"] for r in summary["rows"])
    print(
        f"{sw.name}: {n} cells, {len(summary['rows'])} variant x policy rows, {falls} falls; "
        f"wrote {out}: sweep.json, cells.jsonl, summary.json, summary.md"
        + (", plots/" if (out / sweep_results.PLOTS_DIR).is_dir() else "")
    )
    return 0


def _run_cells(args: argparse.Namespace, sw: sweep_mod.Sweep, store: sweep_results.Store, out: Path) -> int:
    """The cells not yet in `store`, each stored as it finishes; 130 on Ctrl-C (the
    finished cells kept for ``--resume``), else 0."""
    todo = store.missing()
    n = len(sw.cells)
    if args.resume:
        print(f"{n - len(todo)} of {n} cells already in {out}; running {len(todo)}")
    jobs = [(dict(c.variant.scenario), c.policy, c.seed) for c in todo]
    bar = run_bar(len(jobs), not args.quiet)
    try:
        if jobs:
            for i, r in iter_engine(
                args.engine, jobs, args.workers, args.address, model_knows_plant=sw.model_knows_plant
            ):
                store.add(todo[i], r)
                bar.update(1)
    except KeyboardInterrupt:
        bar.close()
        print(
            f"hopper-bench: interrupted; {len(store.done)} of {n} cells kept in {out}: "
            "rerun with --resume to run the rest",
            file=sys.stderr,
        )
        return 130
    except HarnessError as e:
        raise HarnessError(
            f"{e}; {len(store.done)} of {n} cells kept in {out}: rerun with --resume to run the rest"
        ) from None
    finally:
        bar.close()
    return 0
