use hopper_env::dynamics::State;
use hopper_env::env::ActionMode;
use hopper_env::sim::{Phase, StepObserver};
use hopper_env::{HopperEnv, Scenario};
struct C {
    n: [u32; 3],
    last: f64,
    dt: [f64; 3],
}
impl StepObserver for C {
    fn on_step(&mut self, t: f64, _s: &State, p: Phase) {
        let i = match p {
            Phase::Ascent => 0,
            Phase::Descent => 1,
            Phase::Stance => 2,
        };
        self.n[i] += 1;
        self.dt[i] += t - self.last;
        self.last = t;
    }
}
fn main() {
    let mut sc = Scenario::builtin("lateral_050").unwrap();
    let mut m = serde_json::Map::new();
    m.insert("rtol".into(), 1e-7.into());
    m.insert("atol".into(), 1e-8.into());
    sc.overrides.integrator = Some(m);
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(0));
    for k in 0..150 {
        let mut c = C {
            n: [0; 3],
            last: env.simulator().st.t,
            dt: [0.0; 3],
        };
        let r = env.step_observed(0.27, &mut c).unwrap();
        if k % 30 == 0 || k == 149 {
            println!(
                "hop {k} asc {} desc {} stance {} | durations {:.3} {:.3} {:.3}",
                c.n[0], c.n[1], c.n[2], c.dt[0], c.dt[1], c.dt[2]
            );
        }
        if r.truncated {
            break;
        }
    }
}
