//! Times 100,000 decisions of `paper_1d` and `paper_2d_theta_behind` (docs/performance.md target: at most
//! 5 us each) and, for information, of the exact touch-down variants.
//!
//! Run with `cargo run --release -p baselines --example decision_time`.

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;
use std::time::Instant;

use baselines::{make, Observation, Policy};
use hopper_env::PlantParams;

/// Apex observations of plausible hops: targets 0.45-0.60 m, apexes 0.45-0.60 m, speeds
/// 0-`max_speed` m/s with the touch-down angle growing with speed (0.255 rad per m/s).
fn observations(n: usize, max_speed: f64) -> Vec<Observation> {
    let (m_s, m_u, y_hip) = (8.375, 0.225, 0.335);
    (0..n)
        .map(|i| {
            let a = (i % 7) as f64 / 6.0;
            let b = (i % 11) as f64 / 10.0;
            let c = (i % 5) as f64 / 4.0;
            let speed = max_speed * c;
            let off = 0.255 * speed;
            let theta_lo = FRAC_PI_2 - off;
            let y_max = 0.45 + 0.15 * a;
            let y_lo = y_hip * theta_lo.sin();
            Observation {
                y_max,
                xdot: speed,
                y_d_next: 0.45 + 0.15 * b,
                xdot_d_next: speed,
                l_td: 0.25 + 0.03 * b,
                theta_td: FRAC_PI_2 + off,
                theta_lo,
                ydot_lo_minus: (2.0 * 9.81 * (y_max - y_lo)).sqrt() * (m_s + m_u) / m_s,
                xdot_lo_minus: speed,
                t_stance: 0.15,
                theta: FRAC_PI_2 + off,
                ..Observation::default()
            }
        })
        .collect()
}

fn time(pol: &mut dyn Policy, obs: &[Observation], n: usize) -> f64 {
    // Warm up.
    for o in obs.iter().take(1000) {
        black_box(pol.act(black_box(o)));
    }
    let t0 = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        acc += pol.act(black_box(&obs[i % obs.len()]));
    }
    let dt = t0.elapsed().as_secs_f64();
    black_box(acc);
    dt / n as f64 * 1e6
}

fn main() {
    let plant = PlantParams::default();
    let n = 100_000;
    let cases = [
        ("vertical (0 m/s)", observations(1000, 0.0)),
        ("lateral (0-1 m/s)", observations(1000, 1.0)),
    ];
    for (label, obs) in &cases {
        println!("{label}:");
        for name in ["paper_1d", "paper_2d_theta_behind"] {
            let mut pol = make(name, &plant).expect("known policy");
            let us = time(pol.as_mut(), obs, n);
            println!("  {name:<12} {us:8.3} us/decision over {n} decisions (target <= 5 us)");
        }
        for name in ["exact_td_1d", "exact_td_2d"] {
            let mut pol = make(name, &plant).expect("known policy");
            let m = n / 10;
            let us = time(pol.as_mut(), obs, m);
            println!("  {name:<12} {us:8.3} us/decision over {m} decisions (no target)");
        }
    }
}
