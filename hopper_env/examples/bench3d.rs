//! Speed and accuracy of the 3-D plant on the straight 3-D run (docs/model3d.md,
//! Benchmark): 20 vertical hops, then the commanded speed ramps to 1.0 m/s along a
//! heading of 30 deg over 100 hops and holds for 30, at a constant setting of 0.27 m.
//! Prints hops/s at the default tolerances (one thread) and the largest apex-height
//! difference from the same run at rtol 1e-11 (open loop).
//!
//! `cargo run --release -p hopper_env --example bench3d -- [EPISODES]`

use std::process::ExitCode;
use std::time::Instant;

use hopper_env::integrator::{IntegratorOptions, Method};
use hopper_env::plant3d::{HopRecord3d, Sim3dConfig, Simulator3d};
use hopper_env::sim::{HopRecord, Simulator, NOMINAL_STANCE_TIME};
use hopper_env::SimConfig;
use nalgebra::Vector3;

/// Hops of one episode.
const HOPS: usize = 150;
/// The constant setting, m.
const SETTING: f64 = 0.27;

/// Commanded speed of hop `k`, m/s.
fn command(k: usize) -> f64 {
    if k < 20 {
        0.0
    } else {
        ((k - 20) as f64 / 100.0).min(1.0)
    }
}

/// The same run on the planar plant (heading 0), for the speed under the same load.
fn planar_episode() -> Result<u32, String> {
    let mut sim = Simulator::new(SimConfig::default(), 0.55, 0.0, NOMINAL_STANCE_TIME);
    let mut rec = HopRecord::default();
    let mut steps = 0;
    for k in 0..HOPS {
        sim.st.inputs.xdot_d = command(k);
        sim.hop(SETTING, &mut rec, &mut ())
            .map_err(|f| format!("hop {k}: {}", f.detail))?;
        steps += rec.accepted_steps + rec.rejected_steps;
    }
    Ok(steps)
}

/// Apex heights of one episode, or the failure's text.
fn episode(integrator: &IntegratorOptions) -> Result<(Vec<f64>, u32), String> {
    let cfg = Sim3dConfig {
        integrator: integrator.clone(),
        ..Default::default()
    };
    let heading = 30f64.to_radians();
    let mut sim = Simulator3d::new(cfg, 0.55, Vector3::zeros(), heading, NOMINAL_STANCE_TIME);
    let mut rec = HopRecord3d::default();
    let mut steps = 0;
    let mut apexes = Vec::with_capacity(HOPS);
    for k in 0..HOPS {
        sim.st.inputs.v_d = command(k);
        let apex = sim
            .hop(SETTING, &mut rec, &mut ())
            .map_err(|f| format!("hop {k}: {}", f.detail))?;
        apexes.push(apex.height);
        steps += rec.accepted_steps + rec.rejected_steps;
    }
    Ok((apexes, steps))
}

fn main() -> ExitCode {
    let episodes: usize = match std::env::args().nth(1).map(|s| s.parse()) {
        None => 20,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("error: EPISODES must be a positive integer");
            return ExitCode::from(2);
        }
    };
    let default = IntegratorOptions::default();
    let tight = IntegratorOptions {
        method: Method::Dop853,
        rtol: 1e-11,
        atol: 1e-12,
        atol_fast: 1e-12,
        ..Default::default()
    };
    let start = Instant::now();
    let mut apexes = Vec::new();
    let mut steps = 0;
    for _ in 0..episodes {
        match episode(&default) {
            Ok((a, n)) => (apexes, steps) = (a, n),
            Err(e) => {
                eprintln!("error: the straight 3-D run failed at {e}");
                return ExitCode::from(1);
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let reference = match episode(&tight) {
        Ok((a, _)) => a,
        Err(e) => {
            eprintln!("error: the tight-tolerance run failed at {e}");
            return ExitCode::from(1);
        }
    };
    let worst = apexes
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    let hops = (episodes * HOPS) as f64;
    let start = Instant::now();
    let mut planar_steps = 0;
    for _ in 0..episodes {
        match planar_episode() {
            Ok(n) => planar_steps = n,
            Err(e) => {
                eprintln!("error: the planar run failed at {e}");
                return ExitCode::from(1);
            }
        }
    }
    let planar_secs = start.elapsed().as_secs_f64();
    println!("straight 3-D run: {episodes} episodes x {HOPS} hops in {secs:.3} s");
    println!(
        "hops/s (one thread, default tolerances): {:.0}",
        hops / secs
    );
    println!(
        "steps per hop: {:.1} (planar plant on the same run at heading 0: {:.1}, {:.0} hops/s)",
        f64::from(steps) / HOPS as f64,
        f64::from(planar_steps) / HOPS as f64,
        hops / planar_secs
    );
    println!("open-loop apex accuracy against rtol 1e-11: {worst:.3e} m");
    println!(
        "last apex {:.6} m (reference {:.6} m)",
        apexes[HOPS - 1],
        reference[HOPS - 1]
    );
    ExitCode::SUCCESS
}
