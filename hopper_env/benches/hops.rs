//! Hops per second of the core simulator on one thread (SPEC sec. 6 target: 100,000 on
//! lateral hopping at the default tolerance). `cargo bench -p hopper_env`.

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use std::hint::black_box;
use std::time::Instant;

fn run(name: &str, setting: f64, min_hops: u64) -> (f64, f64) {
    let scenario = Scenario::builtin(name).expect("builtin scenario");
    let mut env = HopperEnv::new(scenario, ActionMode::Metres).expect("valid scenario");
    let mut hops = 0u64;
    let mut steps = 0.0;
    let start = Instant::now();
    while hops < min_hops {
        env.reset(Some(hops));
        loop {
            let r = env.step(black_box(setting)).expect("running episode");
            hops += 1;
            steps += r.info.integrator_steps;
            if r.terminated || r.truncated {
                break;
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    (hops as f64 / secs, steps / hops as f64)
}

fn main() {
    // `cargo test --benches` passes --bench; keep that run short.
    let quick = std::env::args().any(|a| a == "--quick") || std::env::var("CI").is_ok();
    let n = if quick { 2_000 } else { 60_000 };
    for (name, setting) in [("vertical", 0.27), ("lateral_050", 0.27)] {
        let (rate, steps) = run(name, setting, n);
        println!("{name:<12} {rate:>10.0} hops/s  ({steps:.1} integrator steps per hop)");
    }
}
