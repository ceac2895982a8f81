//! Snapshots cannot move the goalposts: a snapshot's targets must be the ones that the
//! environment's scenario and the snapshot's seed give, and its noise stream the one
//! that seed starts (docs/environment.md, Snapshots); legitimate snapshots, including
//! those of episodes begun by an unseeded reset, still restore bit for bit.

use hopper_env::env::{ActionMode, EnvOptions, EnvVersion, HopperEnv};
use hopper_env::plant3d::HopperEnv3d;
use hopper_env::scenario::Scenario;
use hopper_env::vec_env::VecHopperEnv;
use hopper_env::HopperError;
use serde_json::{json, Value};

fn env(name: &str) -> HopperEnv {
    HopperEnv::new(Scenario::builtin(name).unwrap(), ActionMode::Metres).unwrap()
}

fn env3d(name: &str) -> HopperEnv3d {
    let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Metres);
    HopperEnv3d::new(Scenario::builtin(name).unwrap(), opts, None).unwrap()
}

/// `e` reset with `seed` and stepped `hops` hops at 0.27 m.
fn mid_episode(name: &str, seed: u64, hops: usize) -> HopperEnv {
    let mut e = env(name);
    e.reset(Some(seed));
    for _ in 0..hops {
        e.step(0.27).unwrap();
    }
    e
}

/// `e`'s snapshot as JSON after `edit`, restored into a copy of `e`: the error, after
/// checking that the refused restore changed nothing.
fn refused(e: &HopperEnv, edit: impl Fn(&mut Value)) -> HopperError {
    let mut v: Value = serde_json::from_str(&HopperEnv::state_to_json(&e.snapshot())).unwrap();
    edit(&mut v);
    let state = HopperEnv::state_from_json(&v.to_string()).unwrap();
    let mut target = e.clone();
    let before = target.snapshot();
    let err = target.restore(&state).unwrap_err();
    assert_eq!(target.snapshot(), before);
    let line = err.to_string();
    assert!(!line.contains('\n'), "one line: {line}");
    err
}

#[test]
fn a_rewritten_coming_target_is_refused_naming_the_field() {
    let e = mid_episode("vertical", 3, 5);
    assert_eq!(e.hop_index(), 5);
    let err = refused(&e, |v| v["targets"][5][0] = json!(0.53));
    assert_eq!(
        err,
        HopperError::NotFromScenario {
            field: "targets".into(),
            scenario: "vertical".into(),
            seed: 3,
            hop: 5,
            part: "y_d".into(),
            given: 0.53,
            expected: 0.5,
        }
    );
    assert_eq!(
        err.to_string(),
        "state: targets differ from what scenario 'vertical' with seed 3 gives: \
         targets[5].y_d = 0.53, expected 0.5"
    );
    // A later hop and a speed: the whole sequence is the scenario's.
    let err = refused(&e, |v| v["targets"][90][0] = json!(0.51)).to_string();
    assert!(
        err.contains("targets[90].y_d = 0.51, expected 0.5"),
        "{err}"
    );
    let lateral = mid_episode("lateral_050", 0, 2);
    let err = refused(&lateral, |v| v["targets"][3][1] = json!(0.0)).to_string();
    assert!(
        err.starts_with("state: targets differ from what scenario 'lateral_050' with seed 0")
            && err.contains("targets[3].xdot_d = 0, expected"),
        "{err}"
    );
}

#[test]
fn random_targets_are_the_seeds_and_its_stream_cannot_be_swapped() {
    let e = mid_episode("random_targets", 7, 3);
    let y = e.targets()[3].0;
    let err = refused(&e, |v| v["targets"][3][0] = json!(y + 0.01)).to_string();
    assert!(err.contains("with seed 7 gives: targets[3].y_d"), "{err}");
    // The seed named and the stream disagree.
    let err = refused(&e, |v| v["origin"]["seed"] = json!(8));
    assert!(
        matches!(err, HopperError::NotFromSeed { seed: 8, .. }),
        "{err}"
    );
    let err = refused(&e, |v| v["rng"]["stream"] = json!(1)).to_string();
    assert!(
        err.starts_with("state: rng differs from what seed 7 gives"),
        "{err}"
    );
    // Another seed throughout (its stream and its name), with seed 7's targets.
    let other = mid_episode("random_targets", 8, 0);
    let theirs: Value = serde_json::from_str(&HopperEnv::state_to_json(&other.snapshot())).unwrap();
    let err = refused(&e, |v| {
        v["rng"]["seed"] = theirs["rng"]["seed"].clone();
        v["origin"]["seed"] = json!(8);
    })
    .to_string();
    assert!(err.contains("with seed 8 gives: targets[0].y_d"), "{err}");
    // A reset position past the stream's.
    let err = refused(&e, |v| v["origin"]["reset_at"] = json!(1u64 << 40)).to_string();
    assert!(
        err.contains("origin.reset_at = 1099511627776 is past rng.word_pos"),
        "{err}"
    );
    // One that leaves no room in the stream for the reset's own draws.
    let pos = e.snapshot().rng.get_word_pos();
    let err = refused(&e, |v| v["origin"]["reset_at"] = json!(pos as u64)).to_string();
    assert!(
        err.contains(&format!(
            "origin.reset_at = {pos}: the reset's draws end at word"
        )) && err.contains(&format!("past rng.word_pos = {pos}")),
        "{err}"
    );
}

#[test]
fn episodes_begun_without_a_seed_restore_bit_for_bit_anywhere() {
    // Drop jitter, random levels and sensor noise: the unseeded reset starts drawing
    // where the last episode left the stream.
    let sc = Scenario::from_json(
        r#"{"name": "short_random", "profile": [{"hops": 6, "y_d": 0.5}],
            "initial": {"y0": 0.55, "xdot0": 0.0, "y0_jitter": 0.05},
            "random_targets": {"y_min": 0.45, "y_max": 0.6, "hold_min": 1, "hold_max": 3},
            "noise": {"height": 0.001}}"#,
    )
    .unwrap();
    let make = || HopperEnv::new(sc.clone(), ActionMode::Metres).unwrap();
    let mut e = make();
    e.reset(Some(5));
    while !e.step(0.27).unwrap().truncated {}
    e.reset(None);
    assert!(e.snapshot().origin.reset_at > 0);
    e.step(0.27).unwrap();
    let snap = e.snapshot();
    // Into a fresh environment and into one running another seed's episode.
    let mut fresh = make();
    fresh.restore(&snap).unwrap();
    let mut busy = make();
    busy.reset(Some(99));
    busy.restore(&snap).unwrap();
    let copy = HopperEnv::from_json(&e.to_json()).unwrap();
    let mut copy = copy;
    for _ in 0..4 {
        let a = e.step(0.26).unwrap();
        for other in [&mut fresh, &mut busy, &mut copy] {
            assert_eq!(other.step(0.26).unwrap(), a);
        }
    }
    // And a new environment's own snapshot (not reset) restores too.
    make().restore(&make().snapshot()).unwrap();
}

#[test]
fn the_3d_env_refuses_rewritten_heights_speeds_and_headings() {
    let mut e = env3d("turn_3d");
    e.reset(Some(2));
    for _ in 0..3 {
        e.step(0.27).unwrap();
    }
    let text = HopperEnv3d::state_to_json(&e.snapshot());
    for (part, key, value) in [
        ("y_d", "y_d", 0.6),
        ("v_d", "v_d", 0.1),
        ("heading", "heading", 0.2),
    ] {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        v["targets"][3][key] = json!(value);
        let state = HopperEnv3d::state_from_json(&v.to_string()).unwrap();
        let mut target = e.clone();
        let err = target.restore(&state).unwrap_err().to_string();
        assert!(
            err.starts_with("state: targets differ from what scenario 'turn_3d' with seed 2 gives")
                && err.contains(&format!("targets[3].{part} = {value}, expected")),
            "{err}"
        );
        assert_eq!(target.snapshot(), e.snapshot());
    }
    // Its own snapshot, and a random-target scenario's, still restore.
    let mut twin = env3d("turn_3d");
    twin.restore(&e.snapshot()).unwrap();
    assert_eq!(twin.step(0.27).unwrap(), e.step(0.27).unwrap());
    let mut r = env3d("random_targets_3d");
    r.reset(Some(4));
    r.step(0.27).unwrap();
    env3d("random_targets_3d").restore(&r.snapshot()).unwrap();
}

#[test]
fn a_vector_sub_environment_refuses_a_rewritten_target() {
    let proto = env("vertical_short");
    let mut v = VecHopperEnv::new(&proto, 2, 1, false).unwrap();
    v.reset(&[Some(1), Some(2)], &[true, true]).unwrap();
    let e = mid_episode("vertical_short", 1, 2);
    let mut bad = e.snapshot();
    bad.targets[2].0 += 0.01;
    let err = v.restore(1, &bad).unwrap_err().to_string();
    assert!(err.contains("with seed 1 gives: targets[2].y_d"), "{err}");
    v.restore(1, &e.snapshot()).unwrap();
}
