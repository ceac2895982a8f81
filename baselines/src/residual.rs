//! The baselines as base policies of the environment's residual action mode (see
//! docs/environment.md, Residual mode).
//!
//! The wrapper lives here, not in the core, because the core cannot depend on the
//! baselines. The environment calls the base at every apex itself, so a single and a
//! vector environment compute the same setting with no Python in the loop.

use hopper_env::action::BasePolicy;
use hopper_env::env::HopperEnv;
use hopper_env::vec_env::VecHopperEnv;
use hopper_env::{HopperError, Observation, PlantParams};

use crate::lookahead::ORACLE_LOOKAHEAD_NAME;
use crate::oracle::ORACLE_NAME;
use crate::policy::{BaselineError, Policy};
use crate::registry::{make, NAMES};

/// A baseline of [`NAMES`] on the nominal plant, as a residual base.
pub struct ResidualBase {
    policy: Box<dyn Policy>,
}

impl BasePolicy for ResidualBase {
    fn name(&self) -> &str {
        self.policy.name()
    }
    fn setting(&mut self, obs: &Observation) -> f64 {
        self.policy.act(obs)
    }
    fn clone_box(&self) -> Box<dyn BasePolicy> {
        // Every baseline of NAMES is a pure function of the observation, so a new one
        // is an equal copy.
        residual_base(self.policy.name()).expect("a base rebuilds from its own name")
    }
}

/// The base policy `name`: any baseline that acts on the observation alone ([`NAMES`],
/// on the nominal plant, as `baselines.make(name)` in Python); not the oracles.
pub fn residual_base(name: &str) -> Result<Box<dyn BasePolicy>, BaselineError> {
    if !NAMES.contains(&name) {
        let why = if name == ORACLE_NAME || name == ORACLE_LOOKAHEAD_NAME {
            "it needs the simulator, not the observation"
        } else {
            "unknown policy"
        };
        return Err(BaselineError::BadResidualBase {
            name: name.to_string(),
            why: why.to_string(),
            known: NAMES.iter().map(|s| s.to_string()).collect(),
        });
    }
    let policy = make(name, &PlantParams::default())?;
    Ok(Box::new(ResidualBase { policy }))
}

fn factory(name: &str) -> Result<Box<dyn BasePolicy>, HopperError> {
    residual_base(name).map_err(|e| HopperError::Invalid {
        field: "residual_base".into(),
        message: e.to_string(),
    })
}

/// [`HopperEnv::from_json`] that rebuilds a residual base by its name.
pub fn env_from_json(text: &str) -> Result<HopperEnv, HopperError> {
    HopperEnv::from_json_with(text, &factory)
}

/// [`HopperEnv3d::from_json`] that rebuilds a residual base by its name.
pub fn env3d_from_json(text: &str) -> Result<hopper_env::plant3d::HopperEnv3d, HopperError> {
    hopper_env::plant3d::HopperEnv3d::from_json_with(text, &factory)
}

/// [`VecHopperEnv3d::from_json`] that rebuilds a residual base by its name.
///
/// [`VecHopperEnv3d::from_json`]: hopper_env::plant3d::VecHopperEnv3d::from_json
pub fn vec_env3d_from_json(text: &str) -> Result<hopper_env::plant3d::VecHopperEnv3d, HopperError> {
    hopper_env::plant3d::VecHopperEnv3d::from_json_with(text, &factory)
}

/// [`VecHopperEnv::from_json`] that rebuilds a residual base by its name.
pub fn vec_env_from_json(text: &str) -> Result<VecHopperEnv, HopperError> {
    VecHopperEnv::from_json_with(text, &factory)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hopper_env::action::{ActionMode, EnvVersion};
    use hopper_env::{EnvOptions, Scenario};

    #[test]
    fn residual_zero_flies_the_base_policy_episode_bit_for_bit() {
        let sc = Scenario::builtin("lateral_050").unwrap();
        let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Residual);
        let mut res = HopperEnv::with_options(
            sc.clone(),
            opts,
            Some(residual_base("exact_td_1d").unwrap()),
        )
        .unwrap();
        let mut met = HopperEnv::new(sc, ActionMode::Metres).unwrap();
        let mut policy = make("exact_td_1d", &PlantParams::default()).unwrap();
        res.reset(Some(1));
        let mut o_met = met.reset(Some(1)).as_agent_sees();
        loop {
            let setting = policy.act(&o_met);
            assert_eq!(res.base_action().to_bits(), setting.to_bits());
            let a = res.step(0.0).unwrap();
            let b = met.step(setting).unwrap();
            assert_eq!(a.obs, b.obs);
            assert_eq!(
                a.info.action_applied.to_bits(),
                b.info.action_applied.to_bits()
            );
            o_met = b.obs.as_agent_sees();
            if a.truncated || a.terminated {
                assert!(a.truncated && b.truncated);
                break;
            }
        }
        let copy = env_from_json(&res.to_json()).unwrap();
        assert_eq!(copy.to_json(), res.to_json());
    }

    #[test]
    fn a_residual_3d_vector_env_rebuilds_its_base_from_json() {
        use hopper_env::plant3d::{HopperEnv3d, VecHopperEnv3d};
        let sc = Scenario::builtin("push_recovery_3d").unwrap();
        let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Residual);
        let proto = HopperEnv3d::new(sc, opts, Some(residual_base("exact_td_1d").unwrap()));
        let mut v = VecHopperEnv3d::new(&proto.unwrap(), 2, 2).unwrap();
        v.reset(&[Some(1), Some(2)], &[true; 2]).unwrap();
        v.step(&[0.1, -0.1]).unwrap();
        let mut copy = vec_env3d_from_json(&v.to_json()).unwrap();
        assert_eq!(copy.first().residual_base(), Some("exact_td_1d"));
        let a = format!("{:?}", v.step(&[0.0; 2]).unwrap());
        assert_eq!(a, format!("{:?}", copy.step(&[0.0; 2]).unwrap()));
        assert!(VecHopperEnv3d::from_json(&v.to_json()).is_err());
    }

    #[test]
    fn the_oracle_and_unknown_names_are_refused_with_the_names_allowed() {
        for (name, why) in [
            ("oracle", "simulator"),
            ("oracle_lookahead", "simulator"),
            ("paper_3d", "unknown"),
        ] {
            let e = residual_base(name).err().unwrap().to_string();
            assert!(
                e.contains(name) && e.contains(why) && e.contains("exact_td_1d"),
                "{e}"
            );
        }
        for &n in NAMES {
            assert_eq!(residual_base(n).unwrap().name(), n);
        }
    }
}
