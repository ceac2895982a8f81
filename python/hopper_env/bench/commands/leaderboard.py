"""``hopper-bench leaderboard``: every shipped policy (and any ``--policy``) x the
scenarios x held-out seeds, ranked, into ``--out`` (docs/harness.md, Leaderboard)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopper_env.bench import leaderboard as lb
from hopper_env.bench import leaderboard3d as lb3d
from hopper_env.bench.commands.common import check_out, preflight, warn_clipped
from hopper_env.bench.engine import run_many
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.escape import printable
from hopper_env.bench.extras import require
from hopper_env.bench.output import locked, publish, result_files
from hopper_env.bench.reports import fmt
from hopper_env.scenarios import resolve_scenario, scenario_model


def main(args: argparse.Namespace) -> int:
    require("leaderboard needs scipy and matplotlib", "ci", "matplotlib", "scipy")
    specs = ([] if args.no_shipped else lb.shipped_policies(Path("."))) + list(args.policy or [])
    specs = list(dict.fromkeys(specs))
    if not specs:
        raise HarnessError("leaderboard has no policy: give --policy, or drop --no-shipped")
    specs_sc = list(dict.fromkeys(args.scenario or (*lb.SCENARIOS, *lb3d.SCENARIOS_3D)))
    # Results are keyed by the scenario's name (a file's JSON `name`, not its path),
    # so the board is too, and two files of one name are refused before any episode.
    resolved = [resolve_scenario(sc) for sc in specs_sc]
    scenarios = [name for name, _ in resolved]
    texts = dict(resolved)
    # The board's table takes the planar scenarios, its 3-D section the 3-D ones.
    spatial = {name for name, text in resolved if scenario_model(text) == "3d"}
    if len(texts) != len(specs_sc):
        twice = next(n for n in scenarios if scenarios.count(n) > 1)
        raise HarnessError(f"two --scenario files are both named '{twice}'; the board keys scenarios by name")
    # The tuned controllers made on the 3-D plant: its section only.
    extra3 = [s for s in ([] if args.no_shipped else lb3d.shipped_policies_3d(Path("."))) if s not in specs]
    policies = [preflight(s, timeout_s=args.timeout_s) for s in specs + extra3]
    lb.check_seeds(args.seeds, policies, specs + extra3)
    # Protocol 2: a scenario that draws nothing from its seed is scored once.
    per_sc = {sc: lb.scored_seeds(texts[name], args.seeds) for sc, name in zip(specs_sc, scenarios)}
    names = dict(zip(specs_sc, scenarios))
    flat_sc = [sc for sc in specs_sc if names[sc] not in spatial]
    jobs = [(sc, spec, seed) for spec in specs for sc in flat_sc for seed in per_sc[sc]]
    on_3d = [spec for spec in specs if lb3d.runs_on_3d(spec)] + extra3
    jobs3 = [(sc, spec, seed) for spec in on_3d for sc in specs_sc if names[sc] in spatial for seed in per_sc[sc]]
    if not flat_sc:
        raise HarnessError("leaderboard needs a planar scenario; the 3-D ones form its 3-D section")
    scenarios = [names[sc] for sc in flat_sc]
    out = Path(args.out)
    with locked(out, check_out):
        results = run_many(
            jobs + jobs3,
            workers=args.workers,
            progress=not args.quiet,
            timeout_s=args.timeout_s,
            engine=args.engine,
            address=args.address,
        )
        results3 = results[len(jobs) :]
        results = results[: len(jobs)]
        sc3 = [names[sc] for sc in specs_sc if names[sc] in spatial]
        sec3 = lb3d.section(results3, sc3, [s for s in specs if s not in on_3d]) if sc3 else None
        table, seed_cells = lb.aggregate_zoo(lb.cells(results))
        ranks = lb.ranking(table, scenarios)
        command = lb.command_line(args.policy or [], args.no_shipped, args.scenario, args.seeds)
        meta = lb.metadata(args.seeds, scenarios, texts, specs, command)
        files, _ = result_files(results + results3, per_hop=False)
        md = lb.markdown(table, ranks, scenarios, meta, seed_cells)
        doc = lb.leaderboard_json(table, ranks, meta, seed_cells)
        if sec3 is not None:
            md += lb3d.markdown(sec3)
            doc = lb3d.with_section(doc, sec3)
        files.update(
            {"leaderboard.md": md, "leaderboard.json": doc, "leaderboard.png": lb.figure(table, ranks, scenarios)}
        )
        publish(out, files, check_out)
    warn_clipped(results)
    for r in ranks[:5]:
        print(f"{r['rank']}. {printable(r['policy'])}: {fmt(r['overall_score_cm'])} cm, falls {r['falls']}")
    grid = f"{len(specs)} policies x {len(scenarios)} scenarios, {len(jobs)} episodes"
    if sec3 is not None:
        grid += f"; 3-D section: {len(on_3d)} policies x {len(sec3['scenarios'])} scenarios, {len(jobs3)} episodes"
    print(f"wrote {printable(str(out))}: {', '.join(lb.FILES)}, summary.json ({grid})")
    return 0
