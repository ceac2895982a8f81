//! Apex heights in closed loop in the core, with f64 observations: every baseline on the
//! paper's three scenarios (seed 0) under each integrator setting, against a reference
//! setting (docs/integrator.md, Accuracy in closed loop). `closed_loop_accuracy.py` runs
//! it beside its own run through gymnasium, whose policies see float32 observations.
//!
//! `cargo run --release -p baselines --example closed_loop -- '<json>'` with
//! `{"reference": {...}, "settings": {"label": {...} or null}, "bound": 1e-7}`; prints
//! one JSON object with a row per (scenario, policy).
use baselines::{make, oracle_setting, NAMES, ORACLE_NAME};
use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use serde_json::{json, Value};

/// The scenarios of the paper's experiments.
const SCENARIOS: [&str; 3] = ["vertical", "lateral_050", "lateral_045"];

/// Apex heights of the episode up to its end or failure, and the integrator steps.
fn flown(scenario: &str, policy: &str, integrator: &Value) -> (Vec<f64>, f64) {
    let mut sc = Scenario::builtin(scenario).expect("builtin scenario");
    if !integrator.is_null() {
        sc.overrides = serde_json::from_value(json!({ "integrator": integrator }))
            .expect("integrator overrides");
        sc.validate().expect("valid overrides");
    }
    let mut env = HopperEnv::new(sc, ActionMode::Metres).expect("valid scenario");
    let mut obs = env.reset(Some(0));
    let mut model =
        (policy != ORACLE_NAME).then(|| make(policy, &env.config().plant).expect("baseline"));
    let (mut apexes, mut steps) = (Vec::new(), 0.0);
    loop {
        // The oracle's tolerance is the Python wrapper's default.
        let a = match model.as_mut() {
            Some(p) => p.act(&obs),
            None => oracle_setting(&env, 1e-7),
        };
        let r = env.step(a).expect("a valid setting");
        steps += r.info.integrator_steps;
        obs = r.obs;
        if r.info.failure.is_some() {
            break;
        }
        apexes.push(r.info.apex_height);
        if r.terminated || r.truncated {
            break;
        }
    }
    (apexes, steps)
}

fn main() {
    let arg = std::env::args().nth(1).expect("a JSON argument");
    let spec: Value = serde_json::from_str(&arg).expect("JSON");
    let bound = spec["bound"].as_f64().expect("bound");
    let settings = spec["settings"].as_object().expect("settings");
    let mut rows = Vec::new();
    for scenario in SCENARIOS {
        for policy in NAMES.iter().copied().chain([ORACLE_NAME]) {
            let (reference, _) = flown(scenario, policy, &spec["reference"]);
            let mut row = json!({"scenario": scenario, "policy": policy});
            for (label, setting) in settings {
                let (run, steps) = flown(scenario, policy, setting);
                let n = run.len().min(reference.len());
                let dev: Vec<f64> = (0..n).map(|k| (run[k] - reference[k]).abs()).collect();
                row[label] = json!({
                    "max_dev_m": dev.iter().copied().fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d)))),
                    "first_hop_over_bound": dev.iter().position(|&d| d > bound).map(|k| k + 1),
                    "hops": run.len(),
                    "reference_hops": reference.len(),
                    "steps": steps,
                });
            }
            rows.push(row);
        }
    }
    println!("{}", json!({ "rows": rows }));
}
