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

/// Largest apex difference of two runs.
fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rodas5p_agrees_with_dopri5_at_tight_tolerances() {
    let tight = |m: &str| json!({"integrator": {"method": m, "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12}});
    let (reference, _) = apexes(scenario("lateral_050", tight("dopri5")), 20);
    let (a, steps) = apexes(scenario("lateral_050", tight("rodas5p")), 20);
    let w = worst(&a, &reference);
    // Measured: 5.6e-12 m (and 1.3e-10 m at rtol 1e-10, 1.5e-9 m at 1e-9): the bound is
    // ten times the reference's own error scale (DOP853 and DOPRI5 part by 1.3e-11 m at
    // these tolerances, hopper_env/tests/methods.rs), and a rtol-1e-10 run misses it.
    assert!(w < 1e-10, "{w:e} m");
    // Its steps are limited by accuracy here: many more than at the default tolerance.
    assert!(steps > 200.0, "{steps} steps per hop");
}

#[test]
fn the_stiff_plant_that_stops_dop853_flies_with_rodas5p() {
    // Inside the documented ranges; DOP853 ends its first hop on the 10,000-step budget
    // there (hopper_env/tests/limits.rs).
    let stiff = |m: &str| {
        json!({"plant": {"m_u": 1e-4, "k_p_len": 1e6, "k_d_len": 1e5},
               "integrator": {"method": m}})
    };
    let mut e = env(scenario("vertical", stiff("dop853")));
    let r = e.step(0.27).unwrap();
    assert_eq!(
        r.info.failure.as_deref(),
        Some("integrator"),
        "{:?}",
        r.info
    );
    let (a, steps) = apexes(scenario("vertical", stiff("rodas5p")), 10);
    // Measured (perf_core, 20 hops): 60.2 steps and 970 evaluations per hop; the
    // explicit methods need more than 10,000.
    assert!(steps < 150.0, "{steps} steps per hop");
    assert!(a.iter().all(|y| y.is_finite() && *y > 0.3), "{a:?}");
}
