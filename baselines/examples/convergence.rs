//! The paper's convergence and timing claims, measured in closed loop (Section III: the
//! Runge-Kutta integration "converges in six or seven steps to a solution within a
//! 0.01 % relative error tolerance"; Section V: "Since the model solutions both converge
//! so quickly, implementation on a real robot is feasible").
//!
//! Every model baseline flies the paper's three scenarios (seed 0, f64 observations, as
//! `closed_loop.rs`); each decision's work is read from `baselines::stats` and its wall
//! time from one `Instant` around `act`. The counts are deterministic; the times are
//! this machine's under its load at the time (written into the file).
//!
//! `cargo run --release -p baselines --example convergence -- results/paper/convergence`
//! writes `<stem>.md` and `<stem>.json` (docs/baselines.md, Convergence and timing).
use std::fmt::Write as _;
use std::time::Instant;

use baselines::stats::{self, SolveStats};
use baselines::{is_model_baseline, make, NAMES};
use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use serde_json::{json, Value};

/// The scenarios of the paper's experiments.
const SCENARIOS: [&str; 3] = ["vertical", "lateral_050", "lateral_045"];

/// One decision: its counters and wall time, s.
struct Decision {
    stats: SolveStats,
    seconds: f64,
}

/// The decisions of one episode and how it ended.
fn flown(scenario: &str, policy: &str) -> (Vec<Decision>, Option<String>) {
    let sc = Scenario::builtin(scenario).expect("builtin scenario");
    let mut env = HopperEnv::new(sc, ActionMode::Metres).expect("valid scenario");
    let mut obs = env.reset(Some(0));
    let mut pol = make(policy, &env.config().plant).expect("baseline");
    let mut out = Vec::new();
    loop {
        stats::take();
        let t0 = Instant::now();
        let a = pol.act(&obs);
        let seconds = t0.elapsed().as_secs_f64();
        out.push(Decision {
            stats: stats::take(),
            seconds,
        });
        let r = env.step(a).expect("a valid setting");
        obs = r.obs;
        if let Some(f) = r.info.failure {
            let at = format!("{f} at hop {}", out.len());
            return (out, Some(at));
        }
        if r.terminated || r.truncated {
            return (out, None);
        }
    }
}

/// min, median, p95, max (nearest rank) of `v`, which must not be empty.
fn quartet<T: Copy + PartialOrd>(v: &[T]) -> [T; 4] {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).expect("comparable"));
    let rank = |q: f64| s[((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    [s[0], rank(0.5), rank(0.95), s[s.len() - 1]]
}

fn cell<T: std::fmt::Display>(q: [T; 4]) -> String {
    format!("{} / {} / {} / {}", q[0], q[1], q[2], q[3])
}

/// Figures of a set of decisions (one run or several).
fn summary(ds: &[&Decision]) -> Value {
    // Steps per integration, one entry per integration (a decision of k integrations
    // spreads its steps evenly only in the mean, so the per-decision mean is used).
    let per_int: Vec<f64> = ds
        .iter()
        .filter(|d| d.stats.integrations > 0)
        .map(|d| d.stats.steps as f64 / d.stats.integrations as f64)
        .collect();
    let steps: Vec<u32> = ds.iter().map(|d| d.stats.steps).collect();
    let ints: Vec<u32> = ds.iter().map(|d| d.stats.integrations).collect();
    let evals: Vec<u32> = ds.iter().map(|d| d.stats.evals).collect();
    let us: Vec<f64> = ds.iter().map(|d| d.seconds * 1e6).collect();
    let single: Vec<u32> = ds
        .iter()
        .filter(|d| d.stats.integrations == 1)
        .map(|d| d.stats.steps)
        .collect();
    let six_seven = single.iter().filter(|&&s| s == 6 || s == 7).count();
    json!({
        "decisions": ds.len(),
        "integrations_per_decision": quartet(&ints),
        "steps_per_decision": quartet(&steps),
        "steps_per_integration_mean": if per_int.is_empty() { Value::Null } else { json!(quartet(&per_int)) },
        "evals_per_decision": quartet(&evals),
        "one_integration_decisions": single.len(),
        "one_integration_in_6_or_7_steps": six_seven,
        "microseconds_per_decision": quartet(&us),
    })
}

fn q4(v: &Value) -> [String; 4] {
    let a = v.as_array().expect("quartet");
    let f = |x: &Value| {
        let x = x.as_f64().expect("number");
        if x.fract() == 0.0 {
            format!("{x:.0}")
        } else {
            format!("{x:.1}")
        }
    };
    [f(&a[0]), f(&a[1]), f(&a[2]), f(&a[3])]
}

fn main() {
    let stem = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "results/paper/convergence".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into());
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let policies: Vec<&str> = NAMES
        .iter()
        .copied()
        .filter(|n| is_model_baseline(n))
        .collect();
    let mut rows = Vec::new();
    let mut md = String::new();
    let _ = writeln!(md, "# Convergence and timing of the model solves\n");
    let _ = writeln!(
        md,
        "Written by `cargo run --release -p baselines --example convergence -- {stem}` \
         (baselines/examples/convergence.rs; docs/baselines.md, Convergence and timing). Every model \
         baseline flies `vertical`, `lateral_050` and `lateral_045` (seed 0, f64 observations, the \
         default plant); each decision is one call of the policy at an apex. The paper's claim \
         (Section III): the Runge-Kutta integration \"converges in six or seven steps to a solution \
         within a 0.01 % relative error tolerance\"; a step here is an accepted Dormand-Prince step of \
         the stance integration (`Tolerance::PAPER`, rtol 1e-4; `exact_td_*` integrate at rtol 1e-10), \
         an integration runs from lift-off back to touch-down, and a fixed-point reading integrates \
         once per evaluation of its map. Figures are min / median / p95 / max over the decisions \
         (nearest rank).\n"
    );
    let _ = writeln!(
        md,
        "The counts are deterministic. The wall times are not: they are this machine's ({cpus} \
         logical CPUs, 1-minute load average {load} when the run started, shared with other \
         work), one `Instant` around each decision, so the p95 and max include preemption.\n"
    );
    let _ = writeln!(
        md,
        "| controller | scenario | decisions | integrations / decision | steps / decision | RHS evaluations / decision | single integrations in 6-7 steps | us / decision | end |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for &policy in &policies {
        let mut all: Vec<Decision> = Vec::new();
        let mut per_scenario = Vec::new();
        for scenario in SCENARIOS {
            let (ds, end) = flown(scenario, policy);
            let refs: Vec<&Decision> = ds.iter().collect();
            let s = summary(&refs);
            per_scenario.push((scenario, s, end));
            all.extend(ds);
        }
        let refs: Vec<&Decision> = all.iter().collect();
        let total = summary(&refs);
        for (scenario, s, end) in per_scenario.into_iter().chain([("all three", total, None)]) {
            let share = if s["one_integration_decisions"].as_u64() == Some(0) {
                "-".to_string()
            } else {
                format!(
                    "{} of {}",
                    s["one_integration_in_6_or_7_steps"], s["one_integration_decisions"]
                )
            };
            let _ = writeln!(
                md,
                "| `{policy}` | {scenario} | {} | {} | {} | {} | {share} | {} | {} |",
                s["decisions"],
                cell(q4(&s["integrations_per_decision"])),
                cell(q4(&s["steps_per_decision"])),
                cell(q4(&s["evals_per_decision"])),
                cell(q4(&s["microseconds_per_decision"])),
                end.as_deref().unwrap_or("-"),
            );
            rows.push(json!({"policy": policy, "scenario": scenario, "end": end, "figures": s}));
        }
    }
    let json = json!({
        "command": format!("cargo run --release -p baselines --example convergence -- {stem}"),
        "load_average_1min": load,
        "logical_cpus": cpus,
        "rows": rows,
    });
    std::fs::write(format!("{stem}.md"), md).expect("write the markdown");
    std::fs::write(
        format!("{stem}.json"),
        serde_json::to_string_pretty(&json).expect("json") + "\n",
    )
    .expect("write the json");
    println!("wrote {stem}.md and {stem}.json");
}
