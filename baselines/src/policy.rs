//! What every baseline is: a [`Policy`], and the error of building one.

use hopper_env::Observation;

/// A height controller: called once per hop at the apex.
pub trait Policy: Send + Sync {
    /// The registry name (one of [`crate::NAMES`] for the built-in policies).
    fn name(&self) -> &str;
    /// The leg-length setting `L_set` in metres for the coming touch-down (the
    /// environment clips it to its action box, `[L_SET_MIN, L_MAX_DEFAULT]` by default).
    /// Never NaN.
    fn act(&mut self, obs: &Observation) -> f64;
    /// Called at the start of an episode; stateless policies ignore it.
    fn reset(&mut self) {}
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BaselineError {
    #[error("unknown policy `{name}`; known policies: {}", known.join(", "))]
    UnknownPolicy { name: String, known: Vec<String> },
    #[error("fixed setting = {setting} m is out of range; allowed [{lo}, {hi}]")]
    BadSetting { setting: f64, lo: f64, hi: f64 },
    #[error("the oracle needs a running episode, and this one {state}; call reset() first")]
    NotRunning { state: String },
    #[error("horizon = {horizon} hops is out of range; allowed [1, {max}]")]
    BadHorizon { horizon: usize, max: usize },
    #[error("residual_base '{name}' is not allowed ({why}); allowed: {}", known.join(", "))]
    BadResidualBase {
        name: String,
        why: String,
        known: Vec<String>,
    },
}
