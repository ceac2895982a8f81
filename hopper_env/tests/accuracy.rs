//! The accuracy constraint of docs/integrator.md, Accuracy: apex heights of a 150-hop
//! `lateral_050` run (constant setting 0.27 m) against the same run at rtol 1e-11.

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};

const HOPS: usize = 150;
const SETTING: f64 = 0.27;

fn apex_heights(integrator: serde_json::Value) -> Vec<f64> {
    let mut sc = Scenario::builtin("lateral_050").unwrap();
    if !integrator.is_null() {
        sc.overrides =
            serde_json::from_value(serde_json::json!({ "integrator": integrator })).unwrap();
        sc.validate().unwrap();
    }
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(0));
    (0..HOPS)
        .map(|_| {
            let r = env.step(SETTING).unwrap();
            assert!(!r.terminated, "{:?}", r.info.failure);
            r.info.apex_height
        })
        .collect()
}

fn max_deviation(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn apex_heights_against_rtol_1e_11() {
    let reference = apex_heights(serde_json::json!({
        "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12
    }));
    // The default tolerances (rtol 1e-7) miss 1e-7 m: 1.5e-7 m when measured
    // (results/perf/perf.md); this bound catches a regression of the default.
    let default = max_deviation(&apex_heights(serde_json::Value::Null), &reference);
    assert!(default < 5e-7, "default tolerances: {default:e} m");
    // rtol 3e-8 with the default ratios is the loosest of the measured sweep that holds
    // the 1e-7 m constraint (7.9e-8 m).
    let tight = max_deviation(
        &apex_heights(serde_json::json!({
            "rtol": 3e-8, "atol": 3e-9, "atol_fast": 3e-7
        })),
        &reference,
    );
    assert!(tight < 1e-7, "rtol 3e-8: {tight:e} m");
}
