//! Checks of the baseline policies against independent computations.

use std::f64::consts::{FRAC_PI_2, PI};

use baselines::model::{exact_thetadot, paper_thetadot_lo, stance_setting_2d};
use baselines::{
    make, paper_angle_from_spec, spec_angle_from_paper, BaselineError, ExactTd1d, ExactTd2d,
    ModelError, ModelParams, Observation, Paper1d, Paper2d, Policy, ThetadotRule, Tolerance, NAMES,
};
use hopper_env::PlantParams;

const G: f64 = 9.81;
const M_S: f64 = 8.375;
const M_U: f64 = 0.225;
const D_HIP: f64 = 0.05;
const L_MAX: f64 = 0.285;
const MU_K: f64 = 5.0;
/// K_s = A_p P_0 L_max, written out independently of the crate.
const K_S: f64 = 4.91e-4 * 4.0e5 * 0.285;

/// Lift-off speed before the impact that reaches `y_max` from a lift-off at `y_lo`.
fn v_lo_minus_for_apex(y_max: f64, y_lo: f64) -> f64 {
    (2.0 * G * (y_max - y_lo)).sqrt() * (M_S + M_U) / M_S
}

/// A vertical hop: apex 0.50 m reached from a vertical lift-off, target 0.55 m.
fn vertical_obs() -> Observation {
    let y_lo = L_MAX + D_HIP;
    Observation {
        y_max: 0.50,
        y_d_next: 0.55,
        l_td: 0.262,
        theta_td: FRAC_PI_2,
        theta_lo: FRAC_PI_2,
        theta: FRAC_PI_2,
        ydot_lo_minus: v_lo_minus_for_apex(0.50, y_lo),
        t_stance: 0.15,
        ..Observation::default()
    }
}

/// A forward hop at 0.5 m/s: foot ahead at touch-down, behind at lift-off (simulator angles).
fn forward_obs() -> Observation {
    let theta_lo = FRAC_PI_2 - 0.13;
    let y_lo = (L_MAX + D_HIP) * theta_lo.sin();
    Observation {
        y_max: 0.50,
        xdot: 0.5,
        y_d_next: 0.55,
        xdot_d_next: 0.5,
        l_td: 0.262,
        theta_td: FRAC_PI_2 + 0.13,
        theta_lo,
        ydot_lo_minus: v_lo_minus_for_apex(0.50, y_lo),
        xdot_lo_minus: 0.5,
        t_stance: 0.15,
        theta: FRAC_PI_2,
        ..Observation::default()
    }
}

/// A slow forward hop at 0.2 m/s (leg 0.05 rad off vertical at touch-down and lift-off).
fn slow_forward_obs() -> Observation {
    let theta_lo = FRAC_PI_2 - 0.05;
    let y_lo = (L_MAX + D_HIP) * theta_lo.sin();
    Observation {
        xdot: 0.2,
        xdot_d_next: 0.2,
        theta_td: FRAC_PI_2 + 0.05,
        theta_lo,
        ydot_lo_minus: v_lo_minus_for_apex(0.50, y_lo),
        xdot_lo_minus: 0.2,
        ..forward_obs()
    }
}

/// One classical RK4 step of the time-domain 1-D stance ODE
/// m_s Lddot = K_s / L - mu_k Ldot - m_s g, state (L, Ldot).
fn rk4_1d(mu_k: f64, l: f64, v: f64, dt: f64) -> (f64, f64) {
    let acc = |l: f64, v: f64| K_S / (M_S * l) - mu_k * v / M_S - G;
    let (k1l, k1v) = (v, acc(l, v));
    let (k2l, k2v) = (
        v + 0.5 * dt * k1v,
        acc(l + 0.5 * dt * k1l, v + 0.5 * dt * k1v),
    );
    let (k3l, k3v) = (
        v + 0.5 * dt * k2v,
        acc(l + 0.5 * dt * k2l, v + 0.5 * dt * k2v),
    );
    let (k4l, k4v) = (v + dt * k3v, acc(l + dt * k3l, v + dt * k3v));
    (
        l + dt / 6.0 * (k1l + 2.0 * k2l + 2.0 * k3l + k4l),
        v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

/// Integrates the stance forward in time from touch-down `(l_td, v_td)` at a fixed 1 us
/// step until the leg reaches L_max, locating the crossing by bisection on the last
/// step; returns the lift-off speed Ldot there.
fn lift_off_speed_rk4(mu_k: f64, l_td: f64, v_td: f64) -> f64 {
    let dt = 1e-6;
    let (mut l, mut v) = (l_td, v_td);
    for _ in 0..2_000_000 {
        let (l1, v1) = rk4_1d(mu_k, l, v, dt);
        if l1 >= L_MAX && v1 > 0.0 {
            let (mut lo, mut hi) = (0.0, dt);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rk4_1d(mu_k, l, v, mid).0 >= L_MAX {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return rk4_1d(mu_k, l, v, hi).1;
        }
        l = l1;
        v = v1;
    }
    panic!("no lift-off within 2 s");
}

#[test]
fn paper_1d_setting_reproduces_the_target_lift_off_speed_in_the_time_domain() {
    let plant = PlantParams::default();
    let mut pol = Paper1d::new(&plant);
    for (y_d, y_max, l_td) in [
        (0.55, 0.50, 0.262),
        (0.60, 0.50, 0.25),
        (0.50, 0.45, 0.27),
        (0.60, 0.55, 0.255),
    ] {
        let y_lo = L_MAX + D_HIP;
        let obs = Observation {
            y_max: 0.0, // paper_1d must not read it
            y_d_next: y_d,
            l_td,
            ydot_lo_minus: v_lo_minus_for_apex(y_max, y_lo),
            ..vertical_obs()
        };
        let l_set = pol.act(&obs);
        assert!(l_set > 0.15 && l_set < L_MAX, "{l_set}");
        // Independent touch-down state: apex from the lift-off speed, height L_td + d_hip.
        let v_plus = obs.ydot_lo_minus * M_S / (M_S + M_U);
        let y_max_k = y_lo + v_plus * v_plus / (2.0 * G);
        assert!((y_max_k - y_max).abs() < 1e-12);
        let v_td = -(2.0 * G * (y_max_k - (l_td + D_HIP))).sqrt();
        let v_lo = lift_off_speed_rk4(MU_K, l_set, v_td);
        let v_lo_target = v_lo_minus_for_apex(y_d, y_lo);
        let rel = (v_lo - v_lo_target).abs() / v_lo_target;
        eprintln!("y_d {y_d}: paper-tolerance lift-off speed error {rel:.2e}");
        assert!(
            rel < 1e-4,
            "y_d {y_d}: lift-off speed {v_lo} vs target {v_lo_target} (rel {rel:e})"
        );
        // The same with the tight tolerance: agreement to well below the paper's.
        let tight = Paper1d::with_model(ModelParams::from_plant(&plant), Tolerance::TIGHT);
        let l_tight = tight.solve(&obs).unwrap();
        let v_lo = lift_off_speed_rk4(MU_K, l_tight, v_td);
        let rel = (v_lo - v_lo_target).abs() / v_lo_target;
        assert!(rel < 1e-8, "tight: rel {rel:e}");
    }
}

#[test]
fn paper_2d_model_integrates_eqs_2_3_consistently_with_a_time_domain_check() {
    // Time-domain form of Eqs. 2-3: yddot = K_s sin / (m_s L) - mu_k ydot / m_s - g,
    // Ldot = ydot / sin, thetadot = thetadot_lo L_max^2 / L^2; forward from the model's
    // touch-down state it must return to (L_max, theta_lo, ydot_lo-).
    let p = ModelParams::from_plant(&PlantParams::default());
    let th_lo = paper_angle_from_spec(FRAC_PI_2 - 0.2);
    let v_lo = 2.0;
    let w = 1.5; // rad/s at lift-off
    let v_td = -1.9;
    let (l_td, th_td) = stance_setting_2d(&p, v_lo, v_td, th_lo, w, Tolerance::TIGHT).unwrap();
    let f = |s: [f64; 3]| {
        let (l, th, v) = (s[0], s[1], s[2]);
        let sn = th.sin();
        [
            v / sn,
            w * L_MAX * L_MAX / (l * l),
            K_S * sn / (M_S * l) - MU_K * v / M_S - G,
        ]
    };
    let step = |s: [f64; 3], dt: f64| {
        let add =
            |a: [f64; 3], b: [f64; 3], h: f64| [a[0] + h * b[0], a[1] + h * b[1], a[2] + h * b[2]];
        let k1 = f(s);
        let k2 = f(add(s, k1, 0.5 * dt));
        let k3 = f(add(s, k2, 0.5 * dt));
        let k4 = f(add(s, k3, dt));
        let mut out = s;
        for i in 0..3 {
            out[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    };
    let mut s = [l_td, th_td, v_td];
    let dt = 1e-6;
    let mut done = false;
    for _ in 0..2_000_000 {
        let s1 = step(s, dt);
        if s1[0] >= L_MAX && s1[2] > 0.0 {
            let (mut lo, mut hi) = (0.0, dt);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if step(s, mid)[0] >= L_MAX {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            s = step(s, hi);
            done = true;
            break;
        }
        s = s1;
    }
    assert!(done);
    assert!((s[2] - v_lo).abs() < 1e-7, "ydot at lift-off {}", s[2]);
    assert!((s[1] - th_lo).abs() < 1e-7, "theta at lift-off {}", s[1]);
}

#[test]
fn paper_2d_reduces_to_paper_1d_when_vertical_and_at_rest() {
    let plant = PlantParams::default();
    for (y_d, y_max, l_td) in [
        (0.55, 0.50, 0.262),
        (0.60, 0.45, 0.24),
        (0.50, 0.45, 0.27),
        (0.45, 0.62, 0.28), // out of reach: both clamp to L_max
    ] {
        let obs = Observation {
            y_d_next: y_d,
            y_max,
            l_td,
            ydot_lo_minus: v_lo_minus_for_apex(y_max, L_MAX + D_HIP),
            xdot_lo_minus: 0.0,
            ..vertical_obs()
        };
        match (
            Paper1d::new(&plant).solve(&obs),
            Paper2d::new(&plant).solve(&obs),
        ) {
            (Ok(a), Ok((b, th))) => {
                assert!(
                    (a - b).abs() < 1e-9,
                    "paper_1d {a} vs paper_2d_theta_behind {b}"
                );
                assert!((th - FRAC_PI_2).abs() < 1e-12);
            }
            (a, b) => {
                assert!(y_d < 0.5, "both should solve: {a:?} {b:?}");
                assert!(a.is_err() && b.is_err());
            }
        }
        let a = Paper1d::new(&plant).act(&obs);
        let b = Paper2d::new(&plant).act(&obs);
        assert!(
            (a - b).abs() < 1e-9,
            "paper_1d {a} vs paper_2d_theta_behind {b}"
        );
        let a = ExactTd1d::new(&plant).solve(&obs).unwrap();
        let b = ExactTd2d::new(&plant).solve(&obs).unwrap();
        assert!((a - b).abs() < 1e-9, "exact_td_1d {a} vs exact_td_2d {b}");
    }
    // With forward speed the 2-D model differs (range widened so that both solve).
    let mut wide = ModelParams::from_plant(&plant);
    wide.l_set_max = 1.0;
    let obs = slow_forward_obs();
    let a = Paper1d::with_model(wide, Tolerance::PAPER)
        .solve(&obs)
        .unwrap();
    let (b, _) = Paper2d::with_model(wide, Tolerance::PAPER)
        .solve(&obs)
        .unwrap();
    assert!((a - b).abs() > 1e-4, "{a} {b}");
}

/// Rate of the paper's angle by central differences of the hip position (foot pinned at
/// the origin, hip moving at constant velocity).
fn paper_angle_rate_fd(theta_spec: f64, l: f64, xdot: f64, ydot: f64) -> f64 {
    let ang = |t: f64| {
        let hx = l * theta_spec.cos() + xdot * t;
        let hy = l * theta_spec.sin() + ydot * t;
        paper_angle_from_spec(hy.atan2(hx))
    };
    let h = 1e-6;
    (ang(h) - ang(-h)) / (2.0 * h)
}

#[test]
fn angle_translation_and_thetadot_sign_for_a_forward_hopper() {
    let p = ModelParams::from_plant(&PlantParams::default());
    // Touch-down posture of a forward hopper: foot ahead of the hip, theta_spec > pi/2.
    let th_td_spec = FRAC_PI_2 + 0.2;
    let th_td_paper = paper_angle_from_spec(th_td_spec);
    assert!(th_td_paper < FRAC_PI_2);
    assert!((th_td_paper - (PI - th_td_spec)).abs() < 1e-15);
    assert!((spec_angle_from_paper(th_td_paper) - th_td_spec).abs() < 1e-15);
    // The paper's angle is the one measured from the ground behind the foot (-x).
    let (hx, hy) = (th_td_spec.cos(), th_td_spec.sin());
    assert!(hx < 0.0);
    assert!((hy.atan2(-hx) - th_td_paper).abs() < 1e-14);

    // Lift-off of a forward hopper: foot behind the hip, moving forward and up. During
    // stance the leg sweeps from foot-ahead to foot-behind: theta_spec falls, so the
    // paper's angle rises.
    let th_lo_spec = FRAC_PI_2 - 0.2;
    let th_lo_paper = paper_angle_from_spec(th_lo_spec);
    assert!(th_lo_paper > FRAC_PI_2);
    let (xdot, ydot) = (1.0, 1.9);
    let true_rate = paper_angle_rate_fd(th_lo_spec, L_MAX, xdot, ydot);
    assert!(true_rate > 0.0);
    assert!((exact_thetadot(xdot, ydot, th_lo_paper, L_MAX) - true_rate).abs() < 1e-6);
    let formula = paper_thetadot_lo(&p, xdot, ydot, th_lo_paper);
    assert!(
        formula > 0.0,
        "paper's thetadot_lo has the sign of the true rate"
    );
    // Read with theta from the ground ahead (theta_paper = theta_spec) instead, the
    // formula is exactly d(pi - theta_spec)/dt, the true rate of the angle from behind:
    // exact kinematics (paper_2d_theta_ahead; docs/baselines.md, Angle convention).
    let rate_spec = -true_rate;
    assert!((paper_thetadot_lo(&p, xdot, ydot, th_lo_spec) + rate_spec).abs() < 1e-6);
    // Read with theta from the ground behind, the printed ydot term has the other sign
    // from exact kinematics, so it overstates the rate (kept in paper_2d_theta_behind).
    assert!(formula > true_rate);
    // Issue 23's figures: theta_spec = 75 deg, xdot = 1 m/s, ydot = 1.9 m/s.
    let th75 = 75f64.to_radians();
    let exact75 = exact_thetadot(1.0, 1.9, paper_angle_from_spec(th75), p.l_max);
    let behind75 = paper_thetadot_lo(&p, 1.0, 1.9, paper_angle_from_spec(th75));
    assert!((behind75 - 5.115).abs() < 5e-4, "{behind75}");
    assert!((exact75 - 1.664).abs() < 5e-4, "{exact75}");
    assert!((paper_thetadot_lo(&p, 1.0, 1.9, th75) - exact75).abs() < 1e-12);

    // Integrated backwards, Eq. 3 with this sign carries the leg from the foot-behind
    // lift-off through vertical to a foot-ahead touch-down (range widened so that the
    // model's own answer is visible).
    let mut wide = p;
    wide.l_set_max = 1.0;
    for rule in [ThetadotRule::Paper, ThetadotRule::Kinematic] {
        let mut pol = Paper2d::with_model(wide, Tolerance::PAPER);
        pol.thetadot = rule;
        let (_, th_model_td) = pol.solve(&slow_forward_obs()).unwrap();
        assert!(
            th_model_td < FRAC_PI_2,
            "{rule:?}: touch-down angle {th_model_td}"
        );
        assert!(spec_angle_from_paper(th_model_td) > FRAC_PI_2);
    }
}

/// Checks the fixed-point condition of the clamped map at `l`: `phi(l) = l` inside the
/// range, or `phi` pointing outwards at a range end. Returns whether `l` is interior.
fn check_fixed_point(what: &str, l: f64, phi: Result<f64, ModelError>) -> bool {
    if l == 0.15 {
        assert!(phi.unwrap() <= l, "{what}: lower end");
        false
    } else if l == L_MAX {
        assert!(
            matches!(
                phi,
                Err(ModelError::AboveRange { .. } | ModelError::SingularOnDescent { .. })
            ) || phi.unwrap() >= l,
            "{what}: upper end"
        );
        false
    } else {
        assert!(l > 0.15 && l < L_MAX, "{what}: {l}");
        let r = phi.unwrap() - l;
        assert!(r.abs() <= 1e-9, "{what}: fixed point residual {r:e}");
        true
    }
}

#[test]
fn exact_td_variants_satisfy_their_fixed_point() {
    let plant = PlantParams::default();
    let e1 = ExactTd1d::new(&plant);
    let mut interior = [0u32; 3];
    for obs in [vertical_obs(), slow_forward_obs(), forward_obs()] {
        for y_d in [0.45, 0.5, 0.52, 0.55, 0.6, 0.7] {
            let obs = Observation {
                y_d_next: y_d,
                ..obs
            };
            let l = e1.solve(&obs).unwrap();
            if check_fixed_point("exact_td_1d", l, e1.map(&obs, l)) {
                interior[0] += 1;
                // The fixed point differs from the paper's previous-hop approximation.
                if let Ok(p) = Paper1d::new(&plant).solve(&obs) {
                    assert!((p - l).abs() > 1e-4, "{p} {l}");
                }
            }
            for (k, rule) in [ThetadotRule::Paper, ThetadotRule::Kinematic]
                .into_iter()
                .enumerate()
            {
                let mut e2 = ExactTd2d::new(&plant);
                e2.thetadot = rule;
                let l = e2.solve(&obs).unwrap();
                if check_fixed_point("exact_td_2d", l, e2.map(&obs, l)) {
                    interior[1 + k] += 1;
                }
            }
        }
    }
    eprintln!("interior fixed points (1d, 2d paper, 2d kinematic): {interior:?}");
    assert!(
        interior.iter().all(|&n| n >= 4),
        "interior cases {interior:?}"
    );
    // Targets out of reach clamp to the range ends, where the map points outwards.
    let obs = Observation {
        y_d_next: 2.0,
        ..vertical_obs()
    };
    assert_eq!(e1.solve(&obs).unwrap(), 0.15);
    let obs = Observation {
        y_d_next: 0.40,
        ..vertical_obs()
    };
    assert_eq!(e1.solve(&obs).unwrap(), L_MAX);
}

#[test]
fn exact_td_1d_agrees_with_paper_1d_when_the_paper_approximations_are_exact() {
    // If the previous touch-down leg length equals this hop's fixed point and the apex
    // equals the one implied by the lift-off speed, the two controllers coincide (to
    // the paper's tolerance).
    let plant = PlantParams::default();
    let mut obs = vertical_obs();
    let y_lo = L_MAX + D_HIP;
    let v_plus = obs.ydot_lo_minus * M_S / (M_S + M_U);
    obs.y_max = y_lo + v_plus * v_plus / (2.0 * G);
    let l_star = ExactTd1d::new(&plant).solve(&obs).unwrap();
    obs.l_td = l_star;
    let l_paper = Paper1d::new(&plant).solve(&obs).unwrap();
    assert!(
        ((l_paper - l_star) / l_star).abs() < 1e-4,
        "{l_paper} vs {l_star}"
    );
    // paper_1d ignores the measured apex; exact_td_1d uses it.
    let moved = Observation {
        y_max: obs.y_max + 0.05,
        ..obs
    };
    assert_eq!(
        Paper1d::new(&plant).solve(&moved).unwrap(),
        Paper1d::new(&plant).solve(&obs).unwrap()
    );
    assert!(ExactTd1d::new(&plant).solve(&moved).unwrap() > l_star + 1e-3);
}

#[test]
fn make_rejects_unknown_names() {
    let plant = PlantParams::default();
    match make("raibert", &plant) {
        Err(BaselineError::UnknownPolicy { name, known }) => {
            assert_eq!(name, "raibert");
            assert_eq!(
                known,
                NAMES.iter().map(|s| s.to_string()).collect::<Vec<_>>()
            );
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(p) => panic!("made {}", p.name()),
    }
}

#[test]
fn fixed_checked_rejects_settings_outside_the_range() {
    assert_eq!(
        baselines::Fixed::checked(0.25, 0.15, 0.285)
            .unwrap()
            .setting(),
        0.25
    );
    let e = baselines::Fixed::checked(0.4, 0.15, 0.285)
        .unwrap_err()
        .to_string();
    assert!(e.contains("0.4") && e.contains("[0.15, 0.285]"), "{e}");
    assert!(baselines::Fixed::checked(f64::NAN, 0.15, 0.285).is_err());
}

fn garbage_observations() -> Vec<Observation> {
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        1e10,
        -1e10,
        0.0,
        -1.0,
        1e-300,
        f64::MIN_POSITIVE,
    ];
    let mut out = Vec::new();
    for &v in &specials {
        out.push(Observation::from_slice(&[v; 16]).unwrap());
        for i in 0..16 {
            let mut a = forward_obs().to_array();
            a[i] = v;
            out.push(Observation::from_slice(&a).unwrap());
            let mut a = vertical_obs().to_array();
            a[i] = v;
            out.push(Observation::from_slice(&a).unwrap());
        }
    }
    out.push(Observation::default());
    // Deterministic wide random observations (a small LCG).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..300 {
        let mut a = [0.0; 16];
        for x in a.iter_mut() {
            *x = (next() - 0.3) * 10f64.powf(next() * 4.0 - 2.0);
        }
        out.push(Observation::from_slice(&a).unwrap());
    }
    out
}

#[test]
fn policies_return_finite_in_range_settings_for_garbage() {
    let plant = PlantParams::default();
    let obs_list = garbage_observations();
    for &n in NAMES {
        let mut pol = make(n, &plant).unwrap();
        pol.reset();
        for obs in &obs_list {
            let l = pol.act(obs);
            assert!(
                l.is_finite() && (0.15..=L_MAX).contains(&l),
                "{n} returned {l} for {obs:?}"
            );
        }
    }
}

#[test]
fn nominal_settings_are_plausible() {
    // A hop from 0.55 m to 0.50 m needs less energy: a longer, softer leg than for
    // 0.55 -> 0.60.
    let plant = PlantParams::default();
    for &n in &[
        "paper_1d",
        "paper_2d_theta_behind",
        "exact_td_1d",
        "exact_td_2d",
    ] {
        let mut pol = make(n, &plant).unwrap();
        let down = pol.act(&vertical_obs());
        let up = pol.act(&Observation {
            y_d_next: 0.60,
            ..vertical_obs()
        });
        assert!(up < down, "{n}: {up} !< {down}");
        assert!(down > 0.2 && down < L_MAX, "{n}: {down}");
    }
}
