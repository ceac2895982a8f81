//! Every baseline on a 3-D scenario, one seed: mean absolute apex error (cm) and the
//! hop of a failure. `cargo run --release -p baselines --example run3d -- SCENARIO [SEED]`
use baselines::{make, oracle_setting_3d, NAMES};
use hopper_env::env::{ActionMode, EnvOptions, EnvVersion};
use hopper_env::plant3d::HopperEnv3d;
use hopper_env::Scenario;

fn main() {
    let name = std::env::args().nth(1).expect("scenario");
    let seed: u64 = std::env::args().nth(2).map_or(0, |s| s.parse().unwrap());
    let sc = Scenario::builtin(&name).unwrap();
    for policy in NAMES.iter().copied().chain(["oracle"]) {
        let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Metres);
        let mut env = HopperEnv3d::new(sc.clone(), opts, None).unwrap();
        let mut pol = (policy != "oracle").then(|| make(policy, &env.config().plant).unwrap());
        let mut obs = env.reset(Some(seed));
        let (mut sum, mut n, mut fail) = (0.0, 0, None);
        loop {
            let a = match &mut pol {
                Some(p) => p.act(&obs.planar_as_agent_sees()),
                None => oracle_setting_3d(&env, 1e-9),
            };
            let r = env.step(a).unwrap();
            if r.terminated {
                fail = Some((r.info.hop, r.info.failure.clone().unwrap()));
                break;
            }
            if r.info.hop as u32 >= sc.skip_hops {
                sum += r.info.error.abs();
                n += 1;
            }
            obs = r.obs;
            if r.truncated {
                break;
            }
        }
        println!(
            "{policy:28} {:8.3} cm  fail {:?}",
            100.0 * sum / n.max(1) as f64,
            fail
        );
    }
}
