//! `Policy`: the baseline height controllers, and the oracle on an `Env`.

use std::sync::Mutex;

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use hopper_env::observation::{Observation, OBS_DIM};

use crate::conversions::{extract_count, extract_float};
use crate::env::Env;
use crate::error::{BindError, BindResult};

/// A baseline height controller acting on the observation (see `baselines`).
#[pyclass(module = "hopper_env._core", name = "Policy")]
pub struct Policy {
    // A Mutex makes the `Send` policy shareable, as pyo3 requires of a class.
    inner: Mutex<Box<dyn baselines::Policy>>,
    name: String,
}

impl Policy {
    fn lock(&self) -> BindResult<std::sync::MutexGuard<'_, Box<dyn baselines::Policy>>> {
        self.inner
            .lock()
            .map_err(|_| BindError::Poisoned { what: "policy" })
    }
}

#[pymethods]
impl Policy {
    /// `plant_json`: plant parameter overrides the model is told (a JSON object with
    /// keys of the scenario's `overrides.plant`); the nominal plant without it.
    #[new]
    #[pyo3(signature = (name, setting = None, plant_json = None))]
    fn new(
        name: &str,
        setting: Option<&Bound<'_, PyAny>>,
        plant_json: Option<&str>,
    ) -> BindResult<Self> {
        let setting = match setting {
            Some(s) if !s.is_none() => Some(extract_float(s, "setting")?),
            _ => None,
        };
        if plant_json.is_some()
            && baselines::NAMES.contains(&name)
            && !baselines::is_model_baseline(name)
        {
            return Err(BindError::Type(format!(
                "only the model baselines take plant parameters, not '{name}'"
            )));
        }
        let plant = match plant_json {
            Some(text) => plant_from_json(text)?,
            None => hopper_env::PlantParams::default(),
        };
        let inner: Box<dyn baselines::Policy> = match (name, setting) {
            (baselines::Fixed::NAME, Some(s)) => Box::new(baselines::Fixed::checked(
                s,
                hopper_env::L_SET_MIN,
                plant.l_max,
            )?),
            (_, Some(_)) => {
                return Err(BindError::Type(format!(
                    "only 'fixed' takes a setting, not '{name}'"
                )))
            }
            _ => baselines::make(name, &plant)?,
        };
        Ok(Self {
            inner: Mutex::new(inner),
            name: name.to_string(),
        })
    }

    /// The leg setting (m) for a float64 observation of length OBS_DIM.
    fn act(&self, obs: PyReadonlyArray1<'_, f64>) -> BindResult<f64> {
        let v = obs.as_slice().map_err(PyErr::from)?;
        let o = Observation::from_slice(v).ok_or_else(|| {
            BindError::Value(format!(
                "observation must have {OBS_DIM} entries, got {}",
                v.len()
            ))
        })?;
        Ok(self.lock()?.act(&o))
    }

    fn reset(&self) -> BindResult<()> {
        self.lock()?.reset();
        Ok(())
    }

    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("Policy({:?})", self.name)
    }
}

/// The plant of a JSON object of plant overrides, validated by the core.
pub fn plant_from_json(text: &str) -> BindResult<hopper_env::PlantParams> {
    let over: serde_json::Map<String, serde_json::Value> = serde_json::from_str(text)
        .map_err(|e| BindError::Value(format!("plant overrides must be a JSON object: {e}")))?;
    Ok(hopper_env::scenario::plant_with_overrides(&over)?)
}

/// Names of the baselines: the observation policies, then the oracles.
#[pyfunction]
pub fn baseline_names() -> Vec<&'static str> {
    let mut v = baselines::NAMES.to_vec();
    v.push(baselines::ORACLE_NAME);
    v.push(baselines::ORACLE_LOOKAHEAD_NAME);
    v
}

/// The deprecated baseline names with the names they stand for (docs/baselines.md,
/// Renamed readings); not in `baseline_names`.
#[pyfunction]
pub fn baseline_aliases() -> Vec<(&'static str, &'static str)> {
    baselines::DEPRECATED_ALIASES.to_vec()
}

/// Names of the baselines built on the paper's models (they take plant overrides).
#[pyfunction]
pub fn model_baseline_names() -> Vec<&'static str> {
    baselines::NAMES
        .iter()
        .copied()
        .filter(|n| baselines::is_model_baseline(n))
        .collect()
}

/// The oracle's setting (m) for the environment's coming hop, to `tol` m in height.
#[pyfunction]
pub fn oracle_setting(
    py: Python<'_>,
    env: &Bound<'_, Env>,
    tol: &Bound<'_, PyAny>,
) -> BindResult<f64> {
    let tol = check_tol(tol)?;
    let cell = env.get().lock()?;
    let inner = &cell.inner;
    Ok(py.detach(|| baselines::try_oracle_setting(inner, tol))?)
}

/// The lookahead oracle's setting (m) for the environment's coming hop: the candidate
/// cheapest over `horizon` hops, greedy searches to `tol` m (docs/baselines.md,
/// oracle_lookahead); with `held_target` the horizon knows only the coming hop's
/// target, taken to hold.
#[pyfunction]
#[pyo3(signature = (env, tol, horizon, held_target = false))]
pub fn oracle_lookahead_setting(
    py: Python<'_>,
    env: &Bound<'_, Env>,
    tol: &Bound<'_, PyAny>,
    horizon: &Bound<'_, PyAny>,
    held_target: bool,
) -> BindResult<f64> {
    let tol = check_tol(tol)?;
    let horizon = extract_count(
        horizon,
        "horizon",
        1,
        baselines::lookahead::LOOKAHEAD_MAX_HORIZON,
    )?;
    let cell = env.get().lock()?;
    let inner = &cell.inner;
    let preview = if held_target {
        baselines::Preview::HeldTarget
    } else {
        baselines::Preview::Targets
    };
    Ok(py.detach(|| baselines::try_oracle_lookahead_setting_with(inner, tol, horizon, preview))?)
}

/// An oracle's height tolerance: a positive number of metres.
pub fn check_tol(tol: &Bound<'_, PyAny>) -> BindResult<f64> {
    let tol = extract_float(tol, "tol")?;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(BindError::Value(format!(
            "tol must be a positive number of metres, got {tol}"
        )));
    }
    Ok(tol)
}
