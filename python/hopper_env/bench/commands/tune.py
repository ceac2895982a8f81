"""``hopper-bench tune``: CMA-ES over a controller family's parameters on training
seeds (bench/tune.py; docs/harness.md, Tuned controllers)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopper_env.bench import tune
from hopper_env.bench.output import locked


def main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    tune.check_out(out)
    # Locked and checked before the search, as every writer (docs/harness.md, Output files).
    with locked(out, tune.OWNER):
        return _tune(args, out)


def _tune(args: argparse.Namespace, out: Path) -> int:
    result = tune.tune(
        args.family,
        args.scenario,
        args.train_seeds,
        args.generations,
        args.popsize,
        cma_seed=args.cma_seed,
        sigma0=args.sigma0,
        progress=not args.quiet,
        engine=args.engine,
        address=args.address,
        workers=args.workers,
    )
    written = tune.write_outputs(result, out)
    doc = result.document
    params = ", ".join(f"{k} = {v:.6g}" for k, v in doc["parameters"].items())
    print(
        f"{doc['family']}: mean tracking score {doc['best_score_cm']:.4f} cm on {', '.join(doc['scenarios'])} "
        f"x train seeds {','.join(map(str, doc['train_seeds']))} in {doc['wall_time_s']:.1f} s; {params}"
    )
    print(f"wrote {', '.join(map(str, written))}")
    return 0
