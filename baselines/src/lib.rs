//! Height-control baselines for the pneumatic hopper benchmark.
//!
//! A [`Policy`] maps the apex [`Observation`] to the leg-length setting `L_set` (m) for
//! the coming descent. The policies here:
//!
//! | name          | type          | what                                                  |
//! |---------------|---------------|-------------------------------------------------------|
//! | `paper_1d`    | [`Paper1d`]   | the paper's reduced model, Eqs. 4-5, faithful          |
//! | `paper_2d`    | [`Paper2d`]   | the paper's 2-D model, Eqs. 2-3, faithful              |
//! | `fixed`       | [`Fixed`]     | a constant setting (0.27 m by default)                 |
//! | `exact_td_1d` | [`ExactTd1d`] | 1-D model, measured apex, exact touch-down fixed point |
//! | `exact_td_2d` | [`ExactTd2d`] | 2-D model, measured apex, exact touch-down fixed point |
//! | `oracle`      | [`oracle_setting`] | root-finds the setting on a copy of the simulator |
//! | `paper_1d_*`, `paper_2d_*` | [`PaperReading`] | the paper's models under another reading, [`READINGS`] |
//!
//! Angles: observations use the simulator's convention (docs/model.md, Bodies and geometry); the 2-D models convert to the
//! paper's with [`paper_angle_from_spec`] (`theta_paper = pi - theta_spec`, reasoning in
//! [`angles`]).
//!
//! No policy panics or returns NaN: unreachable or non-finite cases give the documented
//! fallback (see each type), and model settings are clamped to `[L_SET_MIN, L_max]`.
#![forbid(unsafe_code)]

pub mod angles;
pub mod exact;
pub mod fixed;
pub mod model;
pub mod oracle;
pub mod paper;
pub mod readings;
pub mod residual;
pub mod stability;
pub mod stats;

pub use angles::{paper_angle_from_spec, spec_angle_from_paper};
pub use exact::{ExactTd1d, ExactTd2d};
pub use fixed::Fixed;
pub use hopper_env::Observation;
pub use model::{ModelError, ModelParams, ThetadotRule, Tolerance, L_SET_MIN};
pub use oracle::{oracle_setting, try_oracle_setting, ORACLE_NAME};
pub use paper::{Paper1d, Paper2d};
pub use readings::{PaperReading, Reading, READINGS};
pub use residual::{env_from_json, residual_base, vec_env_from_json, ResidualBase};

use hopper_env::PlantParams;

/// A height controller: called once per hop at the apex.
pub trait Policy: Send + Sync {
    /// The registry name (one of [`NAMES`] for the built-in policies).
    fn name(&self) -> &str;
    /// The leg-length setting `L_set` in metres for the coming touch-down (the
    /// environment clips it to its action box, `[L_SET_MIN, L_MAX_DEFAULT]` by default).
    /// Never NaN.
    fn act(&mut self, obs: &Observation) -> f64;
    /// Called at the start of an episode; stateless policies ignore it.
    fn reset(&mut self) {}
}

/// Names accepted by [`make`]: the literal models, `fixed`, the exact touch-down
/// variants, then the other readings in [`READINGS`] order.
pub const NAMES: &[&str] = &{
    const BASE: [&str; 5] = [
        Paper1d::NAME,
        Paper2d::NAME,
        Fixed::NAME,
        ExactTd1d::NAME,
        ExactTd2d::NAME,
    ];
    let mut out = [""; BASE.len() + READINGS.len()];
    let mut i = 0;
    while i < BASE.len() {
        out[i] = BASE[i];
        i += 1;
    }
    while i < out.len() {
        out[i] = READINGS[i - BASE.len()].name;
        i += 1;
    }
    out
};

/// Whether `name` is a baseline built on one of the paper's models (it reads the plant
/// parameters it is given; `fixed` and the oracle do not).
pub fn is_model_baseline(name: &str) -> bool {
    NAMES.contains(&name) && name != Fixed::NAME
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BaselineError {
    #[error("unknown policy `{name}`; known policies: {}", known.join(", "))]
    UnknownPolicy { name: String, known: Vec<String> },
    #[error("fixed setting = {setting} m is out of range; allowed [{lo}, {hi}]")]
    BadSetting { setting: f64, lo: f64, hi: f64 },
    #[error("the oracle needs a running episode, and this one {state}; call reset() first")]
    NotRunning { state: String },
    #[error("residual_base '{name}' is not allowed ({why}); allowed: {}", known.join(", "))]
    BadResidualBase {
        name: String,
        why: String,
        known: Vec<String>,
    },
}

/// Builds a policy by name for the plant `plant` (the models read its masses, geometry,
/// spring constant and friction).
pub fn make(name: &str, plant: &PlantParams) -> Result<Box<dyn Policy>, BaselineError> {
    match name {
        Paper1d::NAME => Ok(Box::new(Paper1d::new(plant))),
        Paper2d::NAME => Ok(Box::new(Paper2d::new(plant))),
        Fixed::NAME => Ok(Box::new(Fixed::default())),
        ExactTd1d::NAME => Ok(Box::new(ExactTd1d::new(plant))),
        ExactTd2d::NAME => Ok(Box::new(ExactTd2d::new(plant))),
        // The oracle needs the simulator, not the observation: see [`oracle_setting`].
        _ => match PaperReading::by_name(name, plant) {
            Some(p) => Ok(Box::new(p)),
            None => Err(BaselineError::UnknownPolicy {
                name: name.to_string(),
                known: NAMES.iter().map(|s| s.to_string()).collect(),
            }),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn make_builds_every_name_and_rejects_others() {
        let plant = PlantParams::default();
        for &n in NAMES {
            assert_eq!(make(n, &plant).unwrap().name(), n);
        }
        let err = make("paper_3d", &plant)
            .err()
            .expect("unknown name must fail");
        let msg = err.to_string();
        assert!(msg.contains("paper_3d"), "{msg}");
        for &n in NAMES {
            assert!(msg.contains(n), "{msg}");
        }
        assert!(make("oracle", &plant).is_err());
        assert!(make("", &plant).is_err());
    }
}
