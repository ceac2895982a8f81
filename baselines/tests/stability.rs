//! The return map of the paper's 1-D controller in vertical hopping.

use baselines::make;
use baselines::stability::{lift_off_speed_for_apex, return_map, ReturnMapOptions};
use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, PlantParams, Scenario};

fn map_of(name: &str, target: f64) -> baselines::stability::ReturnMap {
    let plant = PlantParams::default();
    let mut pol = make(name, &plant).unwrap();
    let sc = Scenario::builtin("vertical").unwrap();
    let m = return_map(pol.as_mut(), target, &sc, &ReturnMapOptions::default()).unwrap();
    eprintln!(
        "{name} at {target} m: fixed point {:?}, setting {:.5} m, J rows {:?}, eigenvalues {:?}, {} Newton steps",
        m.fixed_point, m.setting, [m.jacobian.row(0), m.jacobian.row(1)], m.eigenvalues, m.iterations
    );
    m
}

#[test]
fn literal_1d_loop_is_period_2_unstable_and_the_fixed_point_reading_is_stable() {
    let lit = map_of("paper_1d", 0.50);
    let (re, im) = lit.eigenvalues[0];
    assert!(im == 0.0 && re < -1.0, "paper_1d: {:?}", lit.eigenvalues);
    assert!(lit.residual <= 1e-8);
    // The fixed point is a hop of the true plant: the touch-down leg length is the
    // setting the controller asked for (the flight servo reaches it) to 1 mm.
    assert!((lit.fixed_point[1] - lit.setting).abs() < 1e-3, "{lit:?}");
    for name in ["paper_1d_fixed_point", "exact_td_1d"] {
        let m = map_of(name, 0.50);
        assert!(m.spectral_radius() < 1.0, "{name}: {:?}", m.eigenvalues);
        // These read no memory of the previous touch-down: one eigenvalue is 0.
        assert!(
            m.eigenvalues[1].0.abs() < 1e-3,
            "{name}: {:?}",
            m.eigenvalues
        );
    }
}

#[test]
fn the_lift_off_speed_of_the_map_state_is_the_simulators() {
    let plant = PlantParams::default();
    let mut env =
        HopperEnv::new(Scenario::builtin("vertical").unwrap(), ActionMode::Metres).unwrap();
    env.reset(Some(0));
    let mut pol = make("exact_td_1d", &plant).unwrap();
    for _ in 0..15 {
        let o = env.observation();
        env.step(pol.act(&o)).unwrap();
        let o = env.true_observation();
        let v = lift_off_speed_for_apex(&plant, o.y_max, o.y_lo);
        assert!(
            (v - o.ydot_lo_minus).abs() < 1e-6 * v,
            "{v} vs {}",
            o.ydot_lo_minus
        );
    }
}

#[test]
fn bad_targets_and_options_are_errors() {
    let plant = PlantParams::default();
    let sc = Scenario::builtin("vertical").unwrap();
    let mut pol = make("paper_1d", &plant).unwrap();
    for t in [0.2, f64::NAN, 50.0] {
        let e = return_map(pol.as_mut(), t, &sc, &ReturnMapOptions::default()).unwrap_err();
        assert!(e.to_string().contains("target"), "{e}");
    }
    let opts = ReturnMapOptions {
        step: 0.0,
        ..ReturnMapOptions::default()
    };
    let e = return_map(pol.as_mut(), 0.5, &sc, &opts).unwrap_err();
    assert!(e.to_string().contains("step"), "{e}");
}
