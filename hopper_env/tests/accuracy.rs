//! The accuracy constraint of docs/integrator.md, Accuracy: apex heights of runs of up to
//! 150 hops (the whole of `vertical`, 150-hop `lateral_050` and `lateral_045`) at a
//! constant setting of 0.27 m against the same runs with DOPRI5 at rtol 1e-11, for the
//! default (DOP853 at rtol 1e-6) and for the previous default (DOPRI5 at rtol 3e-8).

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};

const HOPS: usize = 150;
const SETTING: f64 = 0.27;

fn apex_heights(name: &str, integrator: serde_json::Value) -> Vec<f64> {
    let mut sc = Scenario::builtin(name).unwrap();
    if !integrator.is_null() {
        sc.overrides =
            serde_json::from_value(serde_json::json!({ "integrator": integrator })).unwrap();
        sc.validate().unwrap();
    }
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(0));
    let mut apexes = Vec::new();
    while apexes.len() < HOPS {
        let r = env.step(SETTING).unwrap();
        assert!(!r.terminated, "{name}: {:?}", r.info.failure);
        apexes.push(r.info.apex_height);
        if r.truncated {
            break;
        }
    }
    apexes
}

fn max_deviation(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

const REFERENCE: &str = r#"{"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}"#;

fn deviation(name: &str, integrator: serde_json::Value) -> f64 {
    let reference = apex_heights(name, serde_json::from_str(REFERENCE).unwrap());
    max_deviation(&apex_heights(name, integrator), &reference)
}

#[test]
fn default_holds_apex_heights_within_5e_8_m_of_dopri5_at_rtol_1e_11() {
    let devs: Vec<(&str, f64)> = ["vertical", "lateral_050", "lateral_045"]
        .into_iter()
        .map(|name| (name, deviation(name, serde_json::Value::Null)))
        .collect();
    eprintln!("default against the reference: {devs:?}");
    for (name, default) in devs {
        // Measured on plant version 3: 7.0e-10, 5.4e-9, 5.4e-9 m (the constraint of 1e-7
        // m held ten times over); plant version 4's stiffer attitude damping (k_v_att =
        // 40) raises the lateral runs to 3.6e-8 m (docs/integrator.md, Accuracy), held
        // here at 5e-8 m, half the constraint.
        assert!(default < 5e-8, "{name}, default: {default:e} m");
    }
}

#[test]
fn dopri5_holds_1e_7_m_at_rtol_3e_8_and_misses_it_at_3e_7() {
    for name in ["vertical", "lateral_050", "lateral_045"] {
        // Measured: 4.1e-8, 6.0e-8, 6.0e-8 m at rtol 3e-8 (the previous default), and
        // 2.1e-7, 3.6e-7, 3.6e-7 m at rtol 3e-7 (plant version 3).
        let dopri5 = deviation(
            name,
            serde_json::json!({"method": "dopri5", "rtol": 3e-8, "atol": 3e-9, "atol_fast": 3e-7}),
        );
        assert!(dopri5 < 1e-7, "{name}, dopri5 at rtol 3e-8: {dopri5:e} m");
        // Looser, it misses, so the test can tell tolerances apart.
        let loose = deviation(
            name,
            serde_json::json!({"method": "dopri5", "rtol": 3e-7, "atol": 3e-8, "atol_fast": 3e-6}),
        );
        assert!(loose > 1e-7, "{name}, dopri5 at rtol 3e-7: {loose:e} m");
    }
}
