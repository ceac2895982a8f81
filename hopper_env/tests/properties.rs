//! Property tests: random scenarios (parameters inside their documented ranges, see
//! docs/model.md, Parameters) x random action sequences. Whatever the input, a step
//! returns (no panic, no hang), observations and rewards are finite, and every
//! snapshot restores on a fresh environment and replays bit for bit.

use hopper_env::env::{ActionMode, HopperEnv};
use hopper_env::scenario::Scenario;
use hopper_env::HopperError;
use proptest::prelude::*;
use serde_json::json;

/// A value log-uniform in [lo, hi] from a unit draw.
fn log_in(u: f64, lo: f64, hi: f64) -> f64 {
    (lo.ln() + u * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
}

#[derive(Debug, Clone)]
struct Case {
    units: Vec<f64>,
    y_d: Vec<f64>,
    xdot_d: Vec<f64>,
    actions: Vec<f64>,
    noisy: bool,
    normalized: bool,
    seed: u64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        proptest::collection::vec(0.0..=1.0f64, 13),
        proptest::collection::vec(0.34..=5.0f64, 1..3),
        proptest::collection::vec(-5.0..=5.0f64, 1..3),
        proptest::collection::vec(-2.0..=2.0f64, 1..8),
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(
            |(units, y_d, xdot_d, actions, noisy, normalized, seed)| Case {
                units,
                y_d,
                xdot_d,
                actions,
                noisy,
                normalized,
                seed,
            },
        )
}

fn scenario(c: &Case) -> serde_json::Value {
    let u = &c.units;
    let profile: Vec<_> = c
        .y_d
        .iter()
        .zip(c.xdot_d.iter().cycle())
        .map(|(y, v)| json!({"hops": 4, "y_d": y, "xdot_d": v}))
        .collect();
    let noise = if c.noisy {
        json!({"height": 0.01, "speed": 0.05, "angle": 0.01, "rate": 0.1, "length": 0.001, "time": 0.001, "action": 0.002})
    } else {
        json!({})
    };
    json!({
        "name": "property",
        "initial": {"y0": 0.34 + 2.0 * u[12], "xdot0": 2.0 * u[11] - 1.0},
        "profile": profile,
        "noise": noise,
        "overrides": {
            "plant": {
                "m_s": log_in(u[0], 1e-3, 1e4),
                "m_u": log_in(u[1], 1e-4, 1e3),
                "i_s": log_in(u[2], 1e-5, 1e3),
                "a_p": log_in(u[3], 1e-7, 1.0),
                "p_0": log_in(u[4], 1.0, 1e8),
                "n_poly": 1.0 + u[5],
                "mu_k": log_in(u[6], 1e-3, 1e4),
                "k_p_len": log_in(u[7], 1.0, 1e6),
                "k_d_len": log_in(u[8], 1e-3, 1e5),
                "mu_ground": log_in(u[9], 1e-3, 100.0),
            },
            "control": {"k_p_leg": log_in(u[10], 1e-3, 1e5)},
        },
    })
}

fn check_case(c: &Case) -> Result<(), TestCaseError> {
    let sc = match Scenario::from_json(&scenario(c).to_string()) {
        Ok(sc) => sc,
        // A combination outside the cross-field ranges is a documented refusal.
        Err(HopperError::OutOfRange { .. } | HopperError::Invalid { .. }) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("undocumented error {e:?}"))),
    };
    let mode = if c.normalized {
        ActionMode::Normalized
    } else {
        ActionMode::Metres
    };
    let fresh = HopperEnv::new(sc, mode).unwrap();
    let mut env = fresh.clone();
    let obs = env.reset(Some(c.seed));
    prop_assert!(obs.to_array().iter().all(|v| v.is_finite()));
    for &a in &c.actions {
        let text = HopperEnv::state_to_json(&env.snapshot());
        let mut twin = fresh.clone();
        twin.restore(&HopperEnv::state_from_json(&text).unwrap())
            .map_err(|e| TestCaseError::fail(format!("snapshot does not restore: {e}")))?;
        let r = env.step(a).unwrap();
        let r2 = twin.step(a).unwrap();
        prop_assert_eq!(r.obs, r2.obs);
        prop_assert_eq!(r.reward.to_bits(), r2.reward.to_bits());
        prop_assert!(r.reward.is_finite());
        prop_assert!(
            r.obs.to_array().iter().all(|v| v.is_finite()),
            "{:?}",
            r.obs
        );
        if r.terminated || r.truncated {
            let text = HopperEnv::state_to_json(&env.snapshot());
            fresh
                .clone()
                .restore(&HopperEnv::state_from_json(&text).unwrap())
                .map_err(|e| {
                    TestCaseError::fail(format!("ended snapshot does not restore: {e}"))
                })?;
            let over = matches!(env.step(a), Err(HopperError::EpisodeOver { .. }));
            prop_assert!(over, "a step after the end is not EpisodeOver");
            break;
        }
    }
    Ok(())
}

proptest! {
    // A fixed case budget and a fixed seed keep CI runs alike.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        rng_seed: proptest::test_runner::RngSeed::Fixed(8),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_scenarios_and_actions_keep_every_guarantee(c in case()) {
        check_case(&c)?;
    }
}
