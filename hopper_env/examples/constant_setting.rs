//! Runs a scenario with a constant leg setting and prints apex height and speed per hop.
//!
//! `cargo run --release --example constant_setting -- [SCENARIO|PATH] [SETTING_M]`

use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("vertical");
    let setting: f64 = match args.get(2).map(|s| s.parse()) {
        None => 0.27,
        Some(Ok(v)) => v,
        Some(Err(_)) => {
            eprintln!(
                "error: SETTING_M must be a number in metres, got '{}'",
                args[2]
            );
            return ExitCode::from(2);
        }
    };
    let scenario = if Path::new(name).exists() {
        Scenario::from_file(Path::new(name))
    } else {
        Scenario::builtin(name)
    };
    let mut env = match scenario.and_then(|s| HopperEnv::new(s, ActionMode::Metres)) {
        Ok(env) => env,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let obs = env.reset(Some(0));
    println!("# scenario {name}, constant setting {setting} m");
    println!(
        "{:>4} {:>10} {:>10} {:>10} {:>10}",
        "hop", "apex_m", "target_m", "speed_mps", "target_mps"
    );
    println!(
        "{:>4} {:>10.5} {:>10.5} {:>10.4} {:>10.4}",
        0, obs.y_max, obs.y_d_next, obs.xdot, obs.xdot_d_next
    );
    loop {
        let r = match env.step(setting) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
        let i = &r.info;
        if r.terminated {
            println!(
                "# failed at hop {}: {}",
                i.hop,
                i.failure_detail.clone().unwrap_or_default()
            );
            return ExitCode::from(1);
        }
        println!(
            "{:>4} {:>10.5} {:>10.5} {:>10.4} {:>10.4}",
            i.hop + 1.0,
            i.apex_height,
            i.target_height,
            i.speed,
            i.target_speed
        );
        if r.truncated {
            return ExitCode::SUCCESS;
        }
    }
}
