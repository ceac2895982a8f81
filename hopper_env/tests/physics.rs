//! Physics checked against physics: energy, momentum, analytic special cases, symmetry
//! and convergence.

use hopper_env::dynamics::{
    flight_energy, momentum, stop_impact, system_com, touchdown_map, Kinematics, State, PHI, PHID,
    X, XD, XF, XFD, Y, YD, YF, YFD,
};
use hopper_env::env::ActionMode;
use hopper_env::sim::{PathRecorder, Phase};
use hopper_env::{HopperEnv, PlantParams, Scenario};
use std::f64::consts::FRAC_PI_2;

fn scenario_with(name: &str, overrides: serde_json::Value) -> Scenario {
    let mut sc = Scenario::builtin(name).unwrap();
    let o: hopper_env::scenario::Overrides = serde_json::from_value(overrides).unwrap();
    sc.overrides = o;
    sc.validate().unwrap();
    sc
}

fn env_of(sc: Scenario) -> HopperEnv {
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(7));
    env
}

/// Body kinetic + gravity + air-spring potential with the foot pinned, J.
fn stance_energy(p: &PlantParams, s: &State) -> f64 {
    let k = Kinematics::of(p, s);
    0.5 * p.m_s * (s[XD] * s[XD] + s[YD] * s[YD])
        + 0.5 * p.i_s * s[PHID] * s[PHID]
        + p.m_s * p.g * s[Y]
        + p.air_potential(k.l)
}

/// The recorded states of one hop with `setting` that lie in `phase`.
fn hop_points_in(env: &mut HopperEnv, setting: f64, phase: Phase) -> Vec<(f64, State, Phase)> {
    let mut rec = PathRecorder::default();
    env.step_observed(setting, &mut rec).unwrap();
    rec.points.retain(|(_, _, ph)| *ph == phase);
    rec.points
}

#[test]
fn frictionless_stance_without_hip_torque_conserves_energy() {
    let sc = scenario_with(
        "lateral_050",
        serde_json::json!({
            "plant": {"mu_k": 0.0},
            "control": {"hip_torque_enabled": false},
            "integrator": {"rtol": 1e-12, "atol": 1e-13}
        }),
    );
    let mut env = env_of(sc);
    let p = env.config().plant.clone();
    // A drop with a forward speed gives a stance with a swinging leg.
    let mut checked = 0;
    for _ in 0..3 {
        let stance = hop_points_in(&mut env, 0.26, Phase::Stance);
        assert!(stance.len() > 10);
        let e0 = stance_energy(&p, &stance[0].1);
        for (_, s, _) in &stance {
            let rel = (stance_energy(&p, s) - e0).abs() / e0.abs();
            assert!(rel < 1e-9, "stance energy drift {rel:e}");
            checked += 1;
        }
    }
    assert!(checked > 30);
}

#[test]
fn touchdown_loses_exactly_the_foot_kinetic_energy() {
    let p = PlantParams::default();
    let mut s = State::zeros();
    s[Y] = 0.33;
    s[PHI] = 0.05;
    s[XD] = 0.8;
    s[YD] = -1.9;
    s[PHID] = 0.3;
    s[XF] = 0.02;
    s[YF] = 0.0;
    s[XFD] = 0.7;
    s[YFD] = -2.1;
    let after = touchdown_map(&s);
    let foot_ke = 0.5 * p.m_u * (s[XFD] * s[XFD] + s[YFD] * s[YFD]);
    let loss = flight_energy(&p, &s) - flight_energy(&p, &after);
    assert!((loss - foot_ke).abs() < 1e-12 * foot_ke);
    for i in [X, Y, PHI, XD, YD, PHID] {
        assert_eq!(after[i], s[i], "body entry {i} changed at touch-down");
    }
    // And in the simulator: the recorded loss is the foot's energy at the event.
    let mut env = env_of(Scenario::builtin("lateral_050").unwrap());
    let mut rec = PathRecorder::default();
    let r = env.step_observed(0.27, &mut rec).unwrap();
    let (_, s_td, _) = rec
        .points
        .iter()
        .find(|(_, s, ph)| *ph == Phase::Descent && s[YF].abs() < 1e-9)
        .copied()
        .expect("touch-down point on the path");
    let ke = 0.5 * p.m_u * (s_td[XFD].powi(2) + s_td[YFD].powi(2));
    assert!(ke > 1e-3);
    assert!((r.info.touchdown_energy_loss - ke).abs() < 1e-12);
}

#[test]
fn liftoff_impact_conserves_linear_momentum_and_stops_the_axial_rate() {
    let p = PlantParams::default();
    let mut s = State::zeros();
    s[Y] = 0.32;
    s[PHI] = -0.07;
    s[XD] = 0.9;
    s[YD] = 1.7;
    s[PHID] = -0.4;
    // Foot on the ground at rest, leg tilted and at L_max.
    let hip_x = s[X] + p.d_hip * s[PHI].sin();
    let hip_y = s[Y] - p.d_hip * s[PHI].cos();
    let dx = (p.l_max * p.l_max - hip_y * hip_y).sqrt();
    s[XF] = hip_x - dx;
    let after = stop_impact(&p, &s);
    let m0 = momentum(&p, &s);
    let m1 = momentum(&p, &after);
    assert!((m0 - m1).norm() < 1e-12, "momentum {m0} -> {m1}");
    let k1 = Kinematics::of(&p, &after);
    assert!(k1.ldot.abs() < 1e-12);
    // Vertical special case: ydot+ = m_s / (m_s + m_u) ydot-.
    let mut v = State::zeros();
    v[Y] = p.l_max + p.d_hip;
    v[YD] = 2.0;
    let va = stop_impact(&p, &v);
    assert!((va[YD] - 2.0 * p.m_s / (p.m_s + p.m_u)).abs() < 1e-14);
    assert!((va[YFD] - va[YD]).abs() < 1e-14);
}

#[test]
fn flight_centre_of_mass_follows_a_parabola() {
    let mut env = env_of(Scenario::builtin("lateral_050").unwrap());
    let p = env.config().plant.clone();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for _ in 0..40 {
        // Descent: from the apex to touch-down, servos active and the setting changing.
        let flight = hop_points_in(&mut env, 0.27, Phase::Descent);
        let (t0, s0) = (flight[0].0, flight[0].1);
        let c0 = system_com(&p, &s0);
        let v0 = momentum(&p, &s0) / (p.m_s + p.m_u);
        for (t, s, _) in &flight {
            let dt = t - t0;
            let c = system_com(&p, s);
            let ex = c.x - (c0.x + v0.x * dt);
            let ey = c.y - (c0.y + v0.y * dt - 0.5 * p.g * dt * dt);
            worst = worst.max(ex.abs()).max(ey.abs());
            n += 1;
        }
    }
    assert!(n > 200);
    assert!(
        worst < 1e-10,
        "COM departs from the parabola by {worst:e} m"
    );
}

/// Every recorded state of a whole episode, cycling through `settings`; the episode
/// must not fail.
fn episode_path(env: &mut HopperEnv, settings: &[f64]) -> Vec<(f64, State, Phase)> {
    let mut points = Vec::new();
    for i in 0.. {
        let mut rec = PathRecorder::default();
        let r = env
            .step_observed(settings[i % settings.len()], &mut rec)
            .unwrap();
        assert!(!r.terminated, "{:?}", r.info.failure_detail);
        points.extend(rec.points);
        if r.truncated {
            break;
        }
    }
    points
}

#[test]
fn vertical_drop_stays_vertical() {
    let mut env = env_of(Scenario::builtin("vertical").unwrap());
    let p = env.config().plant.clone();
    let path = episode_path(&mut env, &[0.27, 0.26, 0.285, 0.275, 0.265]);
    let worst = path.iter().fold(0.0f64, |w, (_, s, _)| {
        let theta = Kinematics::of(&p, s).theta();
        w.max(s[X].abs())
            .max(s[PHI].abs())
            .max((theta - FRAC_PI_2).abs())
    });
    assert!(path.len() > 1000);
    assert!(worst < 1e-12, "lateral drift {worst:e}");
}

#[test]
fn leg_respects_the_stop_on_lateral_runs() {
    let mut env = env_of(Scenario::builtin("lateral_050").unwrap());
    let p = env.config().plant.clone();
    let path = episode_path(&mut env, &[0.27]);
    let worst = path.iter().fold(f64::NEG_INFINITY, |w, (_, s, _)| {
        w.max(Kinematics::of(&p, s).l - p.l_max)
    });
    assert!(worst < 1e-9, "leg exceeds L_max by {worst:e} m");
}

/// The largest excess of the leg length over L_max at any recorded point of an episode
/// at a constant `setting`, the hop that fails (if one does) left out.
fn worst_stop_excess(sc: Scenario, setting: f64) -> f64 {
    let mut env = env_of(sc);
    let p = env.config().plant.clone();
    let mut worst = f64::NEG_INFINITY;
    loop {
        let mut rec = PathRecorder::default();
        let r = env.step_observed(setting, &mut rec).unwrap();
        if r.terminated {
            return worst;
        }
        for (_, s, _) in &rec.points {
            worst = worst.max(Kinematics::of(&p, s).l - p.l_max);
        }
        if r.truncated {
            return worst;
        }
    }
}

/// A free leg can leave its stop and come back within one step: at lift-off and at the
/// stop's release, DOP853's long steps let it through the stop unseen by up to 2 mm on
/// these runs, and with the setting at L_max (the leg grazing the stop) Dormand-Prince
/// let it through by up to 8 µm at the default tolerances. The stop is now watched from
/// its guard (docs/integrator.md, Event location). Rodas5P at rtol 1e-7: 5.1e-9 m.
#[test]
fn leg_respects_the_stop_with_long_steps_and_a_grazing_leg() {
    for (method, rtol) in [
        ("dop853", 1e-5),
        ("dop853", 1e-7),
        ("dopri5", 3e-8),
        ("rodas5p", 1e-7),
    ] {
        for name in ["lateral_050", "lateral_045"] {
            for setting in [0.27, 0.285] {
                let sc = scenario_with(
                    name,
                    serde_json::json!({"integrator": {"method": method, "rtol": rtol, "atol": rtol / 10.0, "atol_fast": rtol * 10.0}}),
                );
                let worst = worst_stop_excess(sc, setting);
                let bound = if method == "dop853" && rtol > 1e-6 {
                    2e-7
                } else {
                    1e-8
                };
                assert!(
                    worst < bound,
                    "{name} at {setting} m, {method} at rtol {rtol:e}: leg exceeds L_max by {worst:e} m"
                );
            }
        }
    }
}

#[test]
fn events_land_on_the_analytic_times() {
    // With the setting at L_max the dropped hopper falls rigidly: the touch-down time
    // is that of free fall, and after the vertical lift-off the apex comes ydot+/g later.
    let mut env = env_of(Scenario::builtin("vertical").unwrap());
    let p = env.config().plant.clone();
    let y0 = env.observation().y_max;
    let r = env.step(p.l_max).unwrap();
    let t_fall = (2.0 * (y0 - p.d_hip - p.l_max) / p.g).sqrt();
    assert!(
        (r.info.t_descent - t_fall).abs() < 1e-9,
        "touch-down at {} s, free fall gives {} s",
        r.info.t_descent,
        t_fall
    );
    let t_up = r.info.ydot_lo_plus / p.g;
    assert!((r.info.t_ascent - t_up).abs() < 1e-9);
    let y_apex = r.info.y_lo + r.info.ydot_lo_plus.powi(2) / (2.0 * p.g);
    assert!((r.info.apex_height - y_apex).abs() < 1e-9);
    // Lift-off happens at L_max: body height L_max + d_hip when vertical.
    assert!((r.info.y_lo - (p.l_max + p.d_hip)).abs() < 1e-9);
}

fn apex_heights(sc: Scenario, hops: usize, setting: f64) -> Vec<f64> {
    let mut env = env_of(sc);
    let mut out = Vec::new();
    for _ in 0..hops {
        let r = env.step(setting).unwrap();
        assert!(!r.terminated);
        out.push(r.info.apex_height);
        if r.truncated {
            break;
        }
    }
    out
}

#[test]
fn tighter_tolerances_move_apex_heights_by_less_than_a_micrometre() {
    for name in ["vertical", "lateral_050"] {
        let base = Scenario::builtin(name).unwrap();
        let d = hopper_env::IntegratorOptions::default();
        let tight = scenario_with(
            name,
            serde_json::json!({"integrator": {
                "rtol": d.rtol / 100.0,
                "atol": d.atol / 100.0,
                "atol_fast": d.atol_fast / 100.0
            }}),
        );
        let a = apex_heights(base, 100, 0.27);
        let b = apex_heights(tight, 100, 0.27);
        assert_eq!(a.len(), 100);
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{name}: apex heights moved by {worst:e} m");
    }
}

/// Apex speeds and targets of an episode of `sc` at a constant setting of 0.27 m.
fn speeds(sc: Scenario) -> Vec<(f64, f64)> {
    let mut env = env_of(sc);
    let mut out = Vec::new();
    loop {
        let r = env.step(0.27).unwrap();
        assert!(!r.terminated, "{:?}", r.info.failure_detail);
        out.push((r.info.speed, r.info.target_speed));
        if r.truncated {
            return out;
        }
    }
}

#[test]
fn lateral_scenarios_track_the_speed_ramp_and_hold() {
    // The figures of docs/model.md, Foot placement: held mean within 0.02 m/s, mean
    // absolute error along the ramp within 0.03 m/s (these runs under plant version 3:
    // 0.0007 and 0.0067, worst held hop 0.008; under version 4 the ramp figure, taken
    // here without a lag, is 0.0102: the speed follows the target one hop behind,
    // results/speed/speed_loop.md; held at 0.015).
    for name in ["lateral_050", "lateral_045"] {
        let sc = Scenario::builtin(name).unwrap();
        let ramp = sc.profile[0].hops as usize;
        let skip = sc.skip_hops as usize;
        let v = speeds(sc);
        assert_eq!(v.len(), 150);
        let held: Vec<f64> = v[ramp..].iter().map(|(x, d)| x - d).collect();
        let held_mean = held.iter().sum::<f64>() / held.len() as f64;
        let held_worst = held.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let ramp_mean = v[skip..ramp]
            .iter()
            .map(|(x, d)| (x - d).abs())
            .sum::<f64>()
            / (ramp - skip) as f64;
        assert!(
            held_mean.abs() < 0.002,
            "{name}: held mean error {held_mean} m/s"
        );
        assert!(
            held_worst < 0.01,
            "{name}: held worst error {held_worst} m/s"
        );
        assert!(
            ramp_mean < 0.015,
            "{name}: ramp mean abs error {ramp_mean} m/s"
        );
    }
}

/// A fixture's list of f64 bit patterns in hex.
fn hex_bits(v: &serde_json::Value) -> Vec<u64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|h| u64::from_str_radix(h.as_str().unwrap(), 16).unwrap())
        .collect()
}

/// Apex heights and apex speeds (f64 bits) of 150 hops from seed 0, the setting of hop
/// k (from 0) given by `setting`, as the fixtures were recorded; the env after them.
fn fixture_run(sc: Scenario, setting: impl Fn(usize) -> f64) -> (Vec<u64>, Vec<u64>, HopperEnv) {
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(0));
    let (mut ys, mut vs) = (Vec::new(), Vec::new());
    for k in 0..150 {
        let r = env.step(setting(k)).unwrap();
        ys.push(r.info.apex_height.to_bits());
        vs.push(r.info.speed.to_bits());
    }
    (ys, vs, env)
}

#[test]
fn integral_gain_zero_reproduces_plant_version_1_bit_for_bit() {
    let text = include_str!("data/plant_v1_lateral.json");
    let fixture: serde_json::Value = serde_json::from_str(text).unwrap();
    for run in fixture["runs"].as_array().unwrap() {
        let name = run["scenario"].as_str().unwrap();
        let sc = scenario_with(
            name,
            // Version 1's rule under the tolerances the fixture was recorded with.
            serde_json::json!({
                "control": {"c_n": 0.85, "k_i_xdot": 0.0, "k_ts_l": 0.0, "k_v_att": 10.0},
                "integrator": {"method": "dopri5", "rtol": 1e-7, "atol": 1e-8, "atol_fast": 1e-6}
            }),
        );
        let (ys, vs, env) = fixture_run(sc, |_| 0.27);
        assert_eq!(ys, hex_bits(&run["apex_height"]), "{name}: apex heights");
        assert_eq!(vs, hex_bits(&run["speed"]), "{name}: apex speeds");
        assert_eq!(env.simulator().st.inputs.xdot_err_sum, 0.0);
    }
    // The default rule does differ.
    let v = speeds(Scenario::builtin("lateral_050").unwrap());
    assert_ne!(
        v[149].0.to_bits(),
        hex_bits(&fixture["runs"][0]["speed"])[149]
    );
}

/// The recorded alternating run (settings 0.285 / 0.263 m) on `name` under `control`
/// overrides, as the fixtures of plant versions 2 and 3 hold it: apex heights and speeds.
fn fly_alternating(name: &str, control: serde_json::Value) -> (Vec<u64>, Vec<u64>) {
    let sc = scenario_with(name, serde_json::json!({ "control": control }));
    let (ys, vs, _) = fixture_run(sc, |k| if k % 2 == 0 { 0.285 } else { 0.263 });
    (ys, vs)
}

#[test]
fn no_setting_feedforward_and_the_old_damping_reproduce_plant_version_2_bit_for_bit() {
    let text = include_str!("data/plant_v2_lateral_alternating.json");
    let fixture: serde_json::Value = serde_json::from_str(text).unwrap();
    let fly = fly_alternating;
    for run in fixture["runs"].as_array().unwrap() {
        let name = run["scenario"].as_str().unwrap();
        let (ys, vs) = fly(name, serde_json::json!({"k_ts_l": 0.0, "k_v_att": 10.0}));
        assert_eq!(ys, hex_bits(&run["apex_height"]), "{name}: apex heights");
        assert_eq!(vs, hex_bits(&run["speed"]), "{name}: apex speeds");
        // The feedforward alone changes the alternating run from its second hop on.
        let (_, vs_ff) = fly(name, serde_json::json!({"k_v_att": 10.0}));
        assert_eq!(
            vs_ff[0], vs[0],
            "{name}: the first hop has no previous setting"
        );
        assert_ne!(
            vs_ff[1], vs[1],
            "{name}: the second hop plans with the setting change"
        );
    }
}

#[test]
fn version_3_gains_reproduce_plant_version_3_bit_for_bit() {
    // Plant version 4 moved k_v_att and k_ts_l off the jitter workload's choice (issue 23;
    // docs/model.md, Foot placement): version 3's values as overrides fly its bits.
    let text = include_str!("data/plant_v3_lateral_alternating.json");
    let fixture: serde_json::Value = serde_json::from_str(text).unwrap();
    let fly = fly_alternating;
    for run in fixture["runs"].as_array().unwrap() {
        let name = run["scenario"].as_str().unwrap();
        let (ys, vs) = fly(name, serde_json::json!({"k_v_att": 20.0, "k_ts_l": 0.65}));
        assert_eq!(ys, hex_bits(&run["apex_height"]), "{name}: apex heights");
        assert_eq!(vs, hex_bits(&run["speed"]), "{name}: apex speeds");
        // The default (version 4) gains do differ on this run.
        let (_, vs_default) = fly(name, serde_json::json!({}));
        assert_ne!(vs_default, vs, "{name}: version 4's defaults");
    }
}

#[test]
fn setting_feedforward_plans_the_stance_time_and_lift_off_restores_it() {
    let sc = Scenario::builtin("lateral_050").unwrap();
    let k_ts_l = hopper_env::ControlGains::default().k_ts_l;
    let mut env = env_of(sc);
    assert_eq!(env.simulator().st.inputs.l_set_prev, None);
    let mut last = 0.0;
    for k in 0..6 {
        let l = if k % 2 == 0 { 0.285 } else { 0.263 };
        last = env.step(l).unwrap().info.t_stance;
        // At the apex the input is the measured stance again, and the setting is kept.
        let inp = env.simulator().st.inputs;
        assert_eq!(inp.t_stance_prev.to_bits(), last.to_bits());
        assert_eq!(inp.l_set_prev, Some(l));
    }
    // The coming hop (0.285 after 0.263) plans with T_s + k_ts_l * 0.022: the same hop
    // from a state that already holds that T_s and no setting change flies the same bits.
    let snap = serde_json::to_value(env.snapshot()).unwrap();
    let planned = last + k_ts_l * (0.285 - 0.263);
    let mut edited = snap.clone();
    edited["sim"]["inputs"]["t_stance_prev"] = serde_json::json!(planned);
    edited["sim"]["inputs"]["l_set_prev"] = serde_json::json!(0.285);
    let reference = env.step(0.285).unwrap();
    env.restore(&serde_json::from_value(edited).unwrap())
        .unwrap();
    let same = env.step(0.285).unwrap();
    assert_eq!(same.info.speed.to_bits(), reference.info.speed.to_bits());
    // A snapshot without the field (plant version 2) reads as no previous setting.
    let mut old = snap;
    old["sim"]["inputs"]
        .as_object_mut()
        .unwrap()
        .remove("l_set_prev");
    env.restore(&serde_json::from_value(old).unwrap()).unwrap();
    assert_eq!(env.simulator().st.inputs.l_set_prev, None);
    let first = env.step(0.285).unwrap();
    assert_ne!(first.info.speed.to_bits(), reference.info.speed.to_bits());
}

#[test]
fn speed_integral_sums_apex_errors_is_snapshotted_and_reset() {
    let sc = Scenario::builtin("lateral_050").unwrap();
    let clip = 0.05;
    let k_i = hopper_env::ControlGains::default().k_i_xdot;
    let mut env = env_of(sc.clone());
    let mut sum = 0.0;
    for _ in 0..60 {
        let r = env.step(0.27).unwrap();
        sum = (sum + r.info.speed - r.info.target_speed).clamp(-clip / k_i, clip / k_i);
        assert_eq!(
            env.simulator().st.inputs.xdot_err_sum.to_bits(),
            sum.to_bits()
        );
    }
    assert!(
        sum.abs() > 0.1,
        "the integral holds the neutral-point bias: {sum}"
    );
    let snap = env.snapshot();
    let text = serde_json::to_string(&snap).unwrap();
    assert!(text.contains("xdot_err_sum"));
    let mut other = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    other.reset(Some(7));
    other
        .restore(&serde_json::from_str(&text).unwrap())
        .unwrap();
    for _ in 0..10 {
        let (a, b) = (env.step(0.27).unwrap(), other.step(0.27).unwrap());
        assert_eq!(a.info.speed.to_bits(), b.info.speed.to_bits());
        assert_eq!(a.info.apex_height.to_bits(), b.info.apex_height.to_bits());
    }
    env.reset(Some(7));
    assert_eq!(env.simulator().st.inputs.xdot_err_sum, 0.0);
    // The clip bounds the integral's offset.
    let tight = scenario_with(
        "lateral_050",
        serde_json::json!({"control": {"x_f_i_clip": 0.001}}),
    );
    let mut env = env_of(tight);
    for _ in 0..60 {
        env.step(0.27).unwrap();
        let s = env.simulator().st.inputs.xdot_err_sum;
        assert!((k_i * s).abs() <= 0.001 + 1e-15, "{s}");
    }
}

#[test]
fn failures_are_named() {
    // Bottom-out: a high drop onto a short leg.
    let mut sc = Scenario::builtin("vertical").unwrap();
    sc.initial.y0 = 3.0;
    let mut env = env_of(sc);
    let r = env.step(0.15).unwrap();
    assert!(r.terminated);
    assert_eq!(r.info.failure.as_deref(), Some("bottom_out"));
    assert_eq!(r.reward, -1.0);
    // Slip: almost no ground friction at speed.
    let sc = scenario_with(
        "lateral_050",
        serde_json::json!({"plant": {"mu_ground": 0.05}}),
    );
    let mut env = env_of(sc);
    let mut reason = None;
    for _ in 0..150 {
        let r = env.step(0.27).unwrap();
        if r.terminated {
            reason = r.info.failure.clone();
            break;
        }
    }
    assert_eq!(reason.as_deref(), Some("slip"));
    // Fall: Raibert's plain rule at speed with plant version 3's attitude damping loses
    // the hopper (docs/model.md, Foot placement; version 4's k_v_att = 40 keeps it up,
    // 0.43 m/s behind the target).
    let sc = scenario_with(
        "lateral_050",
        serde_json::json!({"control": {"placement": "raibert", "k_v_att": 20.0}}),
    );
    let mut env = env_of(sc);
    let mut reason = None;
    for _ in 0..150 {
        let r = env.step(0.27).unwrap();
        if r.terminated {
            reason = r.info.failure.clone();
            break;
        }
    }
    assert!(
        matches!(reason.as_deref(), Some("fall") | Some("slip")),
        "plain Raibert rule ended with {reason:?}"
    );
    // A terminated env refuses steps until reset, then works again.
    assert!(env.step(0.27).is_err());
    env.reset(Some(1));
    assert!(env.step(0.27).is_ok());
}
