use baselines::*;
use hopper_env::PlantParams;
use std::f64::consts::FRAC_PI_2;
fn main() {
    let plant = PlantParams::default();
    let p1 = Paper1d::new(&plant);
    let p2 = Paper2d::new(&plant);
    let y_lo: f64 = 0.335;
    for y_max in [0.45, 0.5, 0.55, 0.6] {
        for y_d in [0.45, 0.5, 0.55, 0.6] {
            let v = (2.0 * 9.81 * (y_max - y_lo)).sqrt() * 8.6 / 8.375;
            let obs = Observation { y_max, y_d_next: y_d, l_td: 0.262, theta_td: FRAC_PI_2, theta_lo: FRAC_PI_2, ydot_lo_minus: v, ..Default::default() };
            println!("ymax {y_max} yd {y_d}: 1d {:?} exact {:?}", p1.solve(&obs), ExactTd1d::new(&plant).solve(&obs));
        }
    }
    for xd in [0.0, 0.3, 0.6, 1.0] {
        let tl = FRAC_PI_2 - 0.2;
        let v = (2.0 * 9.81 * (0.52 - 0.335 * tl.sin())).sqrt() * 8.6 / 8.375;
        let obs = Observation { y_max: 0.52, y_d_next: 0.5, l_td: 0.262, theta_td: FRAC_PI_2 + 0.2, theta_lo: tl, ydot_lo_minus: v, xdot_lo_minus: xd, ..Default::default() };
        println!("xd {xd}: 1d {:?} 2d {:?} exact2 {:?}", p1.solve(&obs), p2.solve(&obs), ExactTd2d::new(&plant).solve(&obs));
    }
}
