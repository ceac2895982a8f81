//! `Env`: one hopper environment.

use std::sync::{Mutex, MutexGuard};

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hopper_env::env::HopperEnv;
use hopper_env::sim::PathRecorder;
use hopper_env::vec_env::step_recording;

use crate::conversions::{
    extract_float, extract_seed, info_dict, mode_name, obs32_array, obs_array, path_array,
    state_array, status_name, targets_array,
};
use crate::error::{exclusive, BindResult};
use crate::options::{self, version_number};

/// What one `Env` owns; behind a mutex so that a second thread gets a clear error
/// instead of pyo3's "Already borrowed".
#[derive(Clone)]
pub struct EnvCell {
    pub inner: HopperEnv,
    pub record_path: bool,
    pub path: PathRecorder,
}

/// A single hopper environment (one step = one hop, apex to apex).
#[pyclass(module = "hopper_env._core", name = "Env", frozen)]
pub struct Env {
    cell: Mutex<EnvCell>,
}

impl Env {
    fn from_cell(cell: EnvCell) -> Self {
        Self {
            cell: Mutex::new(cell),
        }
    }

    pub fn lock(&self) -> BindResult<MutexGuard<'_, EnvCell>> {
        exclusive(
            &self.cell,
            "environment",
            "use one environment per thread (env.clone() makes one), or the vector \
             environment (hopper_env.VectorPneumaticHopperEnv), which steps many in parallel",
        )
    }
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (scenario_json, action_mode = "metres", record_path = false, env_version = 0, lost_hop_cost = None, residual_base = None, residual_scale = None))]
    fn new(
        scenario_json: &str,
        action_mode: &str,
        record_path: bool,
        env_version: u32,
        lost_hop_cost: Option<&Bound<'_, PyAny>>,
        residual_base: Option<&str>,
        residual_scale: Option<&Bound<'_, PyAny>>,
    ) -> BindResult<Self> {
        let inner = options::env_from_args(
            scenario_json,
            action_mode,
            env_version,
            lost_hop_cost,
            residual_base,
            residual_scale,
        )?;
        Ok(Self::from_cell(EnvCell {
            inner,
            record_path,
            path: PathRecorder::default(),
        }))
    }

    /// Starts an episode; returns the float64 observation at the first apex.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let seed = extract_seed(seed)?;
        let mut c = self.lock()?;
        let obs = c.inner.reset(seed);
        c.path.points.clear();
        Ok(obs_array(py, &obs))
    }

    /// One hop: `(obs float64, reward, terminated, truncated, info)`.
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
        let c = &mut *guard;
        let inner = &mut c.inner;
        let path = if c.record_path {
            Some(&mut c.path)
        } else {
            None
        };
        let r = py.detach(move || step_recording(inner, action, path))?;
        Ok((
            obs_array(py, &r.obs),
            r.reward,
            r.terminated,
            r.truncated,
            info_dict(py, &r.info)?,
        ))
    }

    /// The current (sensed) observation, float64, unclipped.
    fn observation<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs_array(py, &self.lock()?.inner.observation()))
    }

    /// The current observation as the observation space holds it (clipped, float32).
    fn observation32<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f32>>> {
        Ok(obs32_array(py, &self.lock()?.inner.observation()))
    }

    /// The noise-free observation at the current apex, float64.
    fn true_observation<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs_array(py, &self.lock()?.inner.true_observation()))
    }

    /// Targets (apex height m, speed m/s) of every hop of the episode, shape (hops, 2).
    fn targets<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        Ok(targets_array(py, &self.lock()?.inner))
    }

    /// Action bounds `(low, high)` in the current action mode.
    fn action_bounds(&self) -> BindResult<(f64, f64)> {
        Ok(self.lock()?.inner.action_bounds())
    }

    /// The full simulator state (columns `STATE_NAMES`).
    fn sim_state<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<f64>>> {
        Ok(state_array(py, &self.lock()?.inner.simulator().st.s))
    }

    /// Simulated time, s.
    #[getter]
    fn sim_time(&self) -> BindResult<f64> {
        Ok(self.lock()?.inner.simulator().st.t)
    }

    /// Path of the last hop, shape (points, 12), columns `PATH_COLUMNS`: time, the
    /// state and the phase code (an index into `PHASE_NAMES`) at the start apex, after
    /// every accepted integrator step and at every event (empty unless `record_path`,
    /// and after reset).
    fn last_path<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        Ok(path_array(py, &self.lock()?.path))
    }

    #[getter]
    fn record_path(&self) -> BindResult<bool> {
        Ok(self.lock()?.record_path)
    }

    #[setter]
    fn set_record_path(&self, value: bool) -> BindResult<()> {
        let mut c = self.lock()?;
        c.record_path = value;
        if !value {
            c.path = PathRecorder::default();
        }
        Ok(())
    }

    #[getter]
    fn max_hops(&self) -> BindResult<u32> {
        Ok(self.lock()?.inner.max_hops())
    }

    #[getter]
    fn hop_index(&self) -> BindResult<u32> {
        Ok(self.lock()?.inner.hop_index())
    }

    /// `'not_reset'`, `'running'`, `'terminated'` or `'truncated'`.
    #[getter]
    fn status(&self) -> BindResult<&'static str> {
        Ok(status_name(self.lock()?.inner.status()))
    }

    #[getter]
    fn action_mode(&self) -> BindResult<&'static str> {
        Ok(mode_name(self.lock()?.inner.action_mode()))
    }

    /// 0 or 1 (`hopper_env/PneumaticHopper-v0`, `-v1`).
    #[getter]
    fn env_version(&self) -> BindResult<u32> {
        Ok(version_number(self.lock()?.inner.options().version))
    }

    /// Cost of each hop lost to a failure and cap of a hop's tracking cost, m.
    #[getter]
    fn lost_hop_cost(&self) -> BindResult<f64> {
        Ok(self.lock()?.inner.options().lost_hop_cost)
    }

    /// Metres per unit of a residual action.
    #[getter]
    fn residual_scale(&self) -> BindResult<f64> {
        Ok(self.lock()?.inner.options().residual_scale)
    }

    /// The residual mode's base policy (None in the other modes).
    #[getter]
    fn residual_base(&self) -> BindResult<Option<String>> {
        Ok(self.lock()?.inner.residual_base().map(str::to_string))
    }

    /// The base policy's setting at the current apex, m (0 outside the residual mode
    /// or a running episode).
    #[getter]
    fn base_action(&self) -> BindResult<f64> {
        Ok(self.lock()?.inner.base_action())
    }

    #[getter]
    fn scenario_name(&self) -> BindResult<String> {
        Ok(self.lock()?.inner.scenario().name.clone())
    }

    /// The scenario as JSON.
    fn scenario_json(&self) -> BindResult<String> {
        Ok(self.lock()?.inner.scenario().to_json())
    }

    /// The simulator configuration (plant, control, integrator) with overrides applied.
    fn config_json(&self) -> BindResult<String> {
        Ok(serde_json::to_string(self.lock()?.inner.config()).expect("configuration serialises"))
    }

    /// The mutable state as JSON (simulator, RNG, targets, counters).
    fn get_state(&self) -> BindResult<String> {
        Ok(HopperEnv::state_to_json(&self.lock()?.inner.snapshot()))
    }

    /// Continues from a `get_state()` of an environment of the same scenario, whose
    /// targets must be the ones that scenario and the snapshot's seed give.
    fn set_state(&self, state_json: &str) -> BindResult<()> {
        let state = HopperEnv::state_from_json(state_json)?;
        let mut c = self.lock()?;
        c.inner.restore(&state)?;
        c.path.points.clear();
        Ok(())
    }

    /// The whole environment (scenario, action mode, state) as JSON, bit exact.
    fn to_json(&self) -> BindResult<String> {
        Ok(self.lock()?.inner.to_json())
    }

    #[staticmethod]
    #[pyo3(signature = (text, record_path = false))]
    fn from_json(text: &str, record_path: bool) -> BindResult<Self> {
        let inner = baselines::env_from_json(text)?;
        Ok(Self::from_cell(EnvCell {
            inner,
            record_path,
            path: PathRecorder::default(),
        }))
    }

    /// An independent copy (same scenario, state and RNG), e.g. for look-ahead search.
    fn clone(&self) -> BindResult<Self> {
        Ok(Self::from_cell(self.lock()?.clone()))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> BindResult<(Bound<'py, PyAny>, (String, bool))> {
        let ctor = py.get_type::<Env>().getattr("from_json")?;
        let c = self.lock()?;
        Ok((ctor, (c.inner.to_json(), c.record_path)))
    }

    fn __repr__(&self) -> BindResult<String> {
        let c = self.lock()?;
        Ok(format!(
            "Env(scenario={:?}, action_mode={:?}, status={:?}, hop={}/{})",
            c.inner.scenario().name,
            mode_name(c.inner.action_mode()),
            status_name(c.inner.status()),
            c.inner.hop_index(),
            c.inner.max_hops()
        ))
    }
}
