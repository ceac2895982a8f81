//! What an environment is built with besides its scenario: version, action mode and
//! the reward's and residual mode's settings (see docs/environment.md, Versions).

use serde::{Deserialize, Serialize};

use crate::action::{check_residual_scale, ActionMode, EnvVersion, DEFAULT_RESIDUAL_SCALE};
use crate::error::HopperError;
use crate::reward::check_lost_hop_cost;

/// Default `lost_hop_cost` of v1, m per lost hop: the size of a large apex error, so
/// that a hop is worth flying even when badly tracked.
pub const DEFAULT_LOST_HOP_COST_V1: f64 = 0.1;

/// The environment's options; [`EnvOptions::new`] gives a version's defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvOptions {
    /// The version: what the normalized action means, the default reward.
    pub version: EnvVersion,
    /// How actions are read.
    pub action_mode: ActionMode,
    /// Cost of each hop lost to a failure, and cap of a hop's tracking cost, m; 0 gives
    /// the v0 reward.
    pub lost_hop_cost: f64,
    /// Metres per unit of a residual action.
    pub residual_scale: f64,
}

impl EnvOptions {
    /// The defaults of `version`: v0 has no lost-hop cost, v1 has
    /// [`DEFAULT_LOST_HOP_COST_V1`].
    pub fn new(version: EnvVersion, action_mode: ActionMode) -> Self {
        Self {
            version,
            action_mode,
            lost_hop_cost: match version {
                EnvVersion::V0 => 0.0,
                EnvVersion::V1 => DEFAULT_LOST_HOP_COST_V1,
            },
            residual_scale: DEFAULT_RESIDUAL_SCALE,
        }
    }

    /// Every number in its range, with the field and the range in the error.
    pub fn validate(&self) -> Result<(), HopperError> {
        check_lost_hop_cost(self.lost_hop_cost)?;
        check_residual_scale(self.residual_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_have_their_defaults_and_bad_numbers_are_named() {
        let v0 = EnvOptions::new(EnvVersion::V0, ActionMode::Metres);
        assert_eq!(v0.lost_hop_cost, 0.0);
        v0.validate().unwrap();
        let mut v1 = EnvOptions::new(EnvVersion::V1, ActionMode::Residual);
        assert_eq!(v1.lost_hop_cost, DEFAULT_LOST_HOP_COST_V1);
        v1.lost_hop_cost = f64::NAN;
        assert!(v1
            .validate()
            .unwrap_err()
            .to_string()
            .contains("lost_hop_cost"));
        v1.lost_hop_cost = 0.1;
        v1.residual_scale = -1.0;
        assert!(v1
            .validate()
            .unwrap_err()
            .to_string()
            .contains("residual_scale"));
    }
}
