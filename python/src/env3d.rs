//! `Env3d`: one environment on the 3-D plant (docs/environment3d.md).

use std::sync::{Mutex, MutexGuard};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hopper_env::env::EnvVersion;
use hopper_env::plant3d::{HopperEnv3d, Observation3d};

use crate::conversions::{extract_float, extract_seed, info_dict, mode_name, status_name};
use crate::error::{exclusive, BindResult};
use crate::options;
use crate::scenario::parse_scenario;

/// A single environment on the 3-D plant (one step = one hop, apex to apex).
#[pyclass(module = "hopper_env._core", name = "Env3d", frozen)]
pub struct Env3d {
    cell: Mutex<HopperEnv3d>,
}

fn obs<'py>(py: Python<'py>, o: &Observation3d) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &o.to_array())
}

fn obs32<'py>(py: Python<'py>, o: &Observation3d) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, &o.to_f32())
}

impl Env3d {
    fn from_inner(inner: HopperEnv3d) -> Self {
        Self {
            cell: Mutex::new(inner),
        }
    }

    pub fn lock(&self) -> BindResult<MutexGuard<'_, HopperEnv3d>> {
        exclusive(
            &self.cell,
            "environment",
            "use one environment per thread (env.clone() makes one)",
        )
    }
}

#[pymethods]
impl Env3d {
    #[new]
    #[pyo3(signature = (scenario_json, action_mode = "metres", lost_hop_cost = None, residual_base = None, residual_scale = None))]
    fn new(
        scenario_json: &str,
        action_mode: &str,
        lost_hop_cost: Option<&Bound<'_, PyAny>>,
        residual_base: Option<&str>,
        residual_scale: Option<&Bound<'_, PyAny>>,
    ) -> BindResult<Self> {
        let (opts, base) =
            options::build(action_mode, 1, lost_hop_cost, residual_base, residual_scale)?;
        debug_assert_eq!(opts.version, EnvVersion::V1);
        let scenario = parse_scenario(scenario_json)?;
        Ok(Self::from_inner(HopperEnv3d::new(scenario, opts, base)?))
    }

    /// Starts an episode; returns the float64 observation at the first apex.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let seed = extract_seed(seed)?;
        Ok(obs(py, &self.lock()?.reset(seed)))
    }

    /// One hop: `(obs float64, reward, terminated, truncated, info)`; the info holds
    /// the planar keys (read in the hop's commanded frame) and `lateral_speed`, `push`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> BindResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let action = extract_float(action, "action")?;
        let mut guard = self.lock()?;
        let inner = &mut *guard;
        let r = py.detach(move || inner.step(action))?;
        let info = info_dict(py, &r.info)?;
        info.set_item("lateral_speed", r.lateral_speed)?;
        info.set_item("push", r.push)?;
        Ok((obs(py, &r.obs), r.reward, r.terminated, r.truncated, info))
    }

    /// The current (sensed) observation, float64, unclipped.
    fn observation<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs(py, &self.lock()?.observation()))
    }

    /// The current observation as the observation space holds it (clipped, float32).
    fn observation32<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f32>>> {
        Ok(obs32(py, &self.lock()?.observation()))
    }

    /// The noise-free observation at the current apex, float64.
    fn true_observation<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs(py, &self.lock()?.true_observation()))
    }

    /// Targets of every hop: apex height m, commanded speed m/s, heading rad; shape
    /// (hops, 3).
    fn targets<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let c = self.lock()?;
        let t = c.targets();
        let flat: Vec<f64> = t.iter().flat_map(|x| [x.y_d, x.v_d, x.heading]).collect();
        Ok(Array2::from_shape_vec((t.len(), 3), flat)
            .expect("targets shape matches its data")
            .into_pyarray(py))
    }

    /// Action bounds `(low, high)` in the current action mode.
    fn action_bounds(&self) -> BindResult<(f64, f64)> {
        Ok(self.lock()?.action_bounds())
    }

    /// The simulator state (columns `STATE3D_NAMES`).
    fn sim_state<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            self.lock()?.simulator().st.s.as_slice(),
        ))
    }

    /// Simulated time, s.
    #[getter]
    fn sim_time(&self) -> BindResult<f64> {
        Ok(self.lock()?.simulator().st.t)
    }

    #[getter]
    fn max_hops(&self) -> BindResult<u32> {
        Ok(self.lock()?.max_hops())
    }

    #[getter]
    fn hop_index(&self) -> BindResult<u32> {
        Ok(self.lock()?.hop_index())
    }

    /// `'not_reset'`, `'running'`, `'terminated'` or `'truncated'`.
    #[getter]
    fn status(&self) -> BindResult<&'static str> {
        Ok(status_name(self.lock()?.status()))
    }

    #[getter]
    fn action_mode(&self) -> BindResult<&'static str> {
        Ok(mode_name(self.lock()?.options().action_mode))
    }

    /// Always 1 (`hopper_env/PneumaticHopper3D-v1`).
    #[getter]
    fn env_version(&self) -> BindResult<u32> {
        Ok(options::version_number(self.lock()?.options().version))
    }

    #[getter]
    fn lost_hop_cost(&self) -> BindResult<f64> {
        Ok(self.lock()?.options().lost_hop_cost)
    }

    #[getter]
    fn residual_scale(&self) -> BindResult<f64> {
        Ok(self.lock()?.options().residual_scale)
    }

    #[getter]
    fn residual_base(&self) -> BindResult<Option<String>> {
        Ok(self.lock()?.residual_base().map(str::to_string))
    }

    #[getter]
    fn base_action(&self) -> BindResult<f64> {
        Ok(self.lock()?.base_action())
    }

    #[getter]
    fn scenario_name(&self) -> BindResult<String> {
        Ok(self.lock()?.scenario().name.clone())
    }

    /// The scenario as JSON.
    fn scenario_json(&self) -> BindResult<String> {
        Ok(self.lock()?.scenario().to_json())
    }

    /// The 3-D simulator configuration (plant, control, integrator, body).
    fn config_json(&self) -> BindResult<String> {
        Ok(serde_json::to_string(self.lock()?.config()).expect("configuration serialises"))
    }

    /// The mutable state as JSON.
    fn get_state(&self) -> BindResult<String> {
        Ok(HopperEnv3d::state_to_json(&self.lock()?.snapshot()))
    }

    /// Continues from a `get_state()` of an environment of the same scenario, whose
    /// targets must be the ones that scenario and the snapshot's seed give.
    fn set_state(&self, state_json: &str) -> BindResult<()> {
        let state = HopperEnv3d::state_from_json(state_json)?;
        Ok(self.lock()?.restore(&state)?)
    }

    /// The whole environment as JSON, bit exact.
    fn to_json(&self) -> BindResult<String> {
        Ok(self.lock()?.to_json())
    }

    #[staticmethod]
    fn from_json(text: &str) -> BindResult<Self> {
        Ok(Self::from_inner(baselines::env3d_from_json(text)?))
    }

    /// An independent copy (same scenario, state and RNG).
    fn clone(&self) -> BindResult<Self> {
        Ok(Self::from_inner(self.lock()?.clone()))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> BindResult<(Bound<'py, PyAny>, (String,))> {
        let ctor = py.get_type::<Env3d>().getattr("from_json")?;
        Ok((ctor, (self.lock()?.to_json(),)))
    }

    fn __repr__(&self) -> BindResult<String> {
        let c = self.lock()?;
        Ok(format!(
            "Env3d(scenario={:?}, action_mode={:?}, status={:?}, hop={}/{})",
            c.scenario().name,
            mode_name(c.options().action_mode),
            status_name(c.status()),
            c.hop_index(),
            c.max_hops()
        ))
    }
}

/// The oracle's setting (m) for the 3-D environment's coming hop, to `tol` m.
#[pyfunction]
pub fn oracle_setting_3d(
    py: Python<'_>,
    env: &Bound<'_, Env3d>,
    tol: &Bound<'_, PyAny>,
) -> BindResult<f64> {
    let tol = crate::policy::check_tol(tol)?;
    let inner = env.get().lock()?;
    if !matches!(inner.status(), hopper_env::env::Status::Running) {
        return Err(baselines::BaselineError::NotRunning {
            state: status_name(inner.status()).to_string(),
        }
        .into());
    }
    let inner = &*inner;
    Ok(py.detach(|| baselines::oracle_setting_3d(inner, tol)))
}
