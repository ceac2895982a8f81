//! The 3-D plant's configuration (docs/model3d.md, Parameters): the planar plant's, and
//! the body's roll and yaw inertia and yaw damping.

use serde::{Deserialize, Serialize};

use crate::error::{check_range, HopperError};
use crate::integrator::IntegratorOptions;
use crate::params::{ControlGains, PlantParams};

/// Body parameters the planar plant does not have (docs/model3d.md, Parameters). The
/// pitch inertia is the planar `plant.i_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Body3dParams {
    /// Principal moment of inertia about the body's roll axis (body x, forward), kg m^2
    /// (assumed: equal to the pitch inertia, a body symmetric about its long axis).
    pub i_roll: f64,
    /// Principal moment of inertia about the body's yaw axis (body y, up, the leg's
    /// axis at rest), kg m^2 (assumed).
    pub i_yaw: f64,
    /// Torsional friction of the foot pad in stance, c_yaw: the ground's couple
    /// -c_yaw (omega . y) y on the body, N m s/rad (assumed; docs/model3d.md, Yaw).
    pub c_yaw: f64,
}

impl Default for Body3dParams {
    fn default() -> Self {
        Self {
            i_roll: 0.40,
            i_yaw: 0.08,
            c_yaw: 0.05,
        }
    }
}

impl Body3dParams {
    /// Checks every field against its allowed range (the error names it); the same
    /// range as the planar `plant.i_s` for the inertias.
    pub fn validate(&self) -> Result<(), HopperError> {
        check_range("body.i_roll", self.i_roll, 1e-5, 1e3)?;
        check_range("body.i_yaw", self.i_yaw, 1e-5, 1e3)?;
        check_range("body.c_yaw", self.c_yaw, 0.0, 1e3)?;
        Ok(())
    }
}

/// Everything the 3-D simulator needs besides the state: the planar plant's
/// configuration and the body's extra parameters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sim3dConfig {
    /// Physical parameters shared with the planar plant (`i_s` is the pitch inertia).
    pub plant: PlantParams,
    /// Low-level controller gains, per axis (docs/model3d.md, Low-level loops).
    pub control: ControlGains,
    /// Integrator options and hang guards.
    pub integrator: IntegratorOptions,
    /// Roll and yaw inertia and the yaw damping.
    pub body: Body3dParams,
}

impl Sim3dConfig {
    /// Validates the four parts.
    pub fn validate(&self) -> Result<(), HopperError> {
        self.plant.validate()?;
        self.control.validate()?;
        self.integrator.validate()?;
        self.body.validate()
    }

    /// The planar plant's configuration inside this one.
    pub fn planar(&self) -> crate::params::SimConfig {
        crate::params::SimConfig {
            plant: self.plant.clone(),
            control: self.control.clone(),
            integrator: self.integrator.clone(),
        }
    }
}
