//! Height-control baselines for the pneumatic hopper benchmark.
//!
//! A [`Policy`] maps the apex [`Observation`] to the leg-length setting `L_set` (m) for
//! the coming descent. The policies here:
//!
//! | name          | type          | what                                                  |
//! |---------------|---------------|-------------------------------------------------------|
//! | `paper_1d`    | [`Paper1d`]   | the paper's reduced model, Eqs. 4-5, literal           |
//! | `paper_2d_theta_behind` | [`Paper2d`] | the paper's 2-D model, Eqs. 2-3, literal, theta from the ground behind |
//! | `fixed`       | [`Fixed`]     | a constant setting (0.27 m by default)                 |
//! | `exact_td_1d` | [`ExactTd1d`] | 1-D model, measured apex, exact touch-down fixed point |
//! | `exact_td_2d` | [`ExactTd2d`] | 2-D model, measured apex, exact touch-down fixed point |
//! | `oracle`      | [`oracle_setting`] | root-finds the setting on a copy of the simulator |
//! | `oracle_lookahead` | [`oracle_lookahead_setting`] | searches this hop's setting over the next [`LOOKAHEAD_HORIZON`] hops |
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
pub mod lookahead;
pub mod model;
pub mod oracle;
pub mod paper;
pub mod policy;
pub mod readings;
pub mod registry;
pub mod residual;
pub mod stability;
pub mod stats;

pub use angles::{paper_angle_from_spec, spec_angle_from_paper};
pub use exact::{ExactTd1d, ExactTd2d};
pub use fixed::Fixed;
pub use hopper_env::Observation;
pub use lookahead::{
    oracle_lookahead_setting, oracle_lookahead_setting_with, try_oracle_lookahead_setting,
    try_oracle_lookahead_setting_with, Preview, LOOKAHEAD_HORIZON, ORACLE_LOOKAHEAD_NAME,
};
pub use model::{ModelError, ModelParams, ThetadotRule, Tolerance, L_SET_MIN};
pub use oracle::{
    greedy_setting, oracle_setting, oracle_setting_3d, try_oracle_setting, ORACLE_NAME,
};
pub use paper::{Paper1d, Paper2d};
pub use policy::{BaselineError, Policy};
pub use readings::{PaperReading, Reading, READINGS};
pub use registry::{canonical_name, is_model_baseline, make, DEPRECATED_ALIASES, NAMES};
pub use residual::{
    env3d_from_json, env_from_json, residual_base, vec_env3d_from_json, vec_env_from_json,
    ResidualBase,
};
