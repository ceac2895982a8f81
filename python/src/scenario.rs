//! Scenario functions: the shipped scenarios, files, validation and the provenance hash.

use pyo3::prelude::*;

use hopper_env::Scenario;

use crate::error::BindResult;

pub fn parse_scenario(scenario_json: &str) -> BindResult<Scenario> {
    Ok(Scenario::from_json(scenario_json)?)
}

/// Names of the scenarios shipped in configs/.
#[pyfunction]
pub fn builtin_scenario_names() -> Vec<&'static str> {
    Scenario::builtin_names()
}

/// A shipped scenario as JSON.
#[pyfunction]
pub fn builtin_scenario(name: &str) -> BindResult<String> {
    Ok(Scenario::builtin(name)?.to_json())
}

/// A scenario file, parsed and validated, as JSON.
#[pyfunction]
pub fn scenario_from_file(path: std::path::PathBuf) -> BindResult<String> {
    Ok(Scenario::from_file(&path)?.to_json())
}

/// Parses and validates scenario JSON (including its overrides); returns it normalised.
#[pyfunction]
pub fn validate_scenario(scenario_json: &str) -> BindResult<String> {
    let sc = parse_scenario(scenario_json)?;
    sc.sim_config()?;
    Ok(sc.to_json())
}

/// FNV-1a hash of the canonical scenario JSON (for result provenance).
#[pyfunction]
pub fn scenario_hash(scenario_json: &str) -> BindResult<String> {
    Ok(parse_scenario(scenario_json)?.hash())
}
