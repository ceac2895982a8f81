//! `integrator.method`: DOP853 beside the default DOPRI5 (docs/integrator.md, Method).

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use serde_json::{json, Value};

fn scenario(name: &str, integrator: Value) -> Scenario {
    let mut sc = Scenario::builtin(name).unwrap();
    sc.overrides = serde_json::from_value(json!({ "integrator": integrator })).unwrap();
    sc.validate().unwrap();
    sc
}

fn env(sc: Scenario) -> HopperEnv {
    let mut e = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    e.reset(Some(0));
    e
}

fn apexes(sc: Scenario, hops: usize) -> Vec<f64> {
    let mut e = env(sc);
    (0..hops)
        .map(|_| {
            let r = e.step(0.27).unwrap();
            assert!(!r.terminated, "{:?}", r.info.failure_detail);
            r.info.apex_height
        })
        .collect()
}

#[test]
fn dop853_and_dopri5_agree_at_tight_tolerances() {
    let tight = |m: &str| json!({"method": m, "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12});
    let a = apexes(scenario("lateral_050", tight("dopri5")), 20);
    let b = apexes(scenario("lateral_050", tight("dop853")), 20);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // Measured: about 1.3e-11 m.
    assert!(worst < 1e-9, "{worst:e} m");
}

#[test]
fn events_land_on_the_analytic_times_with_every_method() {
    // Setting at L_max: free fall to touch-down, then the ballistic ascent to the apex;
    // at tight tolerances what is left is the event location (event_tol = 1e-12 s).
    for method in ["dopri5", "dop853", "rodas5p"] {
        let tight = json!({"method": method, "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12});
        let mut e = env(scenario("vertical", tight));
        let p = e.config().plant.clone();
        let y0 = e.observation().y_max;
        let r = e.step(p.l_max).unwrap();
        let t_fall = (2.0 * (y0 - p.d_hip - p.l_max) / p.g).sqrt();
        assert!(
            (r.info.t_descent - t_fall).abs() < 1e-12,
            "{method}: {:e}",
            r.info.t_descent - t_fall
        );
        let t_up = r.info.ydot_lo_plus / p.g;
        assert!(
            (r.info.t_ascent - t_up).abs() < 1e-12,
            "{method}: {:e}",
            r.info.t_ascent - t_up
        );
    }
}

#[test]
fn explicit_dop853_is_the_default_bit_for_bit() {
    let mut a = env(Scenario::builtin("lateral_050").unwrap());
    let mut b = env(scenario("lateral_050", json!({"method": "dop853"})));
    for _ in 0..30 {
        let (ra, rb) = (a.step(0.27).unwrap(), b.step(0.27).unwrap());
        assert_eq!(ra.obs, rb.obs);
        assert_eq!(ra.info.integrator_steps, rb.info.integrator_steps);
    }
    assert_eq!(a.simulator().st, b.simulator().st);
}

#[test]
fn an_unknown_method_is_an_error_naming_the_field_and_the_methods() {
    let text = r#"{"name": "x", "profile": [{"hops": 1, "y_d": 0.5}],
                   "overrides": {"integrator": {"method": "rk4"}}}"#;
    let err = Scenario::from_json(text).unwrap_err().to_string();
    assert!(
        err.contains("integrator.method")
            && err.contains("'rk4'")
            && err.contains("dopri5, dop853, rodas5p"),
        "{err}"
    );
}

#[test]
fn snapshots_round_trip_and_a_method_mismatch_is_refused() {
    for (method, other) in [("dop853", "dopri5"), ("rodas5p", "dop853")] {
        let sc = scenario("lateral_050", json!({"method": method}));
        let mut e = env(sc.clone());
        for _ in 0..5 {
            e.step(0.27).unwrap();
        }
        let text = HopperEnv::state_to_json(&e.snapshot());
        let mut v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["sim"]["integrator"]["method"], json!(method));
        let mut twin = HopperEnv::new(sc, ActionMode::Metres).unwrap();
        twin.restore(&HopperEnv::state_from_json(&text).unwrap())
            .unwrap();
        for _ in 0..5 {
            let (a, b) = (e.step(0.27).unwrap(), twin.step(0.27).unwrap());
            assert_eq!(a.obs, b.obs, "{method}");
            assert_eq!(a.info.integrator_steps, b.info.integrator_steps);
        }
        // The method is the scenario's: a snapshot edited to another one is refused.
        v["sim"]["integrator"]["method"] = json!(other);
        let before = twin.snapshot();
        let err = HopperEnv::state_from_json(&v.to_string())
            .and_then(|s| twin.restore(&s))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("sim.integrator.method = {other}")) && err.contains(method),
            "{err}"
        );
        assert_eq!(twin.snapshot(), before);
    }
}

#[test]
fn a_snapshot_without_a_method_is_a_dopri5_one() {
    // Snapshots from before `integrator.method` were all DOPRI5 ones.
    let sc = scenario("lateral_050", json!({"method": "dopri5"}));
    let mut e = env(sc.clone());
    e.step(0.27).unwrap();
    let mut v: Value = serde_json::from_str(&HopperEnv::state_to_json(&e.snapshot())).unwrap();
    assert_eq!(v["sim"]["integrator"]["method"], json!("dopri5"));
    v["sim"]["integrator"]
        .as_object_mut()
        .unwrap()
        .remove("method");
    let old = HopperEnv::state_from_json(&v.to_string()).unwrap();
    assert_eq!(old, e.snapshot());
    let mut twin = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    twin.restore(&old).unwrap();
    assert_eq!(e.step(0.27).unwrap().obs, twin.step(0.27).unwrap().obs);
}
