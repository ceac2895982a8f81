//! The baselines by name: [`NAMES`] and [`make`] (the oracle aside, which needs the
//! simulator: [`crate::oracle`]).

use hopper_env::PlantParams;

use crate::exact::{ExactTd1d, ExactTd2d};
use crate::fixed::Fixed;
use crate::paper::{Paper1d, Paper2d};
use crate::policy::{BaselineError, Policy};
use crate::readings::{PaperReading, READINGS};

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

/// Names retired in plant version 4 (issue 23: both readings of the printed 2-D rate are
/// literal, so each is named by the angle convention it takes; docs/baselines.md,
/// Angle convention), each with the name it now stands for. [`make`] accepts them;
/// [`NAMES`] does not list them.
pub const DEPRECATED_ALIASES: &[(&str, &str)] = &[
    ("paper_2d", "paper_2d_theta_behind"),
    ("paper_2d_fixed_point", "paper_2d_theta_behind_fixed_point"),
    (
        "paper_2d_symmetric_lo",
        "paper_2d_theta_behind_symmetric_lo",
    ),
    (
        "paper_2d_symmetric_lo_fixed_point",
        "paper_2d_theta_behind_symmetric_lo_fixed_point",
    ),
    ("paper_2d_kinematic", "paper_2d_theta_ahead"),
    (
        "paper_2d_kinematic_fixed_point",
        "paper_2d_theta_ahead_fixed_point",
    ),
    (
        "paper_2d_kinematic_symmetric_lo",
        "paper_2d_theta_ahead_symmetric_lo",
    ),
    (
        "paper_2d_kinematic_symmetric_lo_fixed_point",
        "paper_2d_theta_ahead_symmetric_lo_fixed_point",
    ),
];

/// The registered name `name` stands for: the new name of a deprecated alias, else
/// `name` itself.
pub fn canonical_name(name: &str) -> &str {
    DEPRECATED_ALIASES
        .iter()
        .find(|(old, _)| *old == name)
        .map_or(name, |(_, new)| new)
}

/// Whether `name` is a baseline built on one of the paper's models (it reads the plant
/// parameters it is given; `fixed` and the oracle do not).
pub fn is_model_baseline(name: &str) -> bool {
    NAMES.contains(&name) && name != Fixed::NAME
}

/// Builds a policy by name (or deprecated alias, [`DEPRECATED_ALIASES`]) for the plant
/// `plant` (the models read its masses, geometry, spring constant and friction).
pub fn make(name: &str, plant: &PlantParams) -> Result<Box<dyn Policy>, BaselineError> {
    match canonical_name(name) {
        Paper1d::NAME => Ok(Box::new(Paper1d::new(plant))),
        Paper2d::NAME => Ok(Box::new(Paper2d::new(plant))),
        Fixed::NAME => Ok(Box::new(Fixed::default())),
        ExactTd1d::NAME => Ok(Box::new(ExactTd1d::new(plant))),
        ExactTd2d::NAME => Ok(Box::new(ExactTd2d::new(plant))),
        // The oracle needs the simulator, not the observation: see [`oracle_setting`].
        other => match PaperReading::by_name(other, plant) {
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

    #[test]
    fn deprecated_aliases_build_their_new_name_and_are_not_listed() {
        let plant = PlantParams::default();
        for &(old, new) in DEPRECATED_ALIASES {
            assert!(!NAMES.contains(&old), "{old}");
            assert!(NAMES.contains(&new), "{new}");
            assert_eq!(make(old, &plant).unwrap().name(), new);
        }
        assert_eq!(canonical_name("paper_1d"), "paper_1d");
        assert_eq!(canonical_name("paper_2d"), "paper_2d_theta_behind");
    }
}
