//! `hopper_env._core`: the Python binding of the `hopper_env` crate.
//!
//! Thin wrappers only, one module a class: every method converts its arguments
//! (`conversions`), calls the core and converts the result. Every error goes through
//! one converter (`error`): core and baseline errors become `HopperEnvError` (a
//! `ValueError`). Simulation calls release the GIL, and the vector environment steps
//! its sub-environments on scoped threads. Inputs that the core would index with
//! (state snapshots, sub-environment indices, action arrays) are validated here so that
//! no panic can reach Python. The layout tables are the core's, exported as they are.
#![forbid(unsafe_code)]

mod conversions;
mod env;
mod env3d;
mod error;
mod options;
mod policy;
mod scenario;
mod stability;
mod vec_env;
mod vec_env3d;

use pyo3::prelude::*;
use pyo3::types::PyTuple;

use hopper_env::dynamics::{STATE_DIM, STATE_NAMES};
use hopper_env::info::{InfoKind, INFO_FIELDS};
use hopper_env::observation::{OBS_DIM, OBS_HIGH, OBS_LOW, OBS_NAMES, OBS_UNITS};
use hopper_env::plant3d::dynamics::STATE3D_NAMES;
use hopper_env::plant3d::{OBS3D_DIM, OBS3D_FIELDS};
use hopper_env::sim::{FailureReason, Phase, PATH_COLUMNS};

/// The core's layout tables, as tuples of the module.
fn add_tables(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PLANT_VERSION", hopper_env::PLANT_VERSION)?;
    m.add(
        "NORMALIZED_CENTRE_V1",
        hopper_env::action::NORMALIZED_CENTRE_V1,
    )?;
    m.add(
        "NORMALIZED_SCALE_BELOW_V1",
        hopper_env::action::NORMALIZED_SCALE_BELOW_V1,
    )?;
    m.add(
        "NORMALIZED_SCALE_ABOVE_V1",
        hopper_env::action::NORMALIZED_SCALE_ABOVE_V1,
    )?;
    m.add(
        "DEFAULT_RESIDUAL_SCALE",
        hopper_env::action::DEFAULT_RESIDUAL_SCALE,
    )?;
    m.add("DEFAULT_RESIDUAL_BASE", options::DEFAULT_RESIDUAL_BASE)?;
    m.add(
        "DEFAULT_LOST_HOP_COST_V1",
        hopper_env::options::DEFAULT_LOST_HOP_COST_V1,
    )?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_NAMES", PyTuple::new(py, OBS_NAMES)?)?;
    m.add("OBS_UNITS", PyTuple::new(py, OBS_UNITS)?)?;
    m.add("OBS_LOW", PyTuple::new(py, OBS_LOW)?)?;
    m.add("OBS_HIGH", PyTuple::new(py, OBS_HIGH)?)?;
    m.add("OBS3D_DIM", OBS3D_DIM)?;
    m.add(
        "OBS3D_NAMES",
        PyTuple::new(py, OBS3D_FIELDS.map(|f| f.name))?,
    )?;
    m.add(
        "OBS3D_UNITS",
        PyTuple::new(py, OBS3D_FIELDS.map(|f| f.unit))?,
    )?;
    m.add("OBS3D_LOW", PyTuple::new(py, OBS3D_FIELDS.map(|f| f.low))?)?;
    m.add(
        "OBS3D_HIGH",
        PyTuple::new(py, OBS3D_FIELDS.map(|f| f.high))?,
    )?;
    m.add("STATE3D_NAMES", PyTuple::new(py, STATE3D_NAMES)?)?;
    m.add("STATE_DIM", STATE_DIM)?;
    m.add("STATE_NAMES", PyTuple::new(py, STATE_NAMES)?)?;
    m.add("PATH_COLUMNS", PyTuple::new(py, PATH_COLUMNS)?)?;
    m.add(
        "PHASE_NAMES",
        PyTuple::new(py, Phase::ALL.map(Phase::name))?,
    )?;
    m.add("INFO_KEYS", PyTuple::new(py, INFO_FIELDS.map(|f| f.name))?)?;
    let flags: Vec<&str> = INFO_FIELDS
        .iter()
        .filter(|f| f.kind == InfoKind::Flag)
        .map(|f| f.name)
        .collect();
    m.add("INFO_BOOL_KEYS", PyTuple::new(py, flags)?)?;
    let counts: Vec<&str> = INFO_FIELDS
        .iter()
        .filter(|f| f.kind == InfoKind::Count)
        .map(|f| f.name)
        .collect();
    m.add("INFO_INT_KEYS", PyTuple::new(py, counts)?)?;
    m.add("INFO_UNITS", PyTuple::new(py, INFO_FIELDS.map(|f| f.unit))?)?;
    m.add(
        "FAILURE_REASONS",
        PyTuple::new(py, FailureReason::ALL.map(|r| r.as_str()))?,
    )?;
    Ok(())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The commit this build was made from (build.rs), None outside a checkout.
    let commit = env!("HOPPER_BUILD_COMMIT");
    m.add("BUILD_COMMIT", (!commit.is_empty()).then_some(commit))?;
    m.add("HopperEnvError", py.get_type::<error::HopperEnvError>())?;
    m.add_class::<env::Env>()?;
    m.add_class::<env3d::Env3d>()?;
    m.add_function(wrap_pyfunction!(env3d::oracle_setting_3d, m)?)?;
    m.add_class::<vec_env::VecEnv>()?;
    m.add_class::<vec_env3d::VecEnv3d>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(policy::baseline_names, m)?)?;
    m.add_function(wrap_pyfunction!(policy::baseline_aliases, m)?)?;
    m.add_function(wrap_pyfunction!(policy::model_baseline_names, m)?)?;
    m.add_function(wrap_pyfunction!(policy::oracle_setting, m)?)?;
    m.add_function(wrap_pyfunction!(policy::oracle_lookahead_setting, m)?)?;
    m.add("LOOKAHEAD_HORIZON", baselines::LOOKAHEAD_HORIZON)?;
    m.add(
        "LOOKAHEAD_MAX_HORIZON",
        baselines::lookahead::LOOKAHEAD_MAX_HORIZON,
    )?;
    m.add_function(wrap_pyfunction!(stability::return_map, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::builtin_scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenario_from_file, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenario_hash, m)?)?;
    add_tables(m)
}
