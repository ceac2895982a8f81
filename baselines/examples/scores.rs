//! Mean absolute apex error of each baseline on the paper's scenarios (a quick look;
//! the harness `hopper-bench reproduce` is the reference).
use baselines::{make, oracle_setting, NAMES, ORACLE_NAME};
use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};

fn main() {
    for sc in ["vertical", "lateral_050", "lateral_045"] {
        let scenario = Scenario::builtin(sc).unwrap();
        let skip = scenario.skip_hops as usize;
        for name in NAMES.iter().copied().chain([ORACLE_NAME]) {
            let mut env = HopperEnv::new(scenario.clone(), ActionMode::Metres).unwrap();
            let mut obs = env.reset(Some(0));
            let mut policy = make(name, &env.config().plant).ok();
            let mut errs = vec![];
            let mut fail = None;
            loop {
                let a = match policy.as_mut() {
                    Some(p) => p.act(&obs),
                    None => oracle_setting(&env, 1e-7),
                };
                let r = env.step(a).unwrap();
                obs = r.obs;
                if r.terminated {
                    fail = r
                        .info
                        .failure
                        .clone()
                        .map(|f| format!("{f} at hop {}", r.info.hop));
                    break;
                }
                errs.push(r.info.error.abs());
                if r.truncated {
                    break;
                }
            }
            let scored = &errs[skip.min(errs.len())..];
            let mean = scored.iter().sum::<f64>() / scored.len().max(1) as f64;
            println!(
                "{sc:<12} {name:<12} mean abs {:.3} cm over {} hops {}",
                mean * 100.0,
                scored.len(),
                fail.unwrap_or_default()
            );
        }
    }
}
