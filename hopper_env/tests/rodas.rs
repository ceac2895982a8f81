//! `integrator.method = rodas5p` in the simulator (docs/integrator.md, Rodas5P).

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use serde_json::{json, Value};

fn scenario(name: &str, overrides: Value) -> Scenario {
    let mut sc = Scenario::builtin(name).unwrap();
    sc.overrides = serde_json::from_value(overrides).unwrap();
    sc.validate().unwrap();
    sc
}

fn tols(method: &str, rtol: f64) -> Value {
    json!({"integrator": {"method": method, "rtol": rtol, "atol": rtol / 10.0, "atol_fast": rtol * 10.0}})
}

fn env(sc: Scenario) -> HopperEnv {
    let mut e = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    e.reset(Some(0));
    e
}

/// Apex heights and steps per hop of `hops` hops at the setting 0.27 m.
fn apexes(sc: Scenario, hops: usize) -> (Vec<f64>, f64) {
    let mut e = env(sc);
    let mut steps = 0.0;
    let a = (0..hops)
        .map(|_| {
            let r = e.step(0.27).unwrap();
            assert!(!r.terminated, "{:?}", r.info.failure_detail);
            steps += r.info.integrator_steps;
            r.info.apex_height
        })
        .collect();
    (a, steps / hops as f64)
}

#[test]
fn explore() {
    let tight = json!({"integrator": {"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}});
    let (r, _) = apexes(scenario("lateral_050", tight), 20);
    for rtol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11] {
        let (a, steps) = apexes(scenario("lateral_050", tols("rodas5p", rtol)), 20);
        let worst = a
            .iter()
            .zip(&r)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        eprintln!("EXPLORE rtol {rtol:e}: {worst:e} m, {steps} steps/hop");
    }
}
