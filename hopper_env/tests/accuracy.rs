//! The accuracy constraint of docs/integrator.md, Accuracy: apex heights of runs of up to
//! 150 hops (the whole of `vertical`, 150-hop `lateral_050` and `lateral_045`) at a
//! constant setting of 0.27 m against the same runs at rtol 1e-11, for the default
//! DOPRI5 and for DOP853 (`integrator.method`) at the loosest measured tolerances that
//! hold it.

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

#[test]
fn default_tolerances_hold_apex_heights_within_1e_7_m_of_rtol_1e_11() {
    for name in ["vertical", "lateral_050", "lateral_045"] {
        let reference = apex_heights(
            name,
            serde_json::json!({"rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}),
        );
        // Measured: 4.1e-8, 7.9e-8, 7.9e-8 m (docs/integrator.md, Accuracy).
        let default = max_deviation(&apex_heights(name, serde_json::Value::Null), &reference);
        assert!(default < 1e-7, "{name}, default tolerances: {default:e} m");
        // The earlier default misses it, so the test can tell the two apart.
        let loose = max_deviation(
            &apex_heights(
                name,
                serde_json::json!({"rtol": 1e-7, "atol": 1e-8, "atol_fast": 1e-6}),
            ),
            &reference,
        );
        assert!(loose > 1e-7, "{name}, rtol 1e-7: {loose:e} m");
    }
}

#[test]
fn dop853_at_rtol_1e_9_holds_apex_heights_within_1e_7_m_of_rtol_1e_11() {
    for name in ["vertical", "lateral_050", "lateral_045"] {
        let reference = apex_heights(
            name,
            serde_json::json!({"rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}),
        );
        // Measured: 5.6e-11, 4.4e-9, 3.0e-9 m; with atol_fast = 1e-8 (the default
        // ratio) the lateral runs miss it (docs/integrator.md, Alternatives measured).
        let dop853 = max_deviation(
            &apex_heights(
                name,
                serde_json::json!({"method": "dop853", "rtol": 1e-9, "atol": 1e-10, "atol_fast": 1e-9}),
            ),
            &reference,
        );
        assert!(dop853 < 1e-7, "{name}, dop853 at rtol 1e-9: {dop853:e} m");
    }
}
