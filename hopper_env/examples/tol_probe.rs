use hopper_env::env::ActionMode;
use hopper_env::{HopperEnv, Scenario};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("lateral_050".into());
    for rtol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11] {
        let mut sc = Scenario::builtin(&name).unwrap();
        let mut m = serde_json::Map::new();
        m.insert("rtol".into(), rtol.into());
        m.insert("atol".into(), (rtol * 0.1).into());
        sc.overrides.integrator = Some(m);
        let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
        env.reset(Some(0));
        let mut ys = vec![];
        let mut steps = 0.0;
        let t0 = std::time::Instant::now();
        loop {
            let r = env.step(0.27).unwrap();
            steps += r.info.integrator_steps;
            ys.push(r.info.apex_height);
            if r.terminated || r.truncated {
                break;
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "rtol {rtol:e} steps/hop {:.1} us/hop {:.1} last {:.12} y50 {:.12}",
            steps / ys.len() as f64,
            dt * 1e6 / ys.len() as f64,
            ys[ys.len() - 1],
            ys[49]
        );
    }
}
