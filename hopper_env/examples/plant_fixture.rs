//! Records a plant version's fixture for hopper_env/tests/physics.rs: apex height and apex
//! speed (f64 bits in hex) of 150 hops from seed 0 on `lateral_050` and `lateral_045`,
//! settings alternating 0.285 / 0.263 m from the first hop, under the control overrides
//! given (the overrides replace the scenario's, as the test's `scenario_with` does).
//!
//! `cargo run --release -p hopper_env --example plant_fixture -- OUT.json CONTROL_JSON ABOUT`
//!
//! hopper_env/tests/data/plant_v3_lateral_alternating.json was written, under plant
//! version 3, with CONTROL_JSON `{"k_v_att": 20.0, "k_ts_l": 0.65}`.

use hopper_env::env::ActionMode;
use hopper_env::scenario::Overrides;
use hopper_env::{HopperEnv, Scenario};
use std::process::ExitCode;

fn run(name: &str, control: &serde_json::Value) -> Result<serde_json::Value, String> {
    let mut sc = Scenario::builtin(name).map_err(|e| e.to_string())?;
    sc.overrides = serde_json::from_value::<Overrides>(serde_json::json!({ "control": control }))
        .map_err(|e| format!("CONTROL_JSON: {e}"))?;
    sc.validate().map_err(|e| e.to_string())?;
    let mut env = HopperEnv::new(sc, ActionMode::Metres).map_err(|e| e.to_string())?;
    env.reset(Some(0));
    let (mut ys, mut vs) = (Vec::new(), Vec::new());
    for k in 0..150 {
        let r = env
            .step(if k % 2 == 0 { 0.285 } else { 0.263 })
            .map_err(|e| e.to_string())?;
        ys.push(format!("{:016x}", r.info.apex_height.to_bits()));
        vs.push(format!("{:016x}", r.info.speed.to_bits()));
    }
    Ok(serde_json::json!({"scenario": name, "apex_height": ys, "speed": vs}))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        eprintln!("usage: plant_fixture OUT.json CONTROL_JSON ABOUT");
        return ExitCode::from(2);
    }
    let control: serde_json::Value = match serde_json::from_str(&args[2]) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: CONTROL_JSON is not JSON: {e}");
            return ExitCode::from(2);
        }
    };
    let mut runs = Vec::new();
    for name in ["lateral_050", "lateral_045"] {
        match run(name, &control) {
            Ok(r) => runs.push(r),
            Err(e) => {
                eprintln!("error: {name}: {e}");
                return ExitCode::from(2);
            }
        }
    }
    let out = serde_json::json!({"about": args[3], "runs": runs});
    let text = serde_json::to_string_pretty(&out).expect("JSON of strings");
    if let Err(e) = std::fs::write(&args[1], text + "\n") {
        eprintln!("error: cannot write {}: {e}", args[1]);
        return ExitCode::from(2);
    }
    ExitCode::SUCCESS
}
