//! The 3-D plant (issue 26, docs/model3d.md): the planar hopper of docs/model.md with a
//! rigid body of full inertia, attitude as a unit quaternion, and a point foot on a
//! massless prismatic leg with a 2-axis hip. It shares the planar plant's air spring,
//! leg PD, friction and leg stop ([`PlantParams`]), low-level gains ([`ControlGains`]),
//! events and failure machinery ([`crate::sim`]), root finder ([`crate::roots`]) and
//! integrators ([`crate::integrator::stepper`]). With motion in the x-y plane it is the
//! planar plant (docs/model3d.md, Planar special case).

pub mod dynamics;
pub mod env;
pub mod observation;
pub mod params;
pub mod sim;
pub mod vec_env;

#[cfg(test)]
mod tests;

pub use dynamics::{Dynamics3d, Inputs3d, Kinematics3d, State3d, STATE3D_DIM};
pub use env::{EnvState3d, HopperEnv3d, StepResult3d, Target3d};
pub use observation::{Observation3d, OBS3D_DIM, OBS3D_FIELDS};
pub use params::{Body3dParams, Sim3dConfig};
pub use sim::{Apex3d, HopRecord3d, Simulator3d, Transition3d};
pub use vec_env::{Slot3d, SlotOutput3d, VecHopperEnv3d};
