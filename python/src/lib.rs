//! `hopper_env._core`: the Python binding of the `hopper_env` crate.
//!
//! Thin wrappers only: every method converts its arguments, calls the core and converts
//! the result. Core errors become `HopperEnvError` (a `ValueError`) in one place,
//! [`to_py_err`]; argument types are checked by pyo3 (a `TypeError`). Simulation calls
//! release the GIL, and the vector environment steps its sub-environments on scoped
//! threads. Inputs that the core would index with (state snapshots, sub-environment
//! indices, action arrays) are validated here so that no panic can reach Python.
#![forbid(unsafe_code)]

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyFixedUnicode, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyTuple};

use hopper_env::dynamics::State;
use hopper_env::env::{ActionMode, HopperEnv, Status, StepInfo};
use hopper_env::observation::{Observation, OBS_DIM, OBS_HIGH, OBS_LOW, OBS_NAMES};
use hopper_env::sim::{FailureReason, PathRecorder, Phase};
use hopper_env::vec_env::{step_recording, Slot, VecHopperEnv};
use hopper_env::{HopperError, Scenario};

create_exception!(
    _core,
    HopperEnvError,
    PyValueError,
    "An error reported by the hopper simulator (bad scenario, parameter, action or state)."
);

/// The one conversion of core errors into Python exceptions.
fn to_py_err(e: HopperError) -> PyErr {
    HopperEnvError::new_err(e.to_string())
}

/// Number of state entries: `[x, y, phi, x_f, y_f, xdot, ydot, phidot, xdot_f, ydot_f]`.
const STATE_DIM: usize = 10;
const STATE_NAMES: [&str; STATE_DIM] = [
    "x", "y", "phi", "x_f", "y_f", "xdot", "ydot", "phidot", "xdot_f", "ydot_f",
];
/// Columns of a recorded path: time, the state, the phase code.
const PATH_COLS: usize = STATE_DIM + 2;
/// Phase names in the order of their codes in the path's last column.
const PHASE_NAMES: [&str; 3] = ["descent", "stance", "ascent"];

fn phase_code(phase: Phase) -> f64 {
    match phase {
        Phase::Descent => 0.0,
        Phase::Stance => 1.0,
        Phase::Ascent => 2.0,
    }
}

/// Entries of `StepInfo::numeric()` that are flags (exported as `bool`).
const BOOL_KEYS: [&str; 2] = ["action_clipped", "unloaded"];
const N_NUMERIC: usize = 28;
/// Width of the fixed-width unicode `failure` array of the vector environment.
const REASON_WIDTH: usize = 16;
const FAILURE_REASONS: [FailureReason; 5] = [
    FailureReason::Fall,
    FailureReason::Slip,
    FailureReason::BottomOut,
    FailureReason::NonFinite,
    FailureReason::Integrator,
];

fn parse_mode(mode: &str) -> PyResult<ActionMode> {
    match mode {
        "metres" | "meters" => Ok(ActionMode::Metres),
        "normalized" | "normalised" => Ok(ActionMode::Normalized),
        _ => Err(PyValueError::new_err(format!(
            "action_mode must be 'metres' or 'normalized', got {mode:?}"
        ))),
    }
}

fn mode_name(mode: ActionMode) -> &'static str {
    match mode {
        ActionMode::Metres => "metres",
        ActionMode::Normalized => "normalized",
    }
}

fn status_name(status: &Status) -> &'static str {
    match status {
        Status::NotReset => "not_reset",
        Status::Running => "running",
        Status::Terminated(_) => "terminated",
        Status::Truncated => "truncated",
    }
}

/// A seed argument: None, or a Python int in [0, 2**64).
fn extract_seed(seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    match seed {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => {
            if !s.is_instance_of::<PyInt>() {
                return Err(PyTypeError::new_err(format!(
                    "seed must be an int or None, got {}",
                    s.get_type().name()?
                )));
            }
            s.extract::<u64>()
                .map(Some)
                .map_err(|_| PyValueError::new_err(format!("seed must be in [0, 2**64), got {s}")))
        }
    }
}

/// The observation as the observation space holds it: clipped to the bounds, float32;
/// a NaN entry (only possible in the state where a `non_finite` failure happened)
/// becomes 0, which every bound admits.
fn obs_f32(o: &Observation) -> [f32; OBS_DIM] {
    let mut out = [0.0f32; OBS_DIM];
    for (i, v) in o.to_array().iter().enumerate() {
        let v = if v.is_nan() { 0.0 } else { *v };
        out[i] = v.clamp(OBS_LOW[i], OBS_HIGH[i]) as f32;
    }
    out
}

fn obs_array<'py>(py: Python<'py>, o: &Observation) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &o.to_array())
}

fn obs32_array<'py>(py: Python<'py>, o: &Observation) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, &obs_f32(o))
}

fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in info.numeric() {
        if BOOL_KEYS.contains(&k) {
            d.set_item(k, v != 0.0)?;
        } else {
            d.set_item(k, v)?;
        }
    }
    d.set_item("failure", info.failure.as_deref())?;
    d.set_item("failure_detail", info.failure_detail.as_deref())?;
    Ok(d)
}

fn path_array<'py>(py: Python<'py>, path: &PathRecorder) -> Bound<'py, PyArray2<f64>> {
    let mut flat = Vec::with_capacity(path.points.len() * PATH_COLS);
    for (t, s, phase) in &path.points {
        flat.push(*t);
        flat.extend(s.iter());
        flat.push(phase_code(*phase));
    }
    Array2::from_shape_vec((path.points.len(), PATH_COLS), flat)
        .expect("path shape matches its data")
        .into_pyarray(py)
}

fn state_array<'py>(py: Python<'py>, s: &State) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, s.as_slice())
}

fn targets_array<'py>(py: Python<'py>, env: &HopperEnv) -> Bound<'py, PyArray2<f64>> {
    let t = env.targets();
    let flat: Vec<f64> = t.iter().flat_map(|(y, v)| [*y, *v]).collect();
    Array2::from_shape_vec((t.len(), 2), flat)
        .expect("targets shape matches its data")
        .into_pyarray(py)
}

fn parse_scenario(scenario_json: &str) -> Result<Scenario, HopperError> {
    Scenario::from_json(scenario_json)
}

fn env_from_json(text: &str) -> Result<HopperEnv, HopperError> {
    HopperEnv::from_json(text)
}

fn set_env_state(env: &mut HopperEnv, text: &str) -> Result<(), HopperError> {
    let state = HopperEnv::state_from_json(text)?;
    env.restore(&state)
}

/// A single hopper environment (one step = one hop, apex to apex).
#[pyclass(module = "hopper_env._core", name = "Env")]
pub struct Env {
    inner: HopperEnv,
    record_path: bool,
    path: PathRecorder,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (scenario_json, action_mode = "metres", record_path = false))]
    fn new(scenario_json: &str, action_mode: &str, record_path: bool) -> PyResult<Self> {
        let mode = parse_mode(action_mode)?;
        let scenario = parse_scenario(scenario_json).map_err(to_py_err)?;
        let inner = HopperEnv::new(scenario, mode).map_err(to_py_err)?;
        Ok(Self {
            inner,
            record_path,
            path: PathRecorder::default(),
        })
    }

    /// Starts an episode; returns the float64 observation at the first apex.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let seed = extract_seed(seed)?;
        let obs = self.inner.reset(seed);
        self.path.points.clear();
        Ok(obs_array(py, &obs))
    }

    /// One hop: `(obs float64, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let inner = &mut self.inner;
        let path = if self.record_path {
            Some(&mut self.path)
        } else {
            None
        };
        let r = py
            .detach(move || step_recording(inner, action, path))
            .map_err(to_py_err)?;
        Ok((
            obs_array(py, &r.obs),
            r.reward,
            r.terminated,
            r.truncated,
            info_dict(py, &r.info)?,
        ))
    }

    /// The current (sensed) observation, float64, unclipped.
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        obs_array(py, &self.inner.observation())
    }

    /// The current observation as the observation space holds it (clipped, float32).
    fn observation32<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        obs32_array(py, &self.inner.observation())
    }

    /// The noise-free observation at the current apex, float64.
    fn true_observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        obs_array(py, &self.inner.true_observation())
    }

    /// Targets (apex height m, speed m/s) of every hop of the episode, shape (hops, 2).
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        targets_array(py, &self.inner)
    }

    /// Action bounds `(low, high)` in the current action mode.
    fn action_bounds(&self) -> (f64, f64) {
        self.inner.action_bounds()
    }

    /// The full simulator state `[x, y, phi, x_f, y_f, xdot, ydot, phidot, xdot_f, ydot_f]`.
    fn sim_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        state_array(py, &self.inner.simulator().st.s)
    }

    /// Simulated time, s.
    #[getter]
    fn sim_time(&self) -> f64 {
        self.inner.simulator().st.t
    }

    /// Path of the last hop, shape (points, 12): time, the state and the phase code (see
    /// `PHASE_NAMES`) at the start apex, after every accepted integrator step and at
    /// every event (empty unless `record_path`, and after reset).
    fn last_path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        path_array(py, &self.path)
    }

    #[getter]
    fn record_path(&self) -> bool {
        self.record_path
    }

    #[setter]
    fn set_record_path(&mut self, value: bool) {
        self.record_path = value;
        if !value {
            self.path = PathRecorder::default();
        }
    }

    #[getter]
    fn max_hops(&self) -> u32 {
        self.inner.max_hops()
    }

    #[getter]
    fn hop_index(&self) -> u32 {
        self.inner.hop_index()
    }

    /// `'not_reset'`, `'running'`, `'terminated'` or `'truncated'`.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status())
    }

    #[getter]
    fn action_mode(&self) -> &'static str {
        mode_name(self.inner.action_mode())
    }

    #[getter]
    fn scenario_name(&self) -> String {
        self.inner.scenario().name.clone()
    }

    /// The scenario as JSON.
    fn scenario_json(&self) -> String {
        self.inner.scenario().to_json()
    }

    /// The simulator configuration (plant, control, integrator) with overrides applied.
    fn config_json(&self) -> String {
        serde_json::to_string(self.inner.config()).expect("configuration serialises")
    }

    /// The mutable state as JSON (simulator, RNG, targets, counters).
    fn get_state(&self) -> String {
        HopperEnv::state_to_json(&self.inner.snapshot())
    }

    /// Continues from a `get_state()` of an environment of the same scenario.
    fn set_state(&mut self, state_json: &str) -> PyResult<()> {
        set_env_state(&mut self.inner, state_json).map_err(to_py_err)?;
        self.path.points.clear();
        Ok(())
    }

    /// The whole environment (scenario, action mode, state) as JSON, bit exact.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    #[staticmethod]
    #[pyo3(signature = (text, record_path = false))]
    fn from_json(text: &str, record_path: bool) -> PyResult<Self> {
        let inner = env_from_json(text).map_err(to_py_err)?;
        Ok(Self {
            inner,
            record_path,
            path: PathRecorder::default(),
        })
    }

    /// An independent copy (same scenario, state and RNG), e.g. for look-ahead search.
    fn clone(&self) -> Self {
        Self {
            inner: self.inner.clone(),
            record_path: self.record_path,
            path: self.path.clone(),
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, bool))> {
        let ctor = py.get_type::<Env>().getattr("from_json")?;
        Ok((ctor, (self.inner.to_json(), self.record_path)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Env(scenario={:?}, action_mode={:?}, status={:?}, hop={}/{})",
            self.inner.scenario().name,
            mode_name(self.inner.action_mode()),
            status_name(self.inner.status()),
            self.inner.hop_index(),
            self.inner.max_hops()
        )
    }
}

fn fixed_unicode(s: &str) -> PyFixedUnicode<REASON_WIDTH> {
    let mut chars = [0u32; REASON_WIDTH];
    for (dst, c) in chars.iter_mut().zip(s.chars()) {
        *dst = c as u32;
    }
    PyFixedUnicode(chars)
}

/// N hopper environments stepped together in Rust, with next-step autoreset.
#[pyclass(module = "hopper_env._core", name = "VecEnv")]
pub struct VecEnv {
    inner: VecHopperEnv,
}

impl VecEnv {
    fn slot(&self, index: usize) -> PyResult<&Slot> {
        self.inner.slots().get(index).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "sub-environment index {index} out of range for {} environments",
                self.inner.len()
            ))
        })
    }

    fn obs_matrix<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&HopperEnv) -> Observation,
    ) -> Bound<'py, PyArray2<f32>> {
        let flat: Vec<f32> = self
            .inner
            .slots()
            .iter()
            .flat_map(|s| obs_f32(&f(&s.env)))
            .collect();
        Array2::from_shape_vec((self.inner.len(), OBS_DIM), flat)
            .expect("observation shape matches its data")
            .into_pyarray(py)
    }
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (scenario_json, num_envs, action_mode = "metres", num_threads = 0, record_path = false))]
    fn new(
        scenario_json: &str,
        num_envs: usize,
        action_mode: &str,
        num_threads: usize,
        record_path: bool,
    ) -> PyResult<Self> {
        let mode = parse_mode(action_mode)?;
        let scenario = parse_scenario(scenario_json).map_err(to_py_err)?;
        let proto = HopperEnv::new(scenario, mode).map_err(to_py_err)?;
        let inner =
            VecHopperEnv::new(&proto, num_envs, num_threads, record_path).map_err(to_py_err)?;
        Ok(Self { inner })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn num_threads(&self) -> usize {
        self.inner.threads()
    }

    #[getter]
    fn record_path(&self) -> bool {
        self.inner.record_path()
    }

    /// Resets the sub-environments where `mask` is true (all when None), each with its
    /// seed (None continues its RNG stream); returns the float32 observations of all.
    #[pyo3(signature = (seeds = None, mask = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.inner.len();
        let seeds = seeds.unwrap_or_else(|| vec![None; n]);
        let mask: Vec<bool> = match &mask {
            None => vec![true; n],
            Some(m) => m.as_array().to_vec(),
        };
        self.inner.reset(&seeds, &mask).map_err(to_py_err)?;
        Ok(self.obs_matrix(py, |e| e.observation()))
    }

    /// Steps every sub-environment with its action (float64, shape (num_envs,)).
    /// Returns float32 observations (num_envs, OBS_DIM), float64 rewards, bool
    /// terminated and truncated, and info as a dict of arrays with gymnasium's `_key`
    /// masks (false for sub-environments reset in this step).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let acts = actions.as_array().to_vec();
        drop(actions);
        let inner = &mut self.inner;
        let outs = py
            .detach(move || inner.step(&acts).map(|o| o.to_vec()))
            .map_err(to_py_err)?;
        let n = outs.len();
        let flat: Vec<f32> = outs.iter().flat_map(|o| obs_f32(&o.obs)).collect();
        let obs = Array2::from_shape_vec((n, OBS_DIM), flat)
            .expect("observation shape matches its data")
            .into_pyarray(py);
        let rewards = PyArray1::from_iter(py, outs.iter().map(|o| o.reward));
        let terminated = PyArray1::from_iter(py, outs.iter().map(|o| o.terminated));
        let truncated = PyArray1::from_iter(py, outs.iter().map(|o| o.truncated));
        let numeric: Vec<[(&str, f64); N_NUMERIC]> =
            outs.iter().map(|o| o.info.numeric()).collect();
        let valid = || PyArray1::from_iter(py, outs.iter().map(|o| !o.autoreset));
        let info = PyDict::new(py);
        for (k, (name, _)) in StepInfo::default().numeric().iter().enumerate() {
            if BOOL_KEYS.contains(name) {
                info.set_item(
                    *name,
                    PyArray1::from_iter(py, numeric.iter().map(|v| v[k].1 != 0.0)),
                )?;
            } else {
                info.set_item(
                    *name,
                    PyArray1::from_iter(py, numeric.iter().map(|v| v[k].1)),
                )?;
            }
            info.set_item(format!("_{name}"), valid())?;
        }
        info.set_item(
            "failure",
            PyArray1::from_iter(
                py,
                outs.iter()
                    .map(|o| fixed_unicode(o.info.failure.as_deref().unwrap_or(""))),
            ),
        )?;
        info.set_item("_failure", valid())?;
        Ok((obs, rewards, terminated, truncated, info))
    }

    /// Current float32 observations of all sub-environments, shape (num_envs, OBS_DIM).
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.obs_matrix(py, |e| e.observation())
    }

    /// Sub-environments whose episode ended in the last step (reset on the next one).
    fn pending_reset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_iter(py, self.inner.slots().iter().map(|s| s.pending_reset))
    }

    fn observation<'py>(
        &self,
        py: Python<'py>,
        index: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs_array(py, &self.slot(index)?.env.observation()))
    }

    fn true_observation<'py>(
        &self,
        py: Python<'py>,
        index: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(obs_array(py, &self.slot(index)?.env.true_observation()))
    }

    fn sim_state<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(state_array(py, &self.slot(index)?.env.simulator().st.s))
    }

    fn last_path<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(path_array(py, &self.slot(index)?.path))
    }

    fn targets<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(targets_array(py, &self.slot(index)?.env))
    }

    /// Hops done in the current episode of sub-environment `index`.
    fn hop_index(&self, index: usize) -> PyResult<u32> {
        Ok(self.slot(index)?.env.hop_index())
    }

    fn action_bounds(&self) -> (f64, f64) {
        self.inner.first().action_bounds()
    }

    #[getter]
    fn max_hops(&self) -> u32 {
        self.inner.first().max_hops()
    }

    #[getter]
    fn action_mode(&self) -> &'static str {
        mode_name(self.inner.first().action_mode())
    }

    fn scenario_json(&self) -> String {
        self.inner.first().scenario().to_json()
    }

    fn config_json(&self) -> String {
        serde_json::to_string(self.inner.first().config()).expect("configuration serialises")
    }

    fn get_state(&self, index: usize) -> PyResult<String> {
        Ok(HopperEnv::state_to_json(&self.slot(index)?.env.snapshot()))
    }

    /// Sets one sub-environment's state (a `get_state()` of the same scenario); a
    /// snapshot of an ended episode is autoreset on the next step.
    fn set_state(&mut self, index: usize, state_json: &str) -> PyResult<()> {
        self.slot(index)?;
        let state = HopperEnv::state_from_json(state_json).map_err(to_py_err)?;
        self.inner.restore(index, &state).map_err(to_py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "VecEnv(scenario={:?}, num_envs={}, action_mode={:?}, num_threads={})",
            self.inner.first().scenario().name,
            self.inner.len(),
            mode_name(self.inner.first().action_mode()),
            self.inner.threads()
        )
    }
}

/// Names of the scenarios shipped in configs/.
#[pyfunction]
fn builtin_scenario_names() -> Vec<&'static str> {
    Scenario::builtin_names()
}

/// A shipped scenario as JSON.
#[pyfunction]
fn builtin_scenario(name: &str) -> PyResult<String> {
    Scenario::builtin(name)
        .map(|s| s.to_json())
        .map_err(to_py_err)
}

/// A scenario file, parsed and validated, as JSON.
#[pyfunction]
fn scenario_from_file(path: std::path::PathBuf) -> PyResult<String> {
    Scenario::from_file(&path)
        .map(|s| s.to_json())
        .map_err(to_py_err)
}

/// Parses and validates scenario JSON (including its overrides); returns it normalised.
#[pyfunction]
fn validate_scenario(scenario_json: &str) -> PyResult<String> {
    let sc = parse_scenario(scenario_json).map_err(to_py_err)?;
    sc.sim_config().map_err(to_py_err)?;
    Ok(sc.to_json())
}

/// FNV-1a hash of the canonical scenario JSON (for result provenance).
#[pyfunction]
fn scenario_hash(scenario_json: &str) -> PyResult<String> {
    parse_scenario(scenario_json)
        .map(|s| s.hash())
        .map_err(to_py_err)
}

/// A baseline height controller acting on the observation (see `baselines`).
#[pyclass(module = "hopper_env._core", name = "Policy")]
pub struct Policy {
    // A Mutex makes the `Send` policy shareable, as pyo3 requires of a class.
    inner: std::sync::Mutex<Box<dyn baselines::Policy>>,
    name: String,
}

#[pymethods]
impl Policy {
    #[new]
    #[pyo3(signature = (name, setting = None))]
    fn new(name: &str, setting: Option<f64>) -> PyResult<Self> {
        let plant = hopper_env::PlantParams::default();
        let inner: Box<dyn baselines::Policy> = match (name, setting) {
            (baselines::Fixed::NAME, Some(s)) => Box::new(
                baselines::Fixed::checked(s, 0.15, plant.l_max)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?,
            ),
            (_, Some(_)) => {
                return Err(PyTypeError::new_err(format!(
                    "only 'fixed' takes a setting, not '{name}'"
                )))
            }
            _ => baselines::make(name, &plant).map_err(|e| PyValueError::new_err(e.to_string()))?,
        };
        Ok(Self {
            inner: std::sync::Mutex::new(inner),
            name: name.to_string(),
        })
    }

    /// The leg setting (m) for a float64 observation of length OBS_DIM.
    fn act(&self, obs: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let v = obs.as_slice()?;
        let o = Observation::from_slice(v).ok_or_else(|| {
            PyValueError::new_err(format!(
                "observation must have {OBS_DIM} entries, got {}",
                v.len()
            ))
        })?;
        Ok(self
            .inner
            .lock()
            .map_err(|_| PyValueError::new_err("policy poisoned"))?
            .act(&o))
    }

    fn reset(&self) -> PyResult<()> {
        self.inner
            .lock()
            .map_err(|_| PyValueError::new_err("policy poisoned"))?
            .reset();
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

/// Names of the baselines: the observation policies, then "oracle".
#[pyfunction]
fn baseline_names() -> Vec<&'static str> {
    let mut v = baselines::NAMES.to_vec();
    v.push(baselines::ORACLE_NAME);
    v
}

/// The oracle's setting (m) for the environment's coming hop, to `tol` m in height.
#[pyfunction]
fn oracle_setting(py: Python<'_>, env: PyRef<'_, Env>, tol: f64) -> PyResult<f64> {
    if !(tol.is_finite() && tol > 0.0) {
        return Err(PyValueError::new_err(format!(
            "tol must be a positive number of metres, got {tol}"
        )));
    }
    let inner = &env.inner;
    Ok(py.detach(|| baselines::oracle_setting(inner, tol)))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HopperEnvError", py.get_type::<HopperEnvError>())?;
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(baseline_names, m)?)?;
    m.add_function(wrap_pyfunction!(oracle_setting, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_from_file, m)?)?;
    m.add_function(wrap_pyfunction!(validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_hash, m)?)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_NAMES", PyTuple::new(py, OBS_NAMES)?)?;
    m.add("OBS_LOW", PyTuple::new(py, OBS_LOW)?)?;
    m.add("OBS_HIGH", PyTuple::new(py, OBS_HIGH)?)?;
    m.add("STATE_DIM", STATE_DIM)?;
    m.add("STATE_NAMES", PyTuple::new(py, STATE_NAMES)?)?;
    m.add("PHASE_NAMES", PyTuple::new(py, PHASE_NAMES)?)?;
    let numeric = StepInfo::default().numeric();
    let mut keys: Vec<&str> = numeric.iter().map(|(k, _)| *k).collect();
    keys.extend(["failure", "failure_detail"]);
    m.add("INFO_KEYS", PyTuple::new(py, keys)?)?;
    m.add("INFO_BOOL_KEYS", PyTuple::new(py, BOOL_KEYS)?)?;
    m.add(
        "FAILURE_REASONS",
        PyTuple::new(py, FAILURE_REASONS.map(|r| r.as_str()))?,
    )?;
    Ok(())
}
