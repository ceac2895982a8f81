//! Exact hybrid simulator of the planar pneumatic monopod of Harbick & Sukhatme
//! ("Controlling Hopping Height of a Pneumatic Monopod", ICRA 2002) and a per-hop
//! environment on top of it: one step is one hop, from apex to apex.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// Version of the plant's physics (equations of motion, events, low-level loops,
/// parameter defaults): bumped whenever a change alters simulated trajectories.
/// Results from different plant versions are not comparable. Version 2: the foot
/// placement's integral speed term and c_N = 0.80. Version 3: the neutral point's
/// setting feedforward k_ts_l = 0.65 and k_v,att = 20, chosen on a jitter workload.
/// Version 4: k_ts_l = 0.45 and k_v,att = 40, chosen on a neutral workload (issue 23;
/// see docs/model.md, Foot placement).
pub const PLANT_VERSION: u32 = 4;

pub mod action;
pub mod draws;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod info;
pub mod integrator;
pub mod observation;
pub mod options;
pub mod params;
pub mod planner;
pub mod plant3d;
pub mod reward;
pub mod roots;
pub mod scenario;
pub mod sim;
pub mod snapshot;
pub mod strict_json;
pub mod vec_env;
pub mod worker_pool;

pub use action::{ActionMode, BasePolicy, EnvVersion};
pub use env::{HopperEnv, StepInfo, StepResult};
pub use error::HopperError;
pub use integrator::{IntegratorOptions, Method};
pub use observation::Observation;
pub use options::EnvOptions;
pub use params::{ControlGains, FootPlacement, PlantParams, SimConfig, L_MAX_DEFAULT, L_SET_MIN};
pub use planner::Planner;
pub use scenario::Scenario;
pub use sim::{FailureReason, HopRecord, Simulator};
