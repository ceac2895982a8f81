//! `return_map`: the apex-to-apex return map of a baseline (see `baselines::stability`).

use pyo3::prelude::*;

use baselines::stability::{ReturnMapOptions, STATE_NAMES};

use crate::conversions::extract_float;
use crate::error::{BindError, BindResult};
use crate::policy::plant_from_json;
use crate::scenario::parse_scenario;

/// The return map's state names, fixed point, setting, Jacobian (rows), eigenvalues
/// `(re, im)` largest modulus first, residual and Newton iterations.
type ReturnMapTuple = (
    Vec<&'static str>,
    (f64, f64),
    f64,
    Vec<Vec<f64>>,
    Vec<(f64, f64)>,
    f64,
    u32,
);

/// The return map of the baseline `policy` (its model told `plant_json`, plant
/// overrides as JSON, or the nominal plant) hopping vertically at `target` m on the
/// plant of `scenario_json`.
#[pyfunction]
#[pyo3(signature = (policy, target, scenario_json, plant_json = None, step = None, settle_hops = None))]
pub fn return_map(
    py: Python<'_>,
    policy: &str,
    target: &Bound<'_, PyAny>,
    scenario_json: &str,
    plant_json: Option<&str>,
    step: Option<&Bound<'_, PyAny>>,
    settle_hops: Option<u32>,
) -> BindResult<ReturnMapTuple> {
    let target = extract_float(target, "target")?;
    let sc = parse_scenario(scenario_json)?;
    let plant = match plant_json {
        Some(text) => plant_from_json(text)?,
        None => hopper_env::PlantParams::default(),
    };
    let mut pol = baselines::make(policy, &plant)?;
    let mut opts = ReturnMapOptions::default();
    if let Some(s) = step {
        opts.step = extract_float(s, "step")?;
    }
    if let Some(n) = settle_hops {
        opts.settle_hops = n;
    }
    let m = py
        .detach(|| baselines::stability::return_map(pol.as_mut(), target, &sc, &opts))
        .map_err(|e| BindError::Value(e.to_string()))?;
    let j = &m.jacobian;
    Ok((
        STATE_NAMES.to_vec(),
        (m.fixed_point[0], m.fixed_point[1]),
        m.setting,
        vec![vec![j[(0, 0)], j[(0, 1)]], vec![j[(1, 0)], j[(1, 1)]]],
        m.eigenvalues.to_vec(),
        m.residual,
        m.iterations,
    ))
}
