//! The per-hop environment: errors, seeding, snapshots, scenarios.

use hopper_env::env::{ActionMode, Status};
use hopper_env::observation::{OBS_DIM, OBS_NAMES};
use hopper_env::{HopperEnv, HopperError, Scenario};

fn vertical_json(patch: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../../configs/vertical.json")).unwrap();
    patch(&mut v);
    v.to_string()
}

fn message(text: &str) -> String {
    Scenario::from_json(text).unwrap_err().to_string()
}

#[test]
fn bad_configs_name_the_field_and_the_range() {
    let m = message(&vertical_json(|v| {
        v["overrides"] = serde_json::json!({"plant": {"m_s": -1.0}})
    }));
    assert!(
        m.contains("plant.m_s") && m.contains("-1") && m.contains("allowed ["),
        "{m}"
    );
    let m = message(&vertical_json(|v| {
        v["overrides"] = serde_json::json!({"plant": {"mass": 3.0}})
    }));
    assert!(
        m.contains("overrides.plant.mass") && m.contains("unknown"),
        "{m}"
    );
    let m = message(&vertical_json(|v| v["colour"] = serde_json::json!("red")));
    assert!(m.contains("unknown field") && m.contains("colour"), "{m}");
    let m = message(&vertical_json(|v| v["profile"] = serde_json::json!([])));
    assert!(m.contains("profile") && m.contains("at least one"), "{m}");
    let m = message(&vertical_json(|v| {
        v["profile"][0]["y_d"] = serde_json::json!(0.1)
    }));
    assert!(m.contains("profile[0].y_d"), "{m}");
    let m = message(&vertical_json(|v| {
        v["overrides"] = serde_json::json!({"integrator": {"rtol": 0.5}})
    }));
    assert!(m.contains("integrator.rtol"), "{m}");
    let m = message(&vertical_json(|v| {
        v["overrides"] = serde_json::json!({"control": {"placement": "magic"}})
    }));
    assert!(
        m.contains("overrides.control") && m.contains("magic"),
        "{m}"
    );
    let m = message("{not json");
    assert!(m.contains("invalid scenario JSON"), "{m}");
    let e = Scenario::builtin("nope").unwrap_err();
    assert!(matches!(e, HopperError::UnknownScenario { .. }));
    assert!(e.to_string().contains("vertical"));
}

#[test]
fn bad_actions_are_rejected_and_the_env_stays_usable() {
    let mut env = HopperEnv::new(
        Scenario::builtin("vertical_short").unwrap(),
        ActionMode::Metres,
    )
    .unwrap();
    assert!(matches!(env.step(0.27), Err(HopperError::NotReset)));
    env.reset(Some(3));
    let before = env.snapshot();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = env.step(bad).unwrap_err();
        assert!(e.to_string().contains("action"), "{e}");
    }
    assert_eq!(
        env.snapshot(),
        before,
        "a rejected action changed the state"
    );
    let r = env.step(0.5).unwrap();
    assert!(r.info.action_clipped);
    assert_eq!(r.info.action_applied, 0.285);
    let r = env.step(0.27).unwrap();
    assert!(!r.info.action_clipped);
}

#[test]
fn normalized_actions_map_onto_the_bounds() {
    let env = HopperEnv::new(
        Scenario::builtin("vertical_short").unwrap(),
        ActionMode::Normalized,
    )
    .unwrap();
    assert_eq!(env.action_to_setting(-1.0).unwrap(), (0.15, false));
    assert_eq!(env.action_to_setting(1.0).unwrap(), (0.285, false));
    assert_eq!(env.action_to_setting(2.0).unwrap(), (0.285, true));
    assert!((env.action_to_setting(0.0).unwrap().0 - 0.2175).abs() < 1e-15);
}

fn episode(env: &mut HopperEnv, seed: u64) -> Vec<(Vec<f64>, f64, bool, bool)> {
    env.reset(Some(seed));
    let mut out = Vec::new();
    loop {
        let r = env.step(0.265).unwrap();
        out.push((
            r.obs.to_array().to_vec(),
            r.reward,
            r.terminated,
            r.truncated,
        ));
        if r.terminated || r.truncated {
            return out;
        }
    }
}

#[test]
fn same_seed_same_bits_with_noise_and_random_targets() {
    for name in ["vertical_noisy", "random_targets"] {
        let sc = Scenario::builtin(name).unwrap();
        let mut a = HopperEnv::new(sc.clone(), ActionMode::Metres).unwrap();
        let mut b = HopperEnv::new(sc, ActionMode::Metres).unwrap();
        let ea = episode(&mut a, 11);
        let eb = episode(&mut b, 11);
        assert_eq!(ea.len(), eb.len());
        for (x, y) in ea.iter().zip(&eb) {
            assert_eq!(
                x.0.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                y.0.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(x.1.to_bits(), y.1.to_bits());
        }
        let ec = episode(&mut b, 12);
        assert_ne!(ea, ec, "{name}: a different seed gave the same episode");
    }
}

#[test]
fn snapshot_restore_and_json_continue_bit_for_bit() {
    let sc = Scenario::builtin("vertical_noisy").unwrap();
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(5));
    for _ in 0..7 {
        env.step(0.26).unwrap();
    }
    let snap = env.snapshot();
    let text = env.to_json();
    let run = |env: &mut HopperEnv| -> Vec<u64> {
        (0..10)
            .flat_map(|_| {
                let r = env.step(0.27).unwrap();
                let mut v: Vec<u64> = r.obs.to_array().iter().map(|x| x.to_bits()).collect();
                v.push(r.reward.to_bits());
                v
            })
            .collect()
    };
    let first = run(&mut env);
    env.restore(&snap).unwrap();
    assert_eq!(run(&mut env), first);
    let mut copy = HopperEnv::from_json(&text).unwrap();
    assert_eq!(run(&mut copy), first);
    let state = HopperEnv::state_from_json(&HopperEnv::state_to_json(&snap)).unwrap();
    assert_eq!(state, snap);
    // A snapshot of another scenario is refused, and the env is unharmed.
    let mut other = HopperEnv::new(
        Scenario::builtin("vertical_short").unwrap(),
        ActionMode::Metres,
    )
    .unwrap();
    other.reset(Some(1));
    let keep = other.snapshot();
    assert!(other.restore(&snap).is_err());
    assert_eq!(other.snapshot(), keep);
    // A running snapshot whose hop counter is past the targets would index out of range.
    let mut past = keep.clone();
    past.hop = past.targets.len() as u32;
    let e = other.restore(&past).unwrap_err().to_string();
    assert!(
        e.contains("hop = 20") && e.contains("allowed [0, 19]"),
        "{e}"
    );
    assert_eq!(other.snapshot(), keep);
}

#[test]
fn episodes_truncate_at_the_scenario_length_and_report_targets() {
    let mut env = HopperEnv::new(
        Scenario::builtin("vertical_short").unwrap(),
        ActionMode::Metres,
    )
    .unwrap();
    let obs = env.reset(Some(0));
    assert_eq!(obs.y_d_next, 0.50);
    assert_eq!(obs.theta_lo, std::f64::consts::FRAC_PI_2);
    let mut n = 0;
    loop {
        let r = env.step(0.27).unwrap();
        n += 1;
        assert!((r.reward + (r.info.apex_height - r.info.target_height).abs()).abs() < 1e-15);
        if r.truncated {
            break;
        }
        assert_eq!(r.obs.y_d_next, env.targets()[n].0);
    }
    assert_eq!(n, 20);
    assert_eq!(env.status(), &Status::Truncated);
    assert!(matches!(
        env.step(0.27),
        Err(HopperError::EpisodeOver { .. })
    ));
    assert_eq!(OBS_NAMES.len(), OBS_DIM);
}

#[test]
fn builtin_scenarios_load_and_match_the_paper_profiles() {
    for name in Scenario::builtin_names() {
        let sc = Scenario::builtin(name).unwrap();
        let path = format!("{}/../configs/{name}.json", env!("CARGO_MANIFEST_DIR"));
        assert_eq!(
            Scenario::from_file(std::path::Path::new(&path)).unwrap(),
            sc
        );
    }
    let v = Scenario::builtin("vertical").unwrap();
    assert_eq!(v.hops(), 100);
    assert_eq!(v.initial.y0, 0.75);
    let l = Scenario::builtin("lateral_050").unwrap();
    let t = l.targets();
    assert_eq!(t.len(), 150);
    assert_eq!(t[0], (0.5, 0.0));
    assert!((t[119].1 - 1.0).abs() < 1e-15 && t[149] == (0.5, 1.0));
}
