//! The 3-D environment (docs/environment3d.md): the planar environment as its special
//! case, invariance about the vertical, seeded pushes and targets, snapshots, and the
//! refusals between the two plants.

use hopper_env::env::{ActionMode, EnvOptions, EnvVersion, HopperEnv};
use hopper_env::plant3d::{HopperEnv3d, OBS3D_DIM};
use hopper_env::scenario::{Model, Scenario};
use hopper_env::{HopperError, IntegratorOptions};

fn opts() -> EnvOptions {
    EnvOptions::new(EnvVersion::V1, ActionMode::Metres)
}

fn tight(mut sc: Scenario) -> Scenario {
    let t =
        serde_json::json!({"method": "dop853", "rtol": 1e-11, "atol": 1e-13, "atol_fast": 1e-13});
    sc.overrides.integrator = Some(t.as_object().unwrap().clone());
    sc
}

/// Apex heights and the planar observation entries of `settings` on both envs.
fn both(sc: &Scenario, settings: impl Fn(usize) -> f64) -> (Vec<[f64; 16]>, Vec<[f64; 16]>) {
    let mut planar = HopperEnv::with_options(sc.clone(), opts(), None).unwrap();
    let mut spatial = HopperEnv3d::new(sc.clone(), opts(), None).unwrap();
    let (mut a, mut b) = (
        vec![planar.reset(Some(1)).to_array()],
        vec![spatial.reset(Some(1)).planar.to_array()],
    );
    for k in 0..sc.hops() as usize {
        let r = planar.step(settings(k)).unwrap();
        let r3 = spatial.step(settings(k)).unwrap();
        assert_eq!(r.terminated, r3.terminated, "hop {k}");
        a.push(r.obs.to_array());
        b.push(r3.obs.planar.to_array());
        assert_eq!(r3.obs.extra[0], 0.0, "no lateral speed in a planar run");
        if r.terminated || r.truncated {
            break;
        }
    }
    (a, b)
}

fn max_diff(a: &[[f64; 16]], b: &[[f64; 16]], entries: &[usize]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| entries.iter().map(move |&i| (x[i] - y[i]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_planar_scenario_on_the_3d_env_is_the_planar_env() {
    // Open loop (a constant setting, then a varying one), tight tolerances: the apex
    // height and speed within 1e-9 m (m/s), every planar observation entry within 1e-7.
    for name in ["vertical_short", "lateral_050"] {
        let sc = tight(Scenario::builtin(name).unwrap());
        let (a, b) = both(&sc, |k| 0.25 + 0.02 * ((k as f64) * 0.7).sin());
        assert!(a.len() > 10);
        let d = max_diff(&a, &b, &[0, 1]);
        assert!(d <= 1e-9, "{name}: apex height/speed differ by {d:e}");
        let d = max_diff(&a, &b, &(0..16).collect::<Vec<_>>());
        assert!(d <= 1e-7, "{name}: an observation entry differs by {d:e}");
    }
}

fn turned(sc: &Scenario, deg: f64) -> Scenario {
    let mut sc = sc.clone();
    sc.model = Model::Spatial;
    for seg in &mut sc.profile {
        seg.heading_deg = Some(deg);
    }
    sc
}

#[test]
fn the_same_run_along_any_heading_has_the_same_apexes() {
    let base = tight(Scenario::builtin("lateral_050").unwrap());
    let run = |sc: &Scenario| -> Vec<[f64; OBS3D_DIM]> {
        let mut env = HopperEnv3d::new(sc.clone(), opts(), None).unwrap();
        let mut out = vec![env.reset(Some(4)).to_array()];
        for k in 0..60 {
            let r = env.step(0.26 + 0.01 * (k % 3) as f64).unwrap();
            assert!(!r.terminated);
            out.push(r.obs.to_array());
        }
        out
    };
    let zero = run(&turned(&base, 0.0));
    for deg in [30.0, -100.0, 217.0] {
        let other = run(&turned(&base, deg));
        for (k, (x, y)) in zero.iter().zip(&other).enumerate() {
            // Everything read in the commanded frame is the same; only the commanded
            // velocity's world components (the last two) turn.
            for i in 0..OBS3D_DIM - 2 {
                assert!(
                    (x[i] - y[i]).abs() <= 1e-9,
                    "{deg} deg, hop {k}, entry {i}: {} vs {}",
                    x[i],
                    y[i]
                );
            }
        }
    }
}

#[test]
fn pushes_are_seeded_and_show_in_the_lateral_speed() {
    let sc = Scenario::builtin("push_recovery_3d").unwrap();
    let run = |seed| {
        let mut env = HopperEnv3d::new(sc.clone(), opts(), None).unwrap();
        env.reset(Some(seed));
        let mut pushes = Vec::new();
        for _ in 0..40 {
            let r = env.step(0.27).unwrap();
            pushes.push((r.push, r.obs.extra[0], r.obs.planar.y_max));
            if r.terminated {
                break;
            }
        }
        pushes
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a, b, "same seed, same pushes and apexes");
    assert_ne!(a, c);
    let pushed = a.iter().filter(|p| p.0 != 0.0).count();
    assert!(
        (2..=20).contains(&pushed),
        "{pushed} pushes in 40 hops at p = 0.2"
    );
    // Before any push the hopper stays in its plane; after the first push it is out.
    let first = a.iter().position(|p| p.0 != 0.0).unwrap();
    assert!(a[..first].iter().all(|p| p.1 == 0.0));
    assert!(a[first].1.abs() >= 0.9 * a[first].0.abs(), "{:?}", a[first]);
}

#[test]
fn random_3d_targets_draw_speeds_and_headings_from_the_seed() {
    let sc = Scenario::builtin("random_targets_3d").unwrap();
    let mut env = HopperEnv3d::new(sc.clone(), opts(), None).unwrap();
    env.reset(Some(7));
    let t: Vec<_> = env.targets().to_vec();
    assert!(t
        .iter()
        .all(|x| (0.0..=0.6).contains(&x.v_d) && x.heading.abs() <= std::f64::consts::PI));
    assert!(t.iter().any(|x| x.heading.abs() > 0.5) && t.iter().any(|x| x.v_d > 0.3));
    env.reset(Some(7));
    assert_eq!(env.targets(), &t[..]);
    env.reset(Some(8));
    assert_ne!(env.targets(), &t[..]);
    // The observation carries the commanded velocity of the coming hop.
    let o = env.observation();
    let (vx, vz) = (o.extra[5], o.extra[6]);
    assert!((vx.hypot(vz) - env.targets()[0].v_d).abs() < 1e-12);
}

#[test]
fn a_snapshot_continues_to_the_same_bits() {
    let sc = Scenario::builtin("turn_3d").unwrap();
    let mut env = HopperEnv3d::new(sc.clone(), opts(), None).unwrap();
    env.reset(Some(2));
    for _ in 0..45 {
        env.step(0.27).unwrap();
    }
    let mut copy = HopperEnv3d::from_json(&env.to_json()).unwrap();
    for _ in 0..20 {
        let (a, b) = (env.step(0.27).unwrap(), copy.step(0.27).unwrap());
        // Debug text: the same bits, NaN (a phase not flown) included.
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    // A snapshot of another scenario, or with a broken quaternion, changes nothing.
    let mut other =
        HopperEnv3d::new(Scenario::builtin("side_step_3d").unwrap(), opts(), None).unwrap();
    assert!(matches!(
        other.restore(&env.snapshot()),
        Err(HopperError::BadSnapshot(_))
    ));
    let mut bad = env.snapshot();
    bad.sim.s[6] = 2.0;
    let before = copy.to_json();
    let e = copy.restore(&bad).unwrap_err();
    assert!(e.to_string().contains("quaternion"), "{e}");
    assert_eq!(copy.to_json(), before);
}

#[test]
fn the_plants_refuse_each_others_scenarios_with_one_line() {
    let sc = Scenario::builtin("turn_3d").unwrap();
    let e = HopperEnv::new(sc, ActionMode::Metres).err().unwrap();
    assert!(e.to_string().contains("PneumaticHopper3D-v1"), "{e}");
    let text = r#"{"name": "x", "profile": [{"hops": 3, "y_d": 0.5, "heading_deg": 10}]}"#;
    let e = Scenario::from_json(text).unwrap_err();
    assert!(
        e.to_string().contains("profile[0].heading_deg") && e.to_string().contains("\"3d\""),
        "{e}"
    );
    let text = r#"{"name": "x", "model": "3d", "profile": [{"hops": 3, "y_d": 0.5}], "overrides": {"body": {"i_roll": -1}}}"#;
    let e = Scenario::from_json(text).unwrap_err();
    assert!(e.to_string().contains("body.i_roll"), "{e}");
    let text = r#"{"name": "x", "model": "3d", "profile": [{"hops": 3, "y_d": 0.5}], "pushes": {"probability": 2, "speed_sd": 0.1}}"#;
    let e = Scenario::from_json(text).unwrap_err();
    assert!(e.to_string().contains("pushes.probability"), "{e}");
    let text = r#"{"name": "x", "model": "4d", "profile": [{"hops": 3, "y_d": 0.5}]}"#;
    assert!(Scenario::from_json(text).is_err());
    // A planar scenario's JSON (and so its hash) is unchanged by the 3-D fields.
    let v = Scenario::builtin("vertical").unwrap();
    assert!(!v.to_json().contains("model") && !v.to_json().contains("heading"));
    let _ = IntegratorOptions::default();
}
