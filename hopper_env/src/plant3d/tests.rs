//! Checks of the 3-D plant (docs/model3d.md, Checks): the planar plant as its special
//! case, invariance under a turn about the vertical, conservation laws, an independent
//! derivation of the equations of motion, and parameter validation.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::dynamics::{
    angular_momentum, flight_energy, get3, inertia, momentum, put3, renormalise, stop_impact,
    system_com, touchdown_map, Dynamics3d, Inputs3d, Kinematics3d, State3d, FOOT, FOOT_VEL, OMEGA,
    POS, QUAT, VEL,
};
use super::params::{Body3dParams, Sim3dConfig};
use super::sim::{HopRecord3d, Simulator3d, StepObserver3d};
use crate::dynamics::Mode;
use crate::integrator::dop853::Dop853;
use crate::integrator::stepper::{AcceptedStep, RkStepper};
use crate::integrator::{Dopri5Options, IntegratorOptions, Method};
use crate::params::{FootPlacement, SimConfig};
use crate::scenario::Scenario;
use crate::sim::{HopRecord, Phase, Simulator, NOMINAL_STANCE_TIME};
use crate::HopperError;

/// Tight tolerances for both plants: rtol 1e-11 as tests/accuracy.rs's reference, with
/// atol 1e-13 (at 1e-12 the 3-D plant's forward speeds sit 1.1e-9 m/s from the planar
/// ones on lateral_050, its own error at rtol 1e-11; docs/model3d.md, Checks).
fn tight() -> IntegratorOptions {
    IntegratorOptions {
        method: Method::Dop853,
        rtol: 1e-11,
        atol: 1e-13,
        atol_fast: 1e-13,
        ..Default::default()
    }
}

/// A planar run on a built-in scenario: its speed commands, and settings from a
/// proportional height rule (closed loop on the planar plant, as a baseline would
/// choose them), recorded hop by hop.
#[derive(Clone)]
struct Recorded {
    y0: f64,
    xdot0: f64,
    /// (setting, commanded speed) per hop.
    sequence: Vec<(f64, f64)>,
}

fn record(name: &str, hops: usize) -> Recorded {
    let sc = Scenario::builtin(name).unwrap();
    let targets = sc.targets();
    let mut sim = Simulator::new(
        SimConfig::default(),
        sc.initial.y0,
        sc.initial.xdot0,
        NOMINAL_STANCE_TIME,
    );
    let mut rec = HopRecord::default();
    let mut apex = sc.initial.y0;
    let mut setting = 0.275;
    let mut sequence = Vec::new();
    for &(y_d, xdot_d) in targets.iter().take(hops) {
        // An integral height rule (a shorter setting hops higher; docs/baselines.md has
        // the real controllers, this only varies the setting as one would).
        setting = (setting - 0.02 * (y_d - apex)).clamp(0.25, 0.285);
        sim.st.inputs.xdot_d = xdot_d;
        sim.hop(setting, &mut rec, &mut ()).unwrap();
        apex = rec.apex.y;
        sequence.push((setting, xdot_d));
    }
    Recorded {
        y0: sc.initial.y0,
        xdot0: sc.initial.xdot0,
        sequence,
    }
}

/// Apex heights and forward speeds of the planar plant on `run`, open loop.
fn planar_replay(run: &Recorded, integ: &IntegratorOptions) -> Vec<(f64, f64)> {
    let cfg = SimConfig {
        integrator: integ.clone(),
        ..Default::default()
    };
    let mut sim = Simulator::new(cfg, run.y0, run.xdot0, NOMINAL_STANCE_TIME);
    let mut rec = HopRecord::default();
    run.sequence
        .iter()
        .map(|&(l_set, xdot_d)| {
            sim.st.inputs.xdot_d = xdot_d;
            sim.hop(l_set, &mut rec, &mut ()).unwrap();
            (rec.apex.y, rec.apex.xdot)
        })
        .collect()
}

/// Apex heights, speeds along the heading, and the largest lateral excursion (position,
/// speed, roll and yaw rates) of the 3-D plant replaying `run` along `heading`.
fn replay_3d(run: &Recorded, integ: &IntegratorOptions, heading: f64) -> (Vec<(f64, f64)>, f64) {
    let planar_cfg = SimConfig {
        integrator: integ.clone(),
        ..Default::default()
    };
    let start = Simulator::new(planar_cfg, run.y0, run.xdot0, NOMINAL_STANCE_TIME);
    let cfg = Sim3dConfig {
        integrator: integ.clone(),
        ..Default::default()
    };
    let mut sim = Simulator3d::from_planar(cfg, &start.st, heading);
    let (e_f, e_l) = sim.st.inputs.frame();
    let mut rec = HopRecord3d::default();
    let mut lateral = 0.0f64;
    let out = run
        .sequence
        .iter()
        .map(|&(l_set, v_d)| {
            sim.st.inputs.v_d = v_d;
            let apex = sim.hop(l_set, &mut rec, &mut ()).unwrap();
            let s = &sim.st.s;
            let w_b = get3(s, OMEGA);
            for v in [
                get3(s, POS).dot(&e_l),
                apex.velocity.dot(&e_l),
                get3(s, FOOT).dot(&e_l),
                w_b.x,
                w_b.y,
            ] {
                lateral = lateral.max(v.abs());
            }
            (apex.height, apex.velocity.dot(&e_f))
        })
        .collect();
    (out, lateral)
}

fn max_diff(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(h, v), (x, y)| {
        (h.max((x.0 - y.0).abs()), v.max((x.1 - y.1).abs()))
    })
}

const SCENARIOS: [(&str, usize); 3] = [
    ("vertical", 100),
    ("lateral_050", 150),
    ("lateral_045", 150),
];

/// The same run at the constant setting 0.27 m (tests/accuracy.rs's protocol).
fn constant(run: &Recorded) -> Recorded {
    Recorded {
        sequence: run.sequence.iter().map(|&(_, v)| (0.27, v)).collect(),
        ..*run
    }
}

/// The sequences compared under each tolerance rule: at tight tolerances both the
/// recorded and the constant setting (<= 1e-9); at the defaults the constant one
/// (<= 1e-7, the open-loop accuracy constraint). At the defaults the recorded settings
/// put the planar plant itself 9.3e-8 m and 4.8e-7 m/s off its tight run (lateral_045),
/// so they cannot separate the plants there (docs/model3d.md, Checks).
fn cases(name: &str, hops: usize) -> Vec<(String, Recorded, IntegratorOptions, f64)> {
    let run = record(name, hops);
    vec![
        (
            format!("{name} recorded, tight"),
            run.clone(),
            tight(),
            1e-9,
        ),
        (
            format!("{name} constant, tight"),
            constant(&run),
            tight(),
            1e-9,
        ),
        (
            format!("{name} constant, default"),
            constant(&run),
            IntegratorOptions::default(),
            1e-7,
        ),
    ]
}

#[test]
fn the_planar_plant_is_the_special_case_in_the_x_y_plane() {
    for (name, hops) in SCENARIOS {
        for (case, run, integ, tol) in cases(name, hops) {
            let planar = planar_replay(&run, &integ);
            let (spatial, lateral) = replay_3d(&run, &integ, 0.0);
            let (dh, dv) = max_diff(&planar, &spatial);
            assert!(
                dh <= tol && dv <= tol,
                "{case}: apex {dh:e} m, speed {dv:e} m/s"
            );
            // In the x-y plane the lateral equations are exactly zero.
            assert_eq!(lateral, 0.0, "{case}");
        }
    }
}

#[test]
fn a_run_turned_about_the_vertical_has_the_same_apex_heights() {
    for (name, hops) in [("vertical", 40), ("lateral_050", 150)] {
        for (case, run, integ, tol) in cases(name, hops) {
            let planar = planar_replay(&run, &integ);
            for deg in [30.0f64, 90.0, 217.0] {
                let (turned, lateral) = replay_3d(&run, &integ, deg.to_radians());
                let (dh, dv) = max_diff(&planar, &turned);
                assert!(
                    dh <= tol && dv <= tol,
                    "{case} at {deg} deg: apex {dh:e} m, speed {dv:e} m/s"
                );
                // Off the axes the plane is kept to round-off, not exactly.
                assert!(lateral < 1e-9, "{case} at {deg} deg: lateral {lateral:e}");
            }
        }
    }
}

/// A flight state off every plane: body tilted about a skew axis and tumbling, leg
/// shorter than L_max and off the vertical, foot moving sideways; far above the ground.
fn tumbling_state(cfg: &Sim3dConfig) -> State3d {
    let mut s = State3d::zeros();
    put3(&mut s, POS, &Vector3::new(0.3, 5.0, -0.2));
    put3(&mut s, VEL, &Vector3::new(0.7, 1.2, -0.4));
    let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.15, 0.4, -0.25));
    s.fixed_rows_mut::<4>(QUAT)
        .copy_from_slice(&[q.w, q.i, q.j, q.k]);
    put3(&mut s, OMEGA, &Vector3::new(1.5, 2.5, -1.1));
    let r = q.to_rotation_matrix();
    let hip = get3(&s, POS) + r * Vector3::new(0.0, -cfg.plant.d_hip, 0.0);
    let leg = Vector3::new(0.05, -0.22, 0.04);
    put3(&mut s, FOOT, &(hip + leg));
    put3(&mut s, FOOT_VEL, &Vector3::new(0.9, 0.8, 0.3));
    s
}

/// Integrates `f` with DOP853 at `rtol` for `duration` s (the last point from the
/// dense output, so that two runs end at the same time), returning the end state and
/// the largest value of `check(t, state)` over the accepted steps.
fn integrate(
    f: impl Fn(f64, &State3d) -> State3d,
    s0: State3d,
    duration: f64,
    rtol: f64,
    mut check: impl FnMut(f64, &State3d) -> f64,
) -> (State3d, f64) {
    let opts = Dopri5Options::new(rtol, rtol * 0.1, 0.01, 1e-14);
    let mut integ = Dop853::new(&opts);
    let (mut t, mut y) = (0.0, s0);
    let mut f0 = f(t, &y);
    let mut worst = 0.0f64;
    loop {
        let (step, _) = RkStepper::<19>::step(&mut integ, &f, t, &y, &f0).unwrap();
        let end = step.start() + step.size();
        if end >= duration {
            let th = (duration - step.start()) / step.size();
            let y_end = <Dop853 as RkStepper<19>>::dense(&step, &f).at_fraction(th);
            worst = worst.max(check(duration, &y_end));
            return (y_end, worst);
        }
        t = end;
        y = *step.end_state();
        f0 = *step.end_derivative();
        worst = worst.max(check(t, &y));
    }
}

fn flight_dynamics(cfg: &Sim3dConfig, l_set: f64) -> Dynamics3d<'_> {
    Dynamics3d::new(
        cfg,
        Mode::Flight { stop: false },
        Inputs3d {
            l_set,
            v_d: 0.3,
            heading: 0.4,
            t_stance_prev: 0.15,
            err_sum: [0.01, -0.02],
            l_set_prev: None,
        },
    )
}

#[test]
fn in_flight_the_com_is_ballistic_and_the_angular_momentum_is_conserved() {
    let mut cfg = Sim3dConfig::default();
    // Three different principal moments, so the body's free rotation is not a
    // symmetric top's.
    cfg.body.i_roll = 0.31;
    cfg.body.i_yaw = 0.08;
    for torque in [false, true] {
        cfg.control.hip_torque_enabled = torque;
        let dynm = flight_dynamics(&cfg, 0.2);
        let s0 = tumbling_state(&cfg);
        let (c0, p0, h0) = (
            system_com(&cfg, &s0),
            momentum(&cfg, &s0),
            angular_momentum(&cfg, &s0),
        );
        let m = cfg.plant.total_mass();
        let g = Vector3::new(0.0, -cfg.plant.g, 0.0);
        let (_, worst) = integrate(
            |_, y| dynm.eval(y).0,
            s0,
            0.3,
            1e-12,
            |t, y| {
                let c = c0 + p0 * (t / m) + g * (0.5 * t * t);
                let dc = (system_com(&cfg, y) - c).norm();
                let dh = (angular_momentum(&cfg, y) - h0).norm() / h0.norm();
                dc.max(dh)
            },
        );
        assert!(worst < 1e-9, "hip torque {torque}: {worst:e}");
        // The leg swung and the body tumbled: the run was not near-trivial.
        let k = Kinematics3d::of(&cfg, &s0);
        assert!(k.omega_leg.norm() > 1.0, "{:?}", k.omega_leg);
    }
}

#[test]
fn flight_energy_is_conserved_with_conservative_leg_forces() {
    let mut cfg = Sim3dConfig::default();
    cfg.plant.mu_k = 0.0;
    cfg.plant.k_d_len = 0.0;
    cfg.control.hip_torque_enabled = false;
    cfg.body.i_roll = 0.31;
    let l_set = 0.2;
    let dynm = flight_dynamics(&cfg, l_set);
    let energy = |y: &State3d| {
        let l = Kinematics3d::of(&cfg, y).l;
        flight_energy(&cfg, y) + 0.5 * cfg.plant.k_p_len * (l - l_set) * (l - l_set)
    };
    let s0 = tumbling_state(&cfg);
    let e0 = energy(&s0);
    let (y, worst) = integrate(
        |_, y| dynm.eval(y).0,
        s0,
        0.3,
        1e-12,
        |_, y| (energy(y) - e0).abs(),
    );
    assert!(worst < 1e-9 * e0.abs(), "{worst:e} J of {e0} J");
    // The leg spring did work: the kinetic part changed.
    assert!((flight_energy(&cfg, &y) - e0).abs() > 1e-3);
}

#[test]
fn impacts_keep_the_momentum_and_stop_the_leg() {
    let cfg = Sim3dConfig::default();
    let mut s = tumbling_state(&cfg);
    // Touch-down: the body's entries untouched, the foot at rest on the ground.
    let td = touchdown_map(&s);
    assert_eq!(td.fixed_rows::<13>(0), s.fixed_rows::<13>(0));
    assert_eq!(get3(&td, FOOT_VEL), Vector3::zeros());
    assert_eq!(td[FOOT + 1], 0.0);
    // Lift-off / stop impact with the leg extending: total linear and angular momentum
    // kept, the axial rate zero after.
    put3(&mut s, FOOT_VEL, &Vector3::new(0.1, -2.0, 0.2));
    let k = Kinematics3d::of(&cfg, &s);
    assert!(k.ldot > 1.0, "{}", k.ldot);
    let out = stop_impact(&cfg, &s);
    let dp = (momentum(&cfg, &out) - momentum(&cfg, &s)).norm();
    let dh = (angular_momentum(&cfg, &out) - angular_momentum(&cfg, &s)).norm();
    assert!(dp < 1e-12 && dh < 1e-12, "{dp:e} {dh:e}");
    assert!(Kinematics3d::of(&cfg, &out).ldot.abs() < 1e-12);
    // The body's rotation took part (the impulse does not pass through its c.m.).
    assert!((get3(&out, OMEGA) - get3(&s, OMEGA)).norm() > 1e-3);
}

/// Largest deviation of |q| from 1 over the accepted steps and events.
#[derive(Default)]
struct NormWatch(f64);
impl StepObserver3d for NormWatch {
    fn on_step(&mut self, _t: f64, s: &State3d, _phase: Phase) {
        let q = s.fixed_rows::<4>(QUAT);
        self.0 = self.0.max((q.norm() - 1.0).abs());
    }
}

#[test]
fn the_quaternion_stays_unit_over_a_non_planar_100_hop_run() {
    let cfg = Sim3dConfig::default();
    let heading = 30f64.to_radians();
    let mut sim = Simulator3d::new(cfg, 0.55, Vector3::zeros(), heading, NOMINAL_STANCE_TIME);
    // A sideways shove and a roll rate make the run leave every vertical plane.
    // (A roll rate of 0.3 rad/s makes the first stance slip, as the same pitch rate
    // does in the planar plant.)
    put3(&mut sim.st.s, VEL, &Vector3::new(0.0, 0.0, 0.05));
    sim.st.s[OMEGA] = 0.1;
    let mut rec = HopRecord3d::default();
    let mut watch = NormWatch::default();
    for k in 0..100 {
        sim.st.inputs.v_d = (k as f64 / 60.0).min(1.0);
        sim.hop(0.27, &mut rec, &mut watch).unwrap();
    }
    // Between steps the dense output may drift by its error; the states the simulator
    // keeps are unit to round-off.
    let q = sim.st.s.fixed_rows::<4>(QUAT);
    assert!((q.norm() - 1.0).abs() <= 1e-12, "{}", q.norm());
    assert!(watch.0 <= 1e-12, "{:e}", watch.0);
    // It ran along the heading at the command, upright.
    let (e_f, _) = sim.st.inputs.frame();
    let v = get3(&sim.st.s, VEL).dot(&e_f);
    assert!((v - 1.0).abs() < 0.1, "{v}");
}

/// The equations of motion derived again, in the world frame: Newton for the body and
/// the foot, Euler's equation with the inertia tensor turned into the world,
/// I_w alpha = tau - omega x I_w omega, and the stop force found from d2L/dt2 being
/// affine in the axial force rather than from the effective mass.
fn reference_flight(
    cfg: &Sim3dConfig,
    s: &State3d,
    tau: Vector3<f64>,
    l_set: f64,
    stop: bool,
) -> State3d {
    let p = &cfg.plant;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        s[QUAT],
        s[QUAT + 1],
        s[QUAT + 2],
        s[QUAT + 3],
    ));
    let rot = q.to_rotation_matrix().into_inner();
    let j = Matrix3::from_diagonal(&inertia(cfg));
    let i_w = rot * j * rot.transpose();
    let w_b = get3(s, OMEGA);
    let w = rot * w_b;
    let c = get3(s, POS);
    let hip_rel = rot * Vector3::new(0.0, -p.d_hip, 0.0);
    let r = c + hip_rel - get3(s, FOOT);
    let l = r.norm();
    let u = r / l;
    let rdot = get3(s, VEL) + w.cross(&hip_rel) - get3(s, FOOT_VEL);
    let ldot = u.dot(&rdot);
    let gv = Vector3::new(0.0, -p.g, 0.0);
    // Accelerations for an axial force f: the leg pushes the body at the hip with
    // f u + (tau x u) / L and the foot with the opposite.
    let acc = |f: f64| {
        let push = u * f + tau.cross(&u) / l;
        let a_b = push / p.m_s + gv;
        let a_f = -push / p.m_u + gv;
        let torque = hip_rel.cross(&push) - tau;
        let alpha = i_w.lu().solve(&(torque - w.cross(&(i_w * w)))).unwrap();
        (a_b, a_f, alpha)
    };
    let lddot = |f: f64| {
        let (a_b, a_f, alpha) = acc(f);
        let rdd = a_b + alpha.cross(&hip_rel) + w.cross(&w.cross(&hip_rel)) - a_f;
        // L'' from differentiating L^2 = r . r twice.
        (rdd.dot(&r) + rdot.norm_squared() - ldot * ldot) / l
    };
    let mut f = -p.k_p_len * (l - l_set) - (p.k_d_len + p.mu_k) * ldot;
    if stop {
        // A probe of 1 kN keeps the slope's rounding far below the force's.
        let (a0, a1) = (lddot(f), lddot(f + 1e3));
        f -= 1e3 * a0 / (a1 - a0);
    }
    let (a_b, a_f, alpha) = acc(f);
    let mut d = State3d::zeros();
    put3(&mut d, POS, &get3(s, VEL));
    put3(&mut d, VEL, &a_b);
    let qd = q.into_inner() * Quaternion::from_imag(w_b) * 0.5;
    d.fixed_rows_mut::<4>(QUAT)
        .copy_from_slice(&[qd.w, qd.i, qd.j, qd.k]);
    // omega_b = R^T omega_w, so omega_b' = R^T alpha (R' R^T omega = omega x omega = 0).
    put3(&mut d, OMEGA, &(rot.transpose() * alpha));
    put3(&mut d, FOOT, &get3(s, FOOT_VEL));
    put3(&mut d, FOOT_VEL, &a_f);
    d
}

/// A small deterministic generator for the random states (xorshift64*).
struct Rand(u64);
impl Rand {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn vec(&mut self, scale: f64) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()) * scale
    }
}

#[test]
fn a_second_derivation_agrees_on_derivatives_and_on_a_non_planar_run() {
    let mut cfg = Sim3dConfig::default();
    cfg.body.i_roll = 0.31;
    let mut rng = Rand(0x1234_5678_9abc_def1);
    for i in 0..200 {
        let mut s = tumbling_state(&cfg);
        put3(&mut s, VEL, &rng.vec(2.0));
        let q = UnitQuaternion::from_scaled_axis(rng.vec(0.6));
        s.fixed_rows_mut::<4>(QUAT)
            .copy_from_slice(&[q.w, q.i, q.j, q.k]);
        put3(&mut s, OMEGA, &rng.vec(3.0));
        let hip = get3(&s, POS) + q * Vector3::new(0.0, -cfg.plant.d_hip, 0.0);
        let leg = Vector3::new(0.0, -0.22, 0.0) + rng.vec(0.05);
        put3(&mut s, FOOT, &(hip + leg));
        put3(&mut s, FOOT_VEL, &rng.vec(2.0));
        let stop = i % 2 == 1;
        cfg.control.hip_torque_enabled = i % 4 < 2;
        let mut dynm = flight_dynamics(&cfg, 0.2);
        dynm.mode = Mode::Flight { stop };
        let (d, fr) = dynm.eval(&s);
        let r = reference_flight(&cfg, &s, fr.tau, 0.2, stop);
        let err = (d - r).norm() / r.norm();
        assert!(
            err < 1e-12,
            "state {i}, stop {stop}: {err:e}\n{}\n{r}",
            d - r
        );
    }
    // A short non-planar integration of both, with the servo on.
    cfg.control.hip_torque_enabled = true;
    let dynm = flight_dynamics(&cfg, 0.2);
    let s0 = tumbling_state(&cfg);
    let ours = integrate(|_, y| dynm.eval(y).0, s0, 0.25, 1e-12, |_, _| 0.0).0;
    let theirs = integrate(
        |_, y| {
            let (_, fr) = dynm.eval(y);
            reference_flight(&cfg, y, fr.tau, 0.2, false)
        },
        s0,
        0.25,
        1e-12,
        |_, _| 0.0,
    )
    .0;
    let err = (ours - theirs).norm();
    assert!(err < 1e-9, "{err:e}");
}

#[test]
fn the_placement_rule_is_the_planar_one_per_axis() {
    // Along the heading the offset is the planar rule's; across it, the same rule
    // with zero commanded speed. Checked with the plain rule, whose terms are speeds.
    let mut cfg = Sim3dConfig::default();
    cfg.control.placement = FootPlacement::Raibert;
    let mut inputs = flight_dynamics(&cfg, 0.27).inputs;
    inputs.heading = 1.1;
    let dynm = Dynamics3d::new(&cfg, Mode::Flight { stop: false }, inputs);
    let (e_f, e_l) = dynm.inputs.frame();
    let mut s = tumbling_state(&cfg);
    put3(
        &mut s,
        VEL,
        &(e_f * 0.8 + e_l * -0.2 + Vector3::new(0.0, -1.0, 0.0)),
    );
    let k = Kinematics3d::of(&cfg, &s);
    let d = dynm.foot_offset(&s, &k);
    let half_t = dynm.inputs.t_stance_prev * 0.5;
    let want_f = 0.8 * half_t + cfg.control.k_xdot * (0.8 - dynm.inputs.v_d);
    let want_l = -0.2 * half_t + cfg.control.k_xdot * -0.2;
    assert!((d.dot(&e_f) - want_f).abs() < 1e-15, "{d}");
    assert!((d.dot(&e_l) - want_l).abs() < 1e-15, "{d}");
    assert_eq!(d.y, 0.0);
}

#[test]
fn renormalise_returns_the_factor_it_applied() {
    let mut s = State3d::zeros();
    s.fixed_rows_mut::<4>(QUAT)
        .copy_from_slice(&[2.0, 0.0, 0.0, 0.0]);
    assert_eq!(renormalise(&mut s), 0.5);
    assert_eq!(s[QUAT], 1.0);
}

#[test]
fn bad_body_parameters_are_rejected_with_the_numbers() {
    assert!(Sim3dConfig::default().validate().is_ok());
    for (field, body) in [
        (
            "body.i_roll",
            Body3dParams {
                i_roll: 0.0,
                ..Default::default()
            },
        ),
        (
            "body.i_yaw",
            Body3dParams {
                i_yaw: -0.1,
                ..Default::default()
            },
        ),
        (
            "body.c_yaw",
            Body3dParams {
                c_yaw: f64::NAN,
                ..Default::default()
            },
        ),
    ] {
        let cfg = Sim3dConfig {
            body,
            ..Default::default()
        };
        match cfg.validate() {
            Err(HopperError::OutOfRange { field: f, lo, .. }) => {
                assert_eq!(f, field);
                assert!(lo >= 0.0);
            }
            other => panic!("{field}: {other:?}"),
        }
    }
    // The pitch inertia is the planar plant's, validated there.
    let mut cfg = Sim3dConfig::default();
    cfg.plant.i_s = 0.0;
    let msg = cfg.validate().unwrap_err().to_string();
    assert!(msg.contains("plant.i_s = 0"), "{msg}");
}
