//! The readings of the paper's controllers (`baselines::readings`) on the simulator.

use std::f64::consts::PI;

use baselines::model::{exact_thetadot, paper_thetadot_lo, ModelParams};
use baselines::readings::{LITERAL_1D, LITERAL_2D};
use baselines::{make, Paper1d, Paper2d, PaperReading, Policy, READINGS};
use hopper_env::dynamics::{Kinematics, STATE_DIM};
use hopper_env::env::ActionMode;
use hopper_env::sim::{PathRecorder, Phase};
use hopper_env::{HopperEnv, Observation, PlantParams, Scenario};

fn env(name: &str) -> HopperEnv {
    let mut e = HopperEnv::new(Scenario::builtin(name).unwrap(), ActionMode::Metres).unwrap();
    e.reset(Some(0));
    e
}

/// Runs `policy` on the scenario; returns the observations it acted on, the mean
/// absolute apex error after the scenario's skipped hops (m) and whether it failed.
fn episode(name: &str, policy: &mut dyn Policy) -> (Vec<Observation>, f64, bool) {
    let mut e = env(name);
    let skip = e.scenario().skip_hops as usize;
    let mut obs = e.observation();
    let (mut seen, mut errs) = (Vec::new(), Vec::new());
    loop {
        seen.push(obs);
        let r = e.step(policy.act(&obs)).unwrap();
        if seen.len() > skip && r.info.error.is_finite() {
            errs.push(r.info.error.abs());
        }
        if r.terminated || r.truncated {
            let failed = r.info.failure.is_some();
            let mean = errs.iter().sum::<f64>() / errs.len() as f64;
            return (seen, mean, failed);
        }
        obs = r.obs;
    }
}

#[test]
fn literal_readings_are_the_paper_policies_bit_for_bit() {
    let plant = PlantParams::default();
    let (seen, _, _) = episode("lateral_050", &mut Paper2d::new(&plant));
    let r1 = PaperReading::new(LITERAL_1D, &plant);
    let r2 = PaperReading::new(LITERAL_2D, &plant);
    let (mut p1, mut p2) = (Paper1d::new(&plant), Paper2d::new(&plant));
    for o in &seen {
        assert_eq!(r1.clone().act(o).to_bits(), p1.act(o).to_bits(), "{o:?}");
        assert_eq!(r2.clone().act(o).to_bits(), p2.act(o).to_bits(), "{o:?}");
    }
}

#[test]
fn every_reading_runs_lateral_050_and_differs_from_the_literal_policy() {
    let plant = PlantParams::default();
    for r in READINGS {
        let mut pol = make(r.name, &plant).unwrap();
        assert_eq!(pol.name(), r.name);
        let (seen, mean, failed) = episode("lateral_050", pol.as_mut());
        eprintln!(
            "{}: {} hops, mean abs error {:.2} cm, failed {failed}",
            r.name,
            seen.len(),
            mean * 100.0
        );
        assert!(seen.len() > 20, "{}: only {} hops", r.name, seen.len());
        assert!(mean.is_finite() && mean < 0.2, "{}: {mean}", r.name);
        // On the observations it met, the reading asks for other settings than the
        // literal model of its dimension.
        let mut literal = make(
            if r.name.starts_with("paper_1d") {
                "paper_1d"
            } else {
                "paper_2d_theta_behind"
            },
            &plant,
        )
        .unwrap();
        let differ = seen
            .iter()
            .filter(|o| (pol.act(o) - literal.act(o)).abs() > 1e-6)
            .count();
        // (On the slow part of the ramp the leg stays near vertical, where the
        // measured and rebuilt apex agree.)
        assert!(
            differ * 4 > seen.len(),
            "{}: differs on {differ} of {} hops",
            r.name,
            seen.len()
        );
    }
}

#[test]
fn measured_apex_equals_the_lift_off_apex_in_vertical_hopping() {
    // A vertical lift-off at L_max + d_hip followed by the plastic stop impact and a
    // ballistic flight is exactly the paper's reconstruction: the measured-apex reading
    // asks for the literal setting (to rounding) when hopping vertically.
    let plant = PlantParams::default();
    let (seen, _, failed) = episode("vertical", &mut Paper1d::new(&plant));
    assert!(!failed);
    let mut lit = Paper1d::new(&plant);
    let mut meas = make("paper_1d_measured_apex", &plant).unwrap();
    for o in &seen[1..] {
        let (a, b) = (lit.act(o), meas.act(o));
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
}

#[test]
fn fixed_point_reading_solves_its_fixed_point() {
    let plant = PlantParams::default();
    let (seen, _, _) = episode("lateral_045", &mut Paper1d::new(&plant));
    for name in ["paper_1d_fixed_point", "paper_2d_theta_ahead_fixed_point"] {
        let r = PaperReading::by_name(name, &plant).unwrap();
        let mut interior = 0;
        for o in &seen[5..] {
            let l = r.solve(o).unwrap();
            if l > 0.15 && l < plant.l_max {
                interior += 1;
                let resid = r.map(o, l).unwrap() - l;
                assert!(resid.abs() < 1e-9, "{name}: residual {resid:e}");
            }
        }
        assert!(interior * 2 > seen.len(), "{name}: {interior} interior");
    }
}

#[test]
fn symmetric_lift_off_angle_is_pi_minus_the_touch_down_angle() {
    // With theta_td^k = pi - theta_lo^k the symmetric reading is the one it changes;
    // moving theta_td moves only the symmetric reading's lift-off angle.
    let plant = PlantParams::default();
    let m = ModelParams::from_plant(&plant);
    let y_lo = (m.l_max + m.d_hip) * (PI / 2.0 - 0.12).sin();
    let base = Observation {
        y_max: 0.50,
        y_d_next: 0.56,
        l_td: 0.26,
        theta_lo: PI / 2.0 - 0.12,
        theta_td: PI / 2.0 + 0.12,
        ydot_lo_minus: (2.0 * m.g * (0.50 - y_lo)).sqrt() * (m.m_s + m.m_u) / m.m_s,
        xdot_lo_minus: 0.6,
        ..Observation::default()
    };
    // The kinematic rate keeps the settings inside the range at this speed.
    let sym = PaperReading::by_name("paper_2d_theta_ahead_symmetric_lo", &plant).unwrap();
    let lit = PaperReading::by_name("paper_2d_theta_ahead", &plant).unwrap();
    let (a, b) = (sym.map(&base, 0.26).unwrap(), lit.map(&base, 0.26).unwrap());
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    // Asymmetric stance: the symmetric reading's lift-off angle is the other one, pi -
    // theta_td, which equals the literal reading with theta_lo set to it.
    let asym = Observation {
        theta_td: PI / 2.0 + 0.08,
        ..base
    };
    let moved = Observation {
        theta_lo: PI - asym.theta_td,
        ..asym
    };
    let (c, d) = (sym.map(&asym, 0.26).unwrap(), lit.map(&asym, 0.26).unwrap());
    assert!((c - d).abs() > 1e-5, "{c} vs {d}");
    // The literal one also rebuilds y_max^k from theta_lo^k, which the symmetric reading
    // keeps at the measured previous lift-off: compare at equal rebuilt apex via the
    // lift-off speed that gives the same y_max^k from the moved angle.
    let y_lo_moved = (m.l_max + m.d_hip) * moved.theta_lo.sin();
    let y_max_k = y_lo + (base.ydot_lo_minus * m.m_s / (m.m_s + m.m_u)).powi(2) / (2.0 * m.g);
    let moved = Observation {
        ydot_lo_minus: (2.0 * m.g * (y_max_k - y_lo_moved)).sqrt() * (m.m_s + m.m_u) / m.m_s,
        ..moved
    };
    let e = lit.map(&moved, 0.26).unwrap();
    assert!((c - e).abs() < 1e-9 * c, "{c} vs {e}");
}

#[test]
fn kinematic_rate_is_the_finite_difference_rate_of_the_leg_angle_at_a_lift_off() {
    // A forward hop on lateral_050 at its top speed; the last stance state before the
    // lift-off is moved along its own velocity to difference the paper's leg angle.
    let plant = PlantParams::default();
    let mut e = env("lateral_050");
    let mut pol = Paper1d::new(&plant);
    for _ in 0..110 {
        let o = e.observation();
        e.step(pol.act(&o)).unwrap();
    }
    let mut rec = PathRecorder::default();
    let o = e.observation();
    let r = e.step_observed(pol.act(&o), &mut rec).unwrap();
    assert!(r.info.xdot_lo_minus > 0.5, "speed {}", r.info.xdot_lo_minus);
    let (_, s, _) = *rec
        .points
        .iter()
        .rev()
        .find(|(_, _, ph)| *ph == Phase::Stance)
        .unwrap();
    let k = Kinematics::of(&plant, &s);
    let paper_theta = |s: &hopper_env::dynamics::State| PI - Kinematics::of(&plant, s).theta();
    let h = 1e-6;
    let shifted = |sign: f64| {
        let mut t = s;
        for i in 0..STATE_DIM / 2 {
            t[i] += sign * h * s[i + STATE_DIM / 2];
        }
        t
    };
    let fd = (paper_theta(&shifted(1.0)) - paper_theta(&shifted(-1.0))) / (2.0 * h);
    let kin = exact_thetadot(k.rdot.x, k.rdot.y, paper_theta(&s), k.l);
    eprintln!("lift-off rate of the paper's angle: FD {fd:.6}, kinematic {kin:.6} rad/s");
    assert!((fd - kin).abs() < 1e-6 * fd.abs().max(1.0), "{fd} vs {kin}");
    assert!(fd > 0.5, "forward lift-off: the paper's angle rises, {fd}");
    // The printed formula, at the same state, has the ydot term's sign flipped.
    let m = ModelParams {
        l_max: k.l,
        ..ModelParams::from_plant(&plant)
    };
    let printed = paper_thetadot_lo(&m, k.rdot.x, k.rdot.y, paper_theta(&s));
    let flipped = exact_thetadot(k.rdot.x, -k.rdot.y, paper_theta(&s), k.l);
    assert!((printed - flipped).abs() < 1e-12, "{printed} vs {flipped}");
    assert!((printed - fd).abs() > 0.3 * fd.abs(), "{printed} vs {fd}");
}
