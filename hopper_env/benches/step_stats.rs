//! Accepted and rejected integrator steps per hop with a constant setting (a profiling
//! aid for the step-size control). `cargo run --release -p hopper_env --example step_stats -- NAME`
use hopper_env::sim::{HopRecord, Simulator, NOMINAL_STANCE_TIME};
use hopper_env::Scenario;

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "lateral_050".into());
    let sc = Scenario::builtin(&name).expect("builtin scenario");
    let targets = sc.targets();
    let mut sim = Simulator::new(
        sc.sim_config().expect("valid"),
        sc.initial.y0,
        sc.initial.xdot0,
        NOMINAL_STANCE_TIME,
    );
    let (mut acc, mut rej) = (0u64, 0u64);
    for (_, xdot_d) in &targets {
        sim.st.inputs.xdot_d = *xdot_d;
        let mut rec = HopRecord::default();
        sim.hop(0.27, &mut rec, &mut ()).expect("hop");
        acc += rec.accepted_steps as u64;
        rej += rec.rejected_steps as u64;
    }
    let n = targets.len() as f64;
    println!(
        "{name}: {:.1} accepted, {:.1} rejected steps per hop",
        acc as f64 / n,
        rej as f64 / n
    );
}
