"""``hopper-bench``: run, reproduce, score, tune and train height controllers.

Exit codes: 0 success (or a passing score), 1 a failing score, 2 a usage or input
error (printed as one line, never a traceback): a bad argument, scenario or policy, a
policy that fails in any way or runs past ``--timeout-s``, a run with nothing scored in
``score``, an ``--out`` another writer holds; 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hopper_env import _core
from hopper_env.bench.action_mode import ACTION_MODES, clipped_warning, env_kwargs, policy_action_mode
from hopper_env.bench.engine import ENGINES, Job, iter_engine, run_many
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.output import (
    MANAGED_DIR,
    MANAGED_FILES,
    atomic_write,
    csv_name,
    locked,
    publish,
    result_files,
    rows_to_csv,
    strict_json,
    summary_json,
    summary_record,
    write_results,
)
from hopper_env.bench.paper import PLOT_TITLES, REPRODUCE_POLICIES, REPRODUCE_SCENARIOS
from hopper_env.bench.policies import resolve_policy
from hopper_env.bench.provenance import package_version
from hopper_env.bench.report import fmt, metrics_table, table_iv
from hopper_env.bench.scenario import resolve_scenario

#: Per-episode time limit of ``score`` (s): far beyond any scenario's run time (a few
#: seconds), so that only a hanging policy meets it.
SCORE_TIMEOUT_S = 600.0


def _parse_seeds(text: str) -> list[int]:
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part[1:]:
            a, b = part.split("-", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(part)
            seeds.extend(range(lo, hi + 1))
        else:
            seeds.append(int(part))
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(text)
    return seeds


def _warn_clipped(results: Sequence[Any]) -> None:
    for r in results:
        w = clipped_warning(
            r.policy, r.scenario, r.seed, r.metrics["clipped_actions"], r.metrics["hops"], r.action_mode
        )
        if w:
            print(w, file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    seeds = args.seeds
    resolve_scenario(args.scenario)
    policy = resolve_policy(args.policy)
    env_kwargs(policy, args.policy, policy_action_mode(policy, args.policy, args.action_mode))
    jobs = [(args.scenario, args.policy, s) for s in seeds]
    out = Path(args.out)
    with locked(out):
        results = run_many(
            jobs,
            workers=args.workers,
            progress=not args.quiet,
            timeout_s=args.timeout_s,
            action_mode=args.action_mode,
            model_knows_plant=args.model_knows_plant,
            engine=args.engine,
            address=args.address,
        )
        write_results(results, out, extra={"table.md": metrics_table(results)})
    for r in results:
        m = r.metrics
        print(
            f"{r.scenario} {r.policy} seed {r.seed}: tracking score {fmt(m['tracking_score_cm'])} cm, "
            f"mean abs {fmt(m['mean_abs_error_cm'])} cm, "
            f"rel {fmt(m['mean_rel_error_pct'])} %, max {fmt(m['max_abs_error_cm'])} cm, falls {m['falls']}, "
            f"clipped {m['clipped_actions']}"
        )
    _warn_clipped(results)
    print(f"wrote {out}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from hopper_env.bench import sweep as sweep_mod
    from hopper_env.bench import sweep_results
    from hopper_env.bench.engine import _progress
    from hopper_env.bench.episode import check_not_trained_on

    sw = sweep_mod.load(args.file)
    if args.engine == "ray":
        from hopper_env.bench.engine_ray import import_ray

        import_ray()
    # Every policy once in the driver, so that a bad one is one line before any cell runs.
    for g in sw.grids:
        for pol in g.policies:
            policy = resolve_policy(pol)
            policy_action_mode(policy, pol, None)
            for s in g.seeds:
                check_not_trained_on(policy, pol, s)
    out = Path(args.out)
    with locked(out, check=sweep_results.check_ours):
        store = sweep_results.Store(out, sw, resume=args.resume)
        todo = store.missing()
        n = len(sw.cells)
        if args.resume:
            print(f"{n - len(todo)} of {n} cells already in {out}; running {len(todo)}")
        jobs = [(dict(c.variant.scenario), c.policy, c.seed) for c in todo]
        bar = _progress(len(jobs), not args.quiet)
        try:
            if jobs:
                for i, r in iter_engine(
                    args.engine, jobs, args.workers, args.address, model_knows_plant=sw.model_knows_plant
                ):
                    store.add(todo[i], r)
                    bar(1)
        except KeyboardInterrupt:
            bar(0, close=True)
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
            bar(0, close=True)
        summary = store.finish()
    falls = sum(r["falls"] for r in summary["rows"])
    print(
        f"{sw.name}: {n} cells, {len(summary['rows'])} variant x policy rows, {falls} falls; "
        f"wrote {out}: sweep.json, cells.jsonl, summary.json, summary.md"
        + (", plots/" if (out / sweep_results.PLOTS_DIR).is_dir() else "")
    )
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from hopper_env.bench import plots, readings, stability_figure

    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise HarnessError("reproduce draws PNG plots and needs matplotlib: pip install 'hopper_env[plot]'") from None
    out = Path(args.out)
    policies = list(REPRODUCE_POLICIES)
    jobs: list[Job] = [(sc, pol, 0) for sc in REPRODUCE_SCENARIOS for pol in policies]
    # The readings table's runs beyond those (same seed, same bits, so not run twice).
    jobs += [j for j in readings.reading_jobs() if j not in jobs]
    plant_jobs = readings.plant_jobs()
    with locked(out):
        results = run_many(jobs, workers=args.workers, progress=not args.quiet)
        plant_results = run_many(plant_jobs, workers=args.workers, progress=not args.quiet, model_knows_plant=True)
        main = results[: len(policies) * len(REPRODUCE_SCENARIOS)]
        tables = readings.build(results, plant_results)
        sweeps = [stability_figure.sweep(p) for p in stability_figure.POLICIES]
        extra: dict[str, str | bytes] = {
            "table_iv.md": table_iv(main) + "\n" + readings.why_table_iv(tables, stability_maps(sweeps)),
            "readings.md": readings.readings_md(tables),
            "readings.json": readings.readings_json(
                strict_json(tables), {"package_version": package_version(), "plant_version": _core.PLANT_VERSION}
            ),
            "readings.csv": readings.readings_csv(tables),
            "stability.png": stability_figure.figure(sweeps),
            "stability.md": stability_md(stability_figure.summary_lines(sweeps)),
        }
        for sc in REPRODUCE_SCENARIOS:
            runs = [r for r in main if r.scenario == sc]
            extra[f"{sc}.png"] = plots.apex_plot(runs, title=PLOT_TITLES[sc])
        # summary.json holds the six policies of Table IV; the readings' runs are in
        # readings.json, their per-hop rows under csv/ beside the others.
        extra.update(
            {f"{MANAGED_DIR}/{csv_name(r)}": rows_to_csv(r.rows) for r in results[len(main) :] + plant_results}
        )
        write_results(main, out, extra=extra)
    print(f"wrote {out}: " + ", ".join(sorted(n for n in MANAGED_FILES if (out / n).exists())) + ", csv/")
    return 0


def stability_maps(sweeps: Sequence[Any]) -> dict[str, Any]:
    """Each sweep's return map at Table III's P_0 (400 kPa) and the two crossings, for
    the "Why our Table IV differs" section."""
    import numpy as np

    from hopper_env.bench import stability_figure as sf

    out: dict[str, Any] = {s.policy: dict(zip((round(p) for p in s.p_0), s.maps))[400000] for s in sweeps}
    lit = next(s for s in sweeps if s.policy == "paper_1d")
    p = np.array(lit.p_0)
    cross = sf.crossing(p, lit.dominant(), -1.0)
    crit = sf.crossing(p, sf.touchdown_force_ratio(lit), sf.CRITERION)
    out["crossing_kpa"] = None if cross is None else cross / 1e3
    out["criterion_kpa"] = None if crit is None else crit / 1e3
    return out


def stability_md(lines: list[str]) -> str:
    return (
        "# Stability of the apex-to-apex return map\n\n"
        "Generated by `hopper-bench reproduce`: vertical hopping at 0.50 m, plant and model told\n"
        "the same supply pressure P_0 (docs/baselines.md, Stability); `stability.png` draws\n"
        "the dominant eigenvalue against P_0.\n\n" + "".join(f"- {ln}\n" for ln in lines)
    )


def cmd_score(args: argparse.Namespace) -> int:
    """The fixed gate (--max-abs-error-cm) and/or the baseline gate (--baseline): with
    both, both must pass (see docs/ci.md)."""
    from hopper_env.bench import compare, reports

    limit = args.max_abs_error_cm
    if limit is None and args.baseline is None:
        raise HarnessError("score needs --max-abs-error-cm, --baseline or both")
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise HarnessError(f"--max-abs-error-cm must be a positive number, got {limit}")
    compare.check_settings(args.tol_abs_cm, args.tol_rel, args.alpha)
    policy = resolve_policy(args.policy)
    env_kwargs(policy, args.policy, policy_action_mode(policy, args.policy, args.action_mode))
    if args.baseline is not None:
        base = compare.select_policy(compare.load_run(args.baseline), args.baseline_policy, "--baseline-policy")
        plan = compare.plan_score(base, args.scenario, args.seeds)
    else:
        if not args.scenario:
            raise HarnessError("score needs --scenario (or --baseline to take the baseline's scenarios)")
        plan = [(sc, s) for sc in args.scenario for s in (args.seeds or [0])]
    for sc in dict.fromkeys(sc for sc, _ in plan):
        resolve_scenario(sc)
    jobs = [(sc, args.policy, s) for sc, s in plan]
    results = run_many(
        jobs,
        workers=args.workers,
        progress=False,
        timeout_s=args.timeout_s,
        action_mode=args.action_mode,
        model_knows_plant=args.model_knows_plant,
    )
    _warn_clipped(results)
    for r in results:
        if r.metrics["hops_scored"] == 0:
            raise HarnessError(
                f"nothing scored for {args.policy} on {r.scenario} seed {r.seed}: {r.metrics['not_scored']}"
            )
    records = [summary_record(r) for r in results]
    if args.out:
        atomic_write(Path(args.out) / "summary.json", summary_json(records))
    lines: list[str] = []
    cases: list[reports.Case] = []
    comp = None
    if limit is not None:
        for sc in dict.fromkeys(r.scenario for r in results):
            rs = [r for r in results if r.scenario == sc]
            worst = max(r.metrics["mean_abs_error_cm"] for r in rs)
            falls = sum(r.metrics["falls"] for r in rs)
            ok = falls == 0 and math.isfinite(worst) and worst <= limit
            lines.append(
                f"{'PASS' if ok else 'FAIL'}: {args.policy} on {sc} seeds {','.join(str(r.seed) for r in rs)}: "
                f"mean abs error {fmt(worst)} cm (limit {limit} cm), falls {falls}"
            )
        cases += reports.threshold_cases(records, limit)
    if args.baseline is not None:
        current = compare.Run(f"{args.policy} (this run)", records)
        comp = compare.compare_runs(base, current, args.tol_abs_cm, args.tol_rel, args.alpha, require_all_current=True)
        lines += [s.line() for s in comp.scenarios] + [comp.summary_line()]
        cases += reports.comparison_cases(comp)
    cases = reports.merge_cases(cases)
    for ln in lines:
        print(ln)
    title = f"hopper-bench score {args.policy}"
    reports.write_reports("score", title, cases, lines, comp, args.junit, args.json, args.github)
    return 0 if all(c.ok for c in cases) else 1


def cmd_compare(args: argparse.Namespace) -> int:
    from hopper_env.bench import compare, reports

    # Without --policy-a/-b, runs holding several policies pair by policy too.
    base, cur = compare.load_run(args.a), compare.load_run(args.b)
    if args.policy_a:
        base = compare.select_policy(base, args.policy_a, "--policy-a")
    if args.policy_b:
        cur = compare.select_policy(cur, args.policy_b, "--policy-b")
    comp = compare.compare_runs(base, cur, args.tol_abs_cm, args.tol_rel, args.alpha)
    lines = [s.line() for s in comp.scenarios] + [comp.summary_line()]
    for ln in lines:
        print(ln)
    for u in comp.unpaired:
        print(f"not compared: {u}")
    cases = reports.comparison_cases(comp)
    title = f"hopper-bench compare {args.a} {args.b}"
    reports.write_reports("compare", title, cases, lines, comp, args.junit, args.json, args.github)
    if args.out:
        out = Path(args.out)
        atomic_write(out / "comparison.md", reports.markdown(title, lines, cases, comp))
        atomic_write(out / "comparison.json", reports.report_json("compare", cases, lines, comp))
        try:
            atomic_write(out / "comparison.png", reports.comparison_png(comp))
        except ImportError:
            raise HarnessError(
                "compare --out draws a PNG and needs matplotlib: pip install 'hopper_env[plot]'"
            ) from None
        print(f"wrote {out}: comparison.md, comparison.json, comparison.png")
    return 0 if comp.ok else 1


def cmd_leaderboard(args: argparse.Namespace) -> int:
    """Every shipped policy (and any --policy) x the scenarios x held-out seeds into
    --out (docs/harness.md, Leaderboard)."""
    from hopper_env.bench import leaderboard as lb
    from hopper_env.bench import stats
    from hopper_env.bench.provenance import git_commit, scenario_hash, versions

    try:
        import matplotlib  # noqa: F401
        import scipy  # type: ignore[import-untyped,unused-ignore]  # noqa: F401
    except ImportError:
        raise HarnessError("leaderboard needs scipy and matplotlib: pip install 'hopper_env[ci]'") from None
    specs = ([] if args.no_shipped else lb.shipped_policies(Path("."))) + list(args.policy or [])
    specs = list(dict.fromkeys(specs))
    if not specs:
        raise HarnessError("leaderboard has no policy: give --policy, or drop --no-shipped")
    scenarios = list(dict.fromkeys(args.scenario or lb.SCENARIOS))
    texts = {sc: resolve_scenario(sc)[1] for sc in scenarios}
    policies = [resolve_policy(s) for s in specs]
    for pol, spec in zip(policies, specs):
        policy_action_mode(pol, spec)
    lb.check_seeds(args.seeds, policies, specs)
    jobs = [(sc, spec, seed) for spec in specs for sc in scenarios for seed in args.seeds]
    out = Path(args.out)
    with locked(out):
        results = run_many(
            jobs,
            workers=args.workers,
            progress=not args.quiet,
            timeout_s=args.timeout_s,
            engine=args.engine,
            address=args.address,
        )
        table = lb.cells(results)
        ranks = lb.ranking(table, scenarios)
        meta = {
            "package_version": package_version(),
            "plant_version": _core.PLANT_VERSION,
            "git_commit": git_commit(),
            "versions": versions("numpy", "scipy", "gymnasium"),
            "seeds": list(args.seeds),
            "scenarios": {sc: scenario_hash(texts[sc]) for sc in scenarios},
            "policies": specs,
            "command": lb.command_line(args.policy or [], args.no_shipped, args.scenario, args.seeds),
            "bootstrap": {
                "confidence": stats.CONFIDENCE,
                "n_resamples": stats.N_RESAMPLES,
                "method": stats.METHOD,
                "seed": lb.BOOTSTRAP_SEED,
            },
        }
        files, _ = result_files(results, per_hop=False)
        files.update(
            {
                "leaderboard.md": lb.markdown(table, ranks, scenarios, meta),
                "leaderboard.json": lb.leaderboard_json(table, ranks, meta),
                "leaderboard.png": lb.figure(table, ranks, scenarios),
            }
        )
        publish(out, files)
    _warn_clipped(results)
    for r in ranks[:5]:
        print(f"{r['rank']}. {r['policy']}: {fmt(r['overall_score_cm'])} cm, falls {r['falls']}")
    grid = f"{len(specs)} policies x {len(scenarios)} scenarios x {len(args.seeds)} seeds"
    print(f"wrote {out}: {', '.join(lb.FILES)}, summary.json ({grid})")
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    from hopper_env.bench import tune

    out = Path(args.out)
    if out.suffix != ".json":
        raise HarnessError(f"--out must name a .json file, got {out}")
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


def cmd_train(args: argparse.Namespace) -> int:
    from hopper_env.bench import train

    overrides: dict[str, Any] = {}
    for item in args.hyper or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise HarnessError(f"--hyper takes KEY=VALUE (a JSON value), got '{item}'")
        try:
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            raise HarnessError(f"--hyper {key}: '{value}' is not a JSON value") from None
    cfg = train.TrainConfig(
        algo=args.algo,
        scenarios=args.scenario or list(train.DEFAULT_SCENARIOS),
        timesteps=args.timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        out=Path(args.out),
        eval_every=args.eval_every or max(args.timesteps // 10, 1),
        eval_seeds=args.eval_seeds,
        eval_scenarios=args.eval_scenario,
        action=args.action,
        residual_scale=args.residual_scale,
        fall_penalty=args.fall_penalty,
        reward_scale=args.reward_scale,
        keep=args.keep,
        torch_threads=args.torch_threads,
        overrides=overrides,
        progress=not args.quiet,
    )
    doc = train.train(cfg)
    kept = doc["eval_kept"]
    per = ", ".join(f"{k} {v:.3f}" for k, v in kept["per_scenario_cm"].items())
    print(
        f"{doc['algorithm']}: {doc['timesteps']} steps in {doc['wall_time_s']:.0f} s "
        f"({doc['steps_per_s']:.0f} steps/s); kept step {doc['kept']['timesteps']}: "
        f"eval tracking score {kept['mean_cm']:.4f} cm ({per}), falls {kept['falls']}"
    )
    print(f"wrote {args.out}: actor.npz, model.zip, train.json, learning_curve.csv, learning_curve.png")
    return 0


def _add_model_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model-knows-plant",
        action="store_true",
        help="tell the model baselines the scenario's plant overrides (default: they model the nominal plant)",
    )


def _add_gate_flags(p: argparse.ArgumentParser) -> None:
    from hopper_env.bench import compare

    p.add_argument(
        "--tol-abs-cm",
        type=float,
        default=compare.TOL_ABS_CM,
        help=f"a cell may be worse by this many cm plus --tol-rel x baseline (default {compare.TOL_ABS_CM})",
    )
    p.add_argument(
        "--tol-rel",
        type=float,
        default=compare.TOL_REL,
        help=f"relative part of the tolerance, 0.05 = 5 %% (default {compare.TOL_REL})",
    )
    p.add_argument(
        "--alpha",
        type=float,
        default=compare.ALPHA,
        help=f"level of the one-sided paired Wilcoxon test over seeds, run from "
        f"{compare.MIN_SEEDS_FOR_TEST} changed seeds on (default {compare.ALPHA})",
    )
    p.add_argument("--junit", metavar="FILE", help="write a JUnit XML report (one testcase per scenario x seed)")
    p.add_argument("--json", metavar="FILE", help="write a JSON report")
    p.add_argument(
        "--github",
        action="store_true",
        help="print GitHub Actions annotations; append a job summary to $GITHUB_STEP_SUMMARY",
    )


def _add_engine_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="local",
        help="local: a process pool on this machine (default); ray: Ray tasks (needs the [ray] extra)",
    )
    p.add_argument(
        "--address",
        default=None,
        help="with --engine ray: the Ray cluster to use, e.g. auto (default: start a local Ray instance)",
    )


def _add_action_mode_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--action-mode",
        choices=ACTION_MODES,
        default=None,
        help="units of the policy's output, for a policy without an action_mode attribute (default: metres)",
    )


class _OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line and exit code 2."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog="hopper-bench", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def seeds(text: str) -> list[int]:
        try:
            return _parse_seeds(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"seeds must be non-negative integers like 0,1,2 or 0-9, got '{text}'"
            ) from None

    def timeout(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got '{text}'")
        return value

    r = sub.add_parser("run", help="run one scenario with one policy over seeds")
    r.add_argument("--scenario", required=True, help="builtin name or path to a JSON file")
    r.add_argument("--policy", required=True, help="baseline name or module:callable")
    r.add_argument("--seeds", type=seeds, default=[0], help="e.g. 0,1,2 or 0-9 (default 0)")
    r.add_argument("--out", default="results/run", help="output directory")
    r.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--timeout-s", type=timeout, default=None, help="end an episode after this many seconds (default: off)"
    )
    _add_action_mode_flag(r)
    _add_model_flag(r)
    _add_engine_flags(r)
    r.set_defaults(func=cmd_run)

    sw = sub.add_parser("sweep", help="run a sweep file's grid of scenario variants x policies x seeds")
    sw.add_argument("file", help="sweep JSON file (docs/harness.md, Sweeps)")
    sw.add_argument("--out", required=True, help="output directory")
    sw.add_argument("--workers", type=int, default=None, help="processes or local Ray CPUs (default: cores)")
    sw.add_argument("--resume", action="store_true", help="keep the cells already in --out; run only the missing")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_engine_flags(sw)
    sw.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("reproduce", help="the paper's experiments into results/paper/")
    rp.add_argument("--out", default="results/paper")
    rp.add_argument("--workers", type=int, default=None)
    rp.add_argument("--quiet", action="store_true")
    rp.set_defaults(func=cmd_reproduce)

    s = sub.add_parser(
        "score",
        help="exit 1 when the policy's mean abs error exceeds a limit or it falls, "
        "or when its tracking score is worse than a baseline's",
    )
    s.add_argument("--scenario", action="append", help="repeatable; default with --baseline: the baseline's")
    s.add_argument("--policy", required=True)
    s.add_argument("--max-abs-error-cm", type=float, default=None)
    s.add_argument("--baseline", metavar="PATH", help="summary.json or results directory to compare against")
    s.add_argument("--baseline-policy", help="the baseline's policy, when it holds several")
    s.add_argument("--seeds", type=seeds, default=None, help="default 0, or with --baseline the baseline's")
    s.add_argument("--out", help="also write the run's summary.json here (a baseline for later runs)")
    s.add_argument("--workers", type=int, default=None)
    s.add_argument(
        "--timeout-s",
        type=timeout,
        default=SCORE_TIMEOUT_S,
        help=f"end an episode after this many seconds, a usage error (default {SCORE_TIMEOUT_S:g})",
    )
    _add_model_flag(s)
    _add_gate_flags(s)
    _add_action_mode_flag(s)
    s.set_defaults(func=cmd_score)

    def integer(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got '{text}'") from None

    from hopper_env.tuned import FAMILIES, TRAIN_SEED_MIN

    t = sub.add_parser("tune", help="CMA-ES over a controller family's parameters on training seeds")
    t.add_argument("--family", required=True, choices=sorted(FAMILIES))
    t.add_argument("--scenario", action="append", required=True, help="repeatable; the cost is the mean over all")
    t.add_argument(
        "--train-seeds", type=seeds, required=True, help=f"e.g. 100-103; each >= {TRAIN_SEED_MIN} (0-99 are scored)"
    )
    t.add_argument("--generations", type=integer, default=30)
    t.add_argument("--popsize", type=integer, default=12)
    t.add_argument("--cma-seed", type=integer, default=1, help="seed of CMA-ES's sampling (default 1)")
    t.add_argument("--sigma0", type=float, default=1.0, help="initial step, in units of each parameter's scale")
    t.add_argument("--out", required=True, help="parameter file PATH.json; PATH.csv and PATH.png beside it")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--workers", type=int, default=None, help="with --engine ray: tasks per generation (default: CPUs)")
    _add_engine_flags(t)
    t.set_defaults(func=cmd_tune)

    from hopper_env.bench import leaderboard as lb

    lbp = sub.add_parser("leaderboard", help="every shipped policy x scenarios x held-out seeds, ranked")
    lbp.add_argument(
        "--policy", action="append", help="repeatable; scored after the shipped policies (baselines, results/*/)"
    )
    lbp.add_argument("--no-shipped", action="store_true", help="score only the --policy ones")
    lbp.add_argument("--scenario", action="append", help=f"repeatable (default: {', '.join(lb.SCENARIOS)})")
    lbp.add_argument(
        "--seeds",
        type=seeds,
        default=list(lb.DEFAULT_SEEDS),
        help=f"held-out seeds, at least {lb.MIN_SEEDS} (default 0-9)",
    )
    lbp.add_argument("--out", default="results/leaderboard")
    lbp.add_argument("--workers", type=int, default=None)
    lbp.add_argument("--quiet", action="store_true")
    lbp.add_argument("--timeout-s", type=timeout, default=SCORE_TIMEOUT_S, help="per episode (default %(default)g)")
    _add_engine_flags(lbp)
    lbp.set_defaults(func=cmd_leaderboard)

    from hopper_env.bench import train as tr

    tr_ = sub.add_parser("train", help="PPO or SAC (stable-baselines3, the [rl] extra) on the native vector env")
    tr_.add_argument("--algo", choices=tr.ALGOS, default="ppo", help="default ppo")
    tr_.add_argument(
        "--scenario",
        action="append",
        help="repeatable; sub-environments are split over them (default: the six leaderboard scenarios)",
    )
    tr_.add_argument(
        "--timesteps", type=integer, default=tr.DEFAULT_TIMESTEPS, help=f"hops in all (default {tr.DEFAULT_TIMESTEPS})"
    )
    tr_.add_argument(
        "--seed", type=integer, default=100, help=f"training seed >= {TRAIN_SEED_MIN}; env i gets seed + i (100)"
    )
    tr_.add_argument("--n-envs", type=integer, default=12, help="sub-environments (default 12)")
    tr_.add_argument("--out", required=True, help="output directory")
    tr_.add_argument("--eval-every", type=integer, default=None, help="steps between evaluations (default: a tenth)")
    tr_.add_argument(
        "--eval-seeds",
        type=seeds,
        default=list(tr.DEFAULT_EVAL_SEEDS),
        help="held-out evaluation seeds (default 90-94; the leaderboard scores 0-9)",
    )
    tr_.add_argument("--eval-scenario", action="append", help="repeatable (default: the training scenarios)")
    tr_.add_argument(
        "--action",
        choices=("residual", "normalized"),
        default="residual",
        help="environment v1's residual on exact_td_1d (default) or its normalized setting",
    )
    tr_.add_argument(
        "--residual-scale",
        type=float,
        default=tr.DEFAULT_RESIDUAL_SCALE,
        help=f"m of setting per unit action (default {tr.DEFAULT_RESIDUAL_SCALE})",
    )
    tr_.add_argument(
        "--fall-penalty",
        type=float,
        default=None,
        help="override the training scenarios' fall_penalty (default: each scenario's own; "
        "v1's reward already charges a failure the hops it loses)",
    )
    tr_.add_argument(
        "--reward-scale",
        type=float,
        default=tr.DEFAULT_REWARD_SCALE,
        help=f"reward multiplier (default {tr.DEFAULT_REWARD_SCALE:g}: cm)",
    )
    tr_.add_argument("--keep", choices=("best", "last"), default="best", help="which evaluated actor to keep")
    tr_.add_argument("--torch-threads", type=integer, default=1, help="default 1")
    tr_.add_argument("--hyper", action="append", metavar="KEY=VALUE", help="override a hyperparameter (JSON value)")
    tr_.add_argument("--quiet", action="store_true", help="no progress bar")
    tr_.set_defaults(func=cmd_train)

    c = sub.add_parser("compare", help="compare run B against run A on the tracking score (exit 1 when B is worse)")
    c.add_argument("a", help="baseline: summary.json or results directory")
    c.add_argument("b", help="candidate: summary.json or results directory")
    c.add_argument("--policy-a", help="A's policy, when it holds several on a scenario")
    c.add_argument("--policy-b", help="B's policy, when it holds several on a scenario")
    c.add_argument("--out", help="write comparison.md, comparison.json and comparison.png here")
    _add_gate_flags(c)
    c.set_defaults(func=cmd_compare)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HarnessError as e:
        print(f"hopper-bench: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError) as e:
        print(f"hopper-bench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hopper-bench: interrupted; earlier results are intact", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
