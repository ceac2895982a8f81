//! The environment's options from Python arguments (version, mode, reward and
//! residual settings); the core validates the numbers, the baselines the base name.

use pyo3::prelude::*;

use hopper_env::action::{ActionMode, BasePolicy, EnvVersion};
use hopper_env::{EnvOptions, HopperEnv};

use crate::conversions::{extract_float, parse_mode};
use crate::error::{BindError, BindResult};
use crate::scenario::parse_scenario;

/// Base policy of the residual mode when none is named.
pub const DEFAULT_RESIDUAL_BASE: &str = "exact_td_1d";

pub fn parse_version(version: u32) -> BindResult<EnvVersion> {
    match version {
        0 => Ok(EnvVersion::V0),
        1 => Ok(EnvVersion::V1),
        _ => Err(BindError::Value(format!(
            "env_version must be 0 or 1, got {version}"
        ))),
    }
}

pub fn version_number(version: EnvVersion) -> u32 {
    match version {
        EnvVersion::V0 => 0,
        EnvVersion::V1 => 1,
    }
}

/// The environment a constructor's arguments describe (the vector env's prototype).
pub fn env_from_args(
    scenario_json: &str,
    action_mode: &str,
    env_version: u32,
    lost_hop_cost: Option<&Bound<'_, PyAny>>,
    residual_base: Option<&str>,
    residual_scale: Option<&Bound<'_, PyAny>>,
) -> BindResult<HopperEnv> {
    let (opts, base) = build(
        action_mode,
        env_version,
        lost_hop_cost,
        residual_base,
        residual_scale,
    )?;
    let scenario = parse_scenario(scenario_json)?;
    Ok(HopperEnv::with_options(scenario, opts, base)?)
}

/// The options and the base policy (None outside the residual mode; a named base is
/// checked in every mode so that a typo never passes silently).
pub fn build(
    action_mode: &str,
    env_version: u32,
    lost_hop_cost: Option<&Bound<'_, PyAny>>,
    residual_base: Option<&str>,
    residual_scale: Option<&Bound<'_, PyAny>>,
) -> BindResult<(EnvOptions, Option<Box<dyn BasePolicy>>)> {
    let mode = parse_mode(action_mode)?;
    let mut opts = EnvOptions::new(parse_version(env_version)?, mode);
    if let Some(v) = lost_hop_cost.filter(|v| !v.is_none()) {
        opts.lost_hop_cost = extract_float(v, "lost_hop_cost")?;
    }
    if let Some(v) = residual_scale.filter(|v| !v.is_none()) {
        opts.residual_scale = extract_float(v, "residual_scale")?;
    }
    opts.validate()?;
    let base = baselines::residual_base(residual_base.unwrap_or(DEFAULT_RESIDUAL_BASE))?;
    Ok((opts, (mode == ActionMode::Residual).then_some(base)))
}
