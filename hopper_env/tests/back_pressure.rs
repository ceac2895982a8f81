//! The back pressure on the piston, `plant.p_back` (docs/model.md, Air spring): it shifts
//! the spring force by A_p p_back, its default leaves the paper's Eq. 1 bit for bit, and
//! its potential stays consistent with its force.

use hopper_env::dynamics::{Kinematics, State, PHID, XD, Y, YD};
use hopper_env::env::ActionMode;
use hopper_env::sim::{PathRecorder, Phase};
use hopper_env::{HopperEnv, PlantParams, Scenario};

/// 101 kPa behind the piston, the `_gauge` scenarios' reading.
const P_ATM: f64 = 1.01e5;

fn lengths() -> impl Iterator<Item = f64> {
    (0..=20).map(|i| 0.09 + 0.195 * i as f64 / 20.0)
}

#[test]
fn back_pressure_shifts_the_force_by_a_p_p_back() {
    for n_poly in [1.0, 1.4] {
        let base = PlantParams {
            n_poly,
            ..PlantParams::default()
        };
        let backed = PlantParams {
            p_back: P_ATM,
            ..base.clone()
        };
        let shift = base.a_p * P_ATM;
        assert!((shift - 49.591).abs() < 1e-9, "{shift}");
        for l in lengths() {
            let d = base.air_force(l) - backed.air_force(l);
            // One rounding of the subtraction in the force, one here: within 2 ulp of the
            // larger operand.
            let ulp = base.air_force(l) * f64::EPSILON;
            assert!(
                (d - shift).abs() <= 2.0 * ulp,
                "L = {l}: shift {d} vs {shift}"
            );
        }
        // The static force at L_max is A_p (P_0 - p_back).
        let f_max = backed.air_force(backed.l_max);
        assert!(
            (f_max - backed.a_p * (backed.p_0 - P_ATM)).abs() < 1e-9,
            "{f_max}"
        );
    }
}

#[test]
fn zero_back_pressure_is_eq_1_bit_for_bit() {
    let p = PlantParams::default();
    assert_eq!(p.p_back.to_bits(), 0.0f64.to_bits());
    for l in lengths() {
        // The force as plant versions 1-3 computed it.
        let eq1 = p.a_p * p.p_0 * (p.l_max / l);
        assert_eq!(p.air_force(l).to_bits(), eq1.to_bits(), "L = {l}");
        let adiabatic = PlantParams {
            n_poly: 1.4,
            ..p.clone()
        };
        let old = adiabatic.a_p * adiabatic.p_0 * (adiabatic.l_max / l).powf(1.4);
        assert_eq!(adiabatic.air_force(l).to_bits(), old.to_bits(), "L = {l}");
    }
}

#[test]
fn back_pressure_potential_is_minus_the_integral_of_the_force() {
    let p = PlantParams {
        p_back: P_ATM,
        n_poly: 1.4,
        ..PlantParams::default()
    };
    assert_eq!(p.air_potential(p.l_max), 0.0);
    let h = 1e-6;
    for l in lengths() {
        let slope = (p.air_potential(l + h) - p.air_potential(l - h)) / (2.0 * h);
        assert!(
            (slope + p.air_force(l)).abs() < 1e-5,
            "L = {l}: {slope} vs {}",
            p.air_force(l)
        );
    }
}

#[test]
fn back_pressure_is_validated_with_its_range() {
    for bad in [-1.0, 4.0e5 + 1.0, f64::NAN] {
        let p = PlantParams {
            p_back: bad,
            ..PlantParams::default()
        };
        let msg = p.validate().unwrap_err().to_string();
        assert!(
            msg.contains("plant.p_back") && msg.contains("[0, 400000]"),
            "{msg}"
        );
    }
    let ok = PlantParams {
        p_back: P_ATM,
        ..PlantParams::default()
    };
    assert!(ok.validate().is_ok());
}

/// Body kinetic + gravity + air-spring potential with the foot pinned, J.
fn stance_energy(p: &PlantParams, s: &State) -> f64 {
    let k = Kinematics::of(p, s);
    0.5 * p.m_s * (s[XD] * s[XD] + s[YD] * s[YD])
        + 0.5 * p.i_s * s[PHID] * s[PHID]
        + p.m_s * p.g * s[Y]
        + p.air_potential(k.l)
}

#[test]
fn gauge_scenario_stance_conserves_energy_with_back_pressure() {
    let mut sc = Scenario::builtin("lateral_050_gauge").unwrap();
    let extra: hopper_env::scenario::Overrides = serde_json::from_value(serde_json::json!({
        "plant": {"p_0": 5.01e5, "p_back": P_ATM, "mu_k": 0.0},
        "control": {"hip_torque_enabled": false},
        "integrator": {"rtol": 1e-12, "atol": 1e-13}
    }))
    .unwrap();
    sc.overrides = extra;
    sc.validate().unwrap();
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(7));
    let p = env.config().plant.clone();
    assert_eq!(p.p_back, P_ATM);
    let mut checked = 0;
    for _ in 0..3 {
        let mut rec = PathRecorder::default();
        env.step_observed(0.26, &mut rec).unwrap();
        rec.points.retain(|(_, _, ph)| *ph == Phase::Stance);
        assert!(rec.points.len() > 10);
        let e0 = stance_energy(&p, &rec.points[0].1);
        for (_, s, _) in &rec.points {
            let rel = (stance_energy(&p, s) - e0).abs() / e0.abs();
            assert!(rel < 1e-9, "stance energy drift {rel:e}");
            checked += 1;
        }
    }
    assert!(checked > 30);
}
