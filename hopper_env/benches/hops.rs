//! Hops per second of the core simulator on one thread (target and recorded figures:
//! docs/performance.md). `cargo bench -p hopper_env`; criterion reports the throughput
//! in elements per second, an element being one hop.
//!
//! One iteration is one whole episode at a constant setting of 0.27 m, reset with the
//! same seed, so every iteration integrates the same hops. Criterion rather than a
//! hand-timed loop: on the shared 2-core machine its figures spread less between runs
//! in two of three rounds of three runs each (lateral: 8 % and 14 % against 39 % and
//! 60 %), and its confidence interval shows when a run was disturbed.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use std::hint::black_box;
use std::time::Duration;

const SETTING: f64 = 0.27;

/// Runs one episode; returns its hops and integrator steps.
fn episode(env: &mut HopperEnv) -> (u64, f64) {
    env.reset(Some(0));
    let (mut hops, mut steps) = (0, 0.0);
    loop {
        let r = env.step(black_box(SETTING)).expect("running episode");
        hops += 1;
        steps += r.info.integrator_steps;
        if r.terminated || r.truncated {
            return (hops, steps);
        }
    }
}

fn hops(c: &mut Criterion) {
    let mut group = c.benchmark_group("hops");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    for name in ["vertical", "lateral_050"] {
        let scenario = Scenario::builtin(name).expect("builtin scenario");
        let mut env = HopperEnv::new(scenario, ActionMode::Metres).expect("valid scenario");
        let (n, steps) = episode(&mut env);
        println!(
            "{name}: {n} hops per episode, {:.1} integrator steps per hop",
            steps / n as f64
        );
        group.throughput(Throughput::Elements(n));
        group.bench_function(name, |b| b.iter(|| episode(&mut env)));
    }
    group.finish();
}

criterion_group!(benches, hops);
criterion_main!(benches);
