//! Snapshots restore in every phase, are validated like scenarios, and belong to one
//! scenario (see docs/environment.md, Snapshots).

use hopper_env::env::{ActionMode, HopperEnv};
use hopper_env::scenario::Scenario;
use serde_json::{json, Value};

fn env(name: &str) -> HopperEnv {
    HopperEnv::new(Scenario::builtin(name).unwrap(), ActionMode::Metres).unwrap()
}

/// A `vertical` episode that ended in stance (bottom-out).
fn ended_in_stance() -> HopperEnv {
    let mut e = env("vertical");
    e.reset(Some(0));
    let r = e.step(0.15).unwrap();
    assert_eq!(r.info.failure.as_deref(), Some("bottom_out"));
    e
}

#[test]
fn a_snapshot_of_an_episode_ended_in_stance_restores_and_pickles() {
    let e = ended_in_stance();
    let snap = e.snapshot();
    let text = HopperEnv::state_to_json(&snap);
    let mut fresh = env("vertical");
    fresh
        .restore(&HopperEnv::state_from_json(&text).unwrap())
        .unwrap();
    assert_eq!(fresh.snapshot(), snap);
    let copy = HopperEnv::from_json(&e.to_json()).unwrap();
    assert_eq!(copy.snapshot(), snap);
    assert_eq!(copy.status(), e.status());
}

#[test]
fn every_snapshot_along_episodes_restores_and_replays_bit_for_bit() {
    for name in ["vertical_noisy", "lateral_050", "random_targets"] {
        let mut e = env(name);
        let mut snaps = vec![HopperEnv::state_to_json(&e.snapshot())];
        e.reset(Some(3));
        for k in 0..30 {
            let text = HopperEnv::state_to_json(&e.snapshot());
            let setting = 0.2 + 0.003 * (k % 25) as f64;
            let mut twin = env(name);
            twin.restore(&HopperEnv::state_from_json(&text).unwrap())
                .unwrap();
            let a = e.step(setting).unwrap();
            let b = twin.step(setting).unwrap();
            assert_eq!(a.obs, b.obs, "{name} hop {k}");
            assert_eq!(a.reward.to_bits(), b.reward.to_bits());
            snaps.push(HopperEnv::state_to_json(&e.snapshot()));
            if a.terminated || a.truncated {
                break;
            }
        }
        for text in snaps {
            env(name)
                .restore(&HopperEnv::state_from_json(&text).unwrap())
                .unwrap();
        }
    }
}

/// The error of restoring `e`'s snapshot after `edit` on an environment of `e`'s
/// scenario; checks that the failed restore changed nothing.
fn restore_error(e: &HopperEnv, edit: impl Fn(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(&HopperEnv::state_to_json(&e.snapshot())).unwrap();
    edit(&mut v);
    let mut target = e.clone();
    let before = target.snapshot();
    let err = HopperEnv::state_from_json(&v.to_string())
        .and_then(|s| target.restore(&s))
        .unwrap_err()
        .to_string();
    assert_eq!(target.snapshot(), before);
    err
}

#[test]
fn tampered_snapshots_are_rejected_with_the_field_named() {
    let mut e = env("vertical");
    e.reset(Some(0));
    e.step(0.27).unwrap();
    let e = e;
    let err = restore_error(&e, |v| {
        let i = &mut v["sim"]["integrator"];
        i["atol"] = json!(0.0);
        i["atol_fast"] = json!(0.0);
        i["h_min"] = json!(0.0);
    });
    assert!(err.contains("sim.integrator.atol"), "{err}");
    let err = restore_error(&e, |v| v["sim"]["integrator"]["rtol"] = json!(-1.0));
    assert!(err.contains("sim.integrator.rtol = -1"), "{err}");
    let err = restore_error(&e, |v| v["sim"]["integrator"]["h"] = json!(0.0));
    assert!(
        err.contains("sim.integrator.h") && err.contains("allowed"),
        "{err}"
    );
    let err = restore_error(&e, |v| v["sim"]["t"] = json!(1e300));
    assert!(
        err.contains("sim.t = 1000000000000") && err.contains("allowed [0, 1000000000]"),
        "{err}"
    );
    let err = restore_error(&e, |v| v["sim"]["inputs"]["l_set"] = json!(7.0));
    assert!(err.contains("sim.inputs.l_set"), "{err}");
    let err = restore_error(&e, |v| v["targets"][0][0] = json!(50.0));
    assert!(err.contains("targets[0].y_d"), "{err}");
    let err = restore_error(&e, |v| v["hop"] = json!(500));
    assert!(err.contains("hop = 500"), "{err}");
    let err = restore_error(&e, |v| v["status"] = json!({"Terminated": "boredom"}));
    assert!(err.contains("unknown failure reason 'boredom'"), "{err}");
    let err = restore_error(&e, |v| v["sim"]["phase"] = json!("Stance"));
    assert!(err.contains("sim.phase = Stance"), "{err}");
    for path in [
        &[][..],
        &["sim"][..],
        &["sim", "integrator"],
        &["sim", "inputs"],
        &["rng"],
        &["obs"],
    ] {
        let err = restore_error(&e, |v| {
            let mut node = v;
            for k in path {
                node = &mut node[*k];
            }
            node["extra"] = json!(1);
        });
        assert!(err.contains("unknown field `extra`"), "{path:?}: {err}");
    }
    // A positional array for a struct.
    let err = restore_error(&e, |v| {
        let obs: Vec<Value> = v["obs"].as_object().unwrap().values().cloned().collect();
        v["obs"] = Value::Array(obs);
    });
    assert!(err.contains("obs: a positional array"), "{err}");
    let err = restore_error(&e, |v| {
        let order = [
            "scenario_hash",
            "sim",
            "rng",
            "origin",
            "targets",
            "hop",
            "status",
            "obs_true",
            "obs",
        ];
        *v = Value::Array(order.iter().map(|k| v[*k].clone()).collect());
    });
    assert!(err.contains("(top level): a positional array"), "{err}");
}

#[test]
fn a_snapshot_of_another_scenario_is_rejected_naming_both_hashes() {
    let mut a = env("lateral_045");
    let mut b = env("lateral_050");
    assert_eq!(a.max_hops(), b.max_hops());
    a.reset(Some(0));
    b.reset(Some(0));
    let err = a.restore(&b.snapshot()).unwrap_err().to_string();
    let (ha, hb) = (a.scenario().hash(), b.scenario().hash());
    assert!(err.contains(&ha) && err.contains(&hb), "{err}");
    // Same scenario but other integrator options (through overrides): another hash.
    let tight = Scenario::from_json(
        r#"{"name": "lateral_050", "profile": [{"hops": 10, "y_d": 0.5}],
            "overrides": {"integrator": {"rtol": 1e-9}}}"#,
    )
    .unwrap();
    let loose =
        Scenario::from_json(r#"{"name": "lateral_050", "profile": [{"hops": 10, "y_d": 0.5}]}"#)
            .unwrap();
    let mut t = HopperEnv::new(tight, ActionMode::Metres).unwrap();
    let mut l = HopperEnv::new(loose, ActionMode::Metres).unwrap();
    t.reset(Some(0));
    l.reset(Some(0));
    assert!(l.restore(&t.snapshot()).is_err());
    assert_eq!(l.config().integrator.rtol, 1e-6);
}

#[test]
fn scenarios_reject_positional_arrays_and_array_overrides() {
    let e = Scenario::from_json(
        r#"{"name": "x", "profile": [{"hops": 1, "y_d": 0.5}], "overrides": []}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("overrides: a positional array"), "{e}");
    let e = Scenario::from_json(r#"{"name": "x", "profile": [[1, 0.5]]}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("profile[0]: a positional array"), "{e}");
    let e = Scenario::from_json(r#"["x", "", {}, [{"hops": 1, "y_d": 0.5}]]"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("(top level): a positional array"), "{e}");
    let e = Scenario::from_json(
        r#"{"name": "x", "profile": [{"hops": 1, "y_d": 0.5}], "initial": [0.8, 0, 0]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("initial: a positional array"), "{e}");
}
