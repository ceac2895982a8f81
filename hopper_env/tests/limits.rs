//! The bounds on input-sized work: total hops, the per-hop work budget (see
//! docs/integrator.md, Limits).

use std::time::Instant;

use hopper_env::env::{ActionMode, EnvOptions, EnvVersion, HopperEnv};
use hopper_env::integrator::MAX_HOP_STEPS_DEFAULT;
use hopper_env::plant3d::HopperEnv3d;
use hopper_env::scenario::{Model, Scenario, MAX_TOTAL_HOPS};
use hopper_env::HopperError;

fn stiff_scenario(max_hop_steps: Option<u32>) -> Scenario {
    let budget = max_hop_steps.map_or(String::new(), |n| format!(r#", "max_hop_steps": {n}"#));
    Scenario::from_json(&format!(
        r#"{{"name": "stiff", "profile": [{{"hops": 5, "y_d": 0.5}}],
            "overrides": {{"plant": {{"m_u": 1e-4, "k_p_len": 1e6, "k_d_len": 1e5}},
                           "integrator": {{"max_phase_steps": 10000000{budget}}}}}}}"#
    ))
    .unwrap()
}

#[test]
fn a_stiff_valid_plant_fails_its_hop_on_the_budget_quickly() {
    let mut env = HopperEnv::new(stiff_scenario(None), ActionMode::Metres).unwrap();
    env.reset(Some(0));
    let t0 = Instant::now();
    let r = env.step(0.27).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    assert!(r.terminated);
    assert_eq!(r.info.failure.as_deref(), Some("integrator"));
    let detail = r.info.failure_detail.unwrap();
    assert!(detail.contains("max_hop_steps = 10000"), "{detail}");
    assert!(
        r.info.integrator_steps <= MAX_HOP_STEPS_DEFAULT as f64,
        "{detail}"
    );
    // About 0.1 s is the design bound on this machine; 1 s leaves room for a loaded CI.
    assert!(dt < 1.0, "hop took {dt} s");
}

#[test]
fn the_budget_is_validated_with_its_range() {
    let e = Scenario::from_json(
        r#"{"name": "x", "profile": [{"hops": 1, "y_d": 0.5}],
            "overrides": {"integrator": {"max_hop_steps": 20001}}}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("integrator.max_hop_steps") && e.contains("[10, 20000]"),
        "{e}"
    );
    // The largest allowed budget still bounds the stiff hop.
    let mut env = HopperEnv::new(stiff_scenario(Some(20_000)), ActionMode::Metres).unwrap();
    env.reset(Some(0));
    let t0 = Instant::now();
    let r = env.step(0.27).unwrap();
    assert_eq!(r.info.failure.as_deref(), Some("integrator"));
    assert!(t0.elapsed().as_secs_f64() < 2.0);
}

#[test]
fn shipped_scenarios_stay_far_below_the_hop_budget() {
    let mut worst = 0.0f64;
    for name in Scenario::builtin_names() {
        let sc = Scenario::builtin(name).unwrap();
        for setting in [
            sc.action_low,
            0.5 * (sc.action_low + sc.action_high),
            sc.action_high,
        ] {
            // (steps, episode over) of one hop at `setting`, on the scenario's plant.
            let mut hop: Box<dyn FnMut() -> (f64, bool)> = if sc.model == Model::Spatial {
                let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Metres);
                let mut env = HopperEnv3d::new(sc.clone(), opts, None).unwrap();
                env.reset(Some(0));
                Box::new(move || {
                    let r = env.step(setting).unwrap();
                    (r.info.integrator_steps, r.terminated || r.truncated)
                })
            } else {
                let mut env = HopperEnv::new(sc.clone(), ActionMode::Metres).unwrap();
                env.reset(Some(0));
                Box::new(move || {
                    let r = env.step(setting).unwrap();
                    (r.info.integrator_steps, r.terminated || r.truncated)
                })
            };
            for _ in 0..sc.hops() {
                let (steps, over) = hop();
                worst = worst.max(steps);
                if over {
                    break;
                }
            }
        }
    }
    eprintln!("worst hop: {worst} steps");
    assert!(
        worst * 10.0 < MAX_HOP_STEPS_DEFAULT as f64,
        "worst hop {worst} steps"
    );
}

#[test]
fn total_hops_are_capped_with_a_named_error() {
    let segs: Vec<String> = (0..100)
        .map(|_| r#"{"hops": 1000000, "y_d": 0.5}"#.to_string())
        .collect();
    let e = Scenario::from_json(&format!(
        r#"{{"name": "huge", "profile": [{}]}}"#,
        segs.join(",")
    ))
    .unwrap_err();
    assert!(
        matches!(
            e,
            HopperError::TooManyHops {
                total: 100_000_000,
                max: MAX_TOTAL_HOPS
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("1000000"), "{e}");
    // The sum does not wrap: 5000 segments of 1e6 hops exceed u32.
    let segs: Vec<String> = (0..5000)
        .map(|_| r#"{"hops": 1000000, "y_d": 0.5}"#.to_string())
        .collect();
    let e = Scenario::from_json(&format!(
        r#"{{"name": "h", "profile": [{}]}}"#,
        segs.join(",")
    ))
    .unwrap_err();
    assert!(
        matches!(
            e,
            HopperError::TooManyHops {
                total: 5_000_000_000,
                ..
            }
        ),
        "{e:?}"
    );
    // The cap itself is allowed.
    let ok = Scenario::from_json(
        r#"{"name": "max", "profile": [{"hops": 600000, "y_d": 0.5}, {"hops": 400000, "y_d": 0.6}]}"#,
    );
    assert_eq!(ok.unwrap().hops(), MAX_TOTAL_HOPS);
}
