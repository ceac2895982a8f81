//! `VecEnv`: N hopper environments stepped together in Rust.

use std::sync::{Mutex, MutexGuard};

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hopper_env::env::HopperEnv;
use hopper_env::vec_env::{Slot, VecHopperEnv, MAX_ENVS};

use crate::conversions::{
    extract_count, extract_index, extract_seed, info_arrays, mode_name, obs_array, obs_matrix,
    path_array, state_array, targets_array,
};
use crate::error::{exclusive, BindError, BindResult};
use crate::options::{self, version_number};

/// N hopper environments stepped together in Rust, with next-step autoreset.
#[pyclass(module = "hopper_env._core", name = "VecEnv", frozen)]
pub struct VecEnv {
    // Behind a mutex so that a second thread gets a clear error, not "Already borrowed".
    cell: Mutex<VecHopperEnv>,
}

impl VecEnv {
    fn lock(&self) -> BindResult<MutexGuard<'_, VecHopperEnv>> {
        exclusive(
            &self.cell,
            "vector environment",
            "use one vector environment per thread (its step already runs the \
             sub-environments on num_threads threads)",
        )
    }
}

/// The sub-environment `index` (any Python int; out of range is an `IndexError`).
fn slot<'a>(inner: &'a VecHopperEnv, index: &Bound<'_, PyAny>) -> BindResult<&'a Slot> {
    let i = extract_index(index, inner.len())?;
    inner.slot(i).ok_or_else(|| BindError::Index {
        index: i.to_string(),
        len: inner.len(),
    })
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (scenario_json, num_envs, action_mode = "metres", num_threads = None, record_path = false, env_version = 0, lost_hop_cost = None, residual_base = None, residual_scale = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario_json: &str,
        num_envs: &Bound<'_, PyAny>,
        action_mode: &str,
        num_threads: Option<&Bound<'_, PyAny>>,
        record_path: bool,
        env_version: u32,
        lost_hop_cost: Option<&Bound<'_, PyAny>>,
        residual_base: Option<&str>,
        residual_scale: Option<&Bound<'_, PyAny>>,
    ) -> BindResult<Self> {
        let num_envs = extract_count(num_envs, "num_envs", 1, MAX_ENVS)?;
        let num_threads = match num_threads {
            Some(t) if !t.is_none() => extract_count(t, "num_threads", 0, usize::MAX)?,
            _ => 0,
        };
        let proto = options::env_from_args(
            scenario_json,
            action_mode,
            env_version,
            lost_hop_cost,
            residual_base,
            residual_scale,
        )?;
        let inner = VecHopperEnv::new(&proto, num_envs, num_threads, record_path)?;
        Ok(Self {
            cell: Mutex::new(inner),
        })
    }

    #[getter]
    fn num_envs(&self) -> BindResult<usize> {
        Ok(self.lock()?.len())
    }

    #[getter]
    fn num_threads(&self) -> BindResult<usize> {
        Ok(self.lock()?.threads())
    }

    #[getter]
    fn record_path(&self) -> BindResult<bool> {
        Ok(self.lock()?.record_path())
    }

    /// Resets the sub-environments where `mask` is true (all when None), each with its
    /// seed (None continues its RNG stream); returns the float32 observations of all.
    #[pyo3(signature = (seeds = None, mask = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Option<Vec<Bound<'py, PyAny>>>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> BindResult<Bound<'py, PyArray2<f32>>> {
        let mut inner = self.lock()?;
        let n = inner.len();
        let seeds = match seeds {
            None => vec![None; n],
            Some(v) => v
                .iter()
                .map(|s| extract_seed(Some(s)))
                .collect::<BindResult<Vec<_>>>()?,
        };
        let mask: Vec<bool> = match &mask {
            None => vec![true; n],
            Some(m) => m.as_array().to_vec(),
        };
        inner.reset(&seeds, &mask)?;
        Ok(obs_matrix(py, inner.slots().map(|s| s.env.observation())))
    }

    /// Steps every sub-environment with its action (float64, shape (num_envs,)).
    /// Returns float32 observations (num_envs, OBS_DIM), float64 rewards, bool
    /// terminated and truncated, and info as a dict of arrays with gymnasium's `_key`
    /// masks (false for sub-environments reset in this step).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, f64>,
    ) -> BindResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let acts = actions.as_array().to_vec();
        drop(actions);
        let mut guard = self.lock()?;
        let inner = &mut *guard;
        let outs = py.detach(move || inner.step(&acts).map(|o| o.to_vec()))?;
        let obs = obs_matrix(py, outs.iter().map(|o| o.obs));
        let rewards = PyArray1::from_iter(py, outs.iter().map(|o| o.reward));
        let terminated = PyArray1::from_iter(py, outs.iter().map(|o| o.terminated));
        let truncated = PyArray1::from_iter(py, outs.iter().map(|o| o.truncated));
        let infos: Vec<_> = outs.iter().map(|o| &o.info).collect();
        let valid: Vec<bool> = outs.iter().map(|o| !o.autoreset).collect();
        let info = info_arrays(py, &infos, &valid)?;
        Ok((obs, rewards, terminated, truncated, info))
    }

    /// Current float32 observations of all sub-environments, shape (num_envs, OBS_DIM).
    fn observations<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f32>>> {
        let inner = self.lock()?;
        Ok(obs_matrix(py, inner.slots().map(|s| s.env.observation())))
    }

    /// Sub-environments whose episode ended in the last step (reset on the next one).
    fn pending_reset<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray1<bool>>> {
        let inner = self.lock()?;
        Ok(PyArray1::from_iter(
            py,
            inner.slots().map(|s| s.pending_reset),
        ))
    }

    fn observation<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let inner = self.lock()?;
        Ok(obs_array(py, &slot(&inner, index)?.env.observation()))
    }

    fn true_observation<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let inner = self.lock()?;
        Ok(obs_array(py, &slot(&inner, index)?.env.true_observation()))
    }

    fn sim_state<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let inner = self.lock()?;
        Ok(state_array(py, &slot(&inner, index)?.env.simulator().st.s))
    }

    fn last_path<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let inner = self.lock()?;
        Ok(path_array(py, &slot(&inner, index)?.path))
    }

    fn targets<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let inner = self.lock()?;
        Ok(targets_array(py, &slot(&inner, index)?.env))
    }

    /// Hops done in the current episode of sub-environment `index`.
    fn hop_index(&self, index: &Bound<'_, PyAny>) -> BindResult<u32> {
        let inner = self.lock()?;
        Ok(slot(&inner, index)?.env.hop_index())
    }

    fn action_bounds(&self) -> BindResult<(f64, f64)> {
        Ok(self.lock()?.first().action_bounds())
    }

    #[getter]
    fn max_hops(&self) -> BindResult<u32> {
        Ok(self.lock()?.first().max_hops())
    }

    #[getter]
    fn action_mode(&self) -> BindResult<&'static str> {
        Ok(mode_name(self.lock()?.first().action_mode()))
    }

    #[getter]
    fn env_version(&self) -> BindResult<u32> {
        Ok(version_number(self.lock()?.first().options().version))
    }

    #[getter]
    fn lost_hop_cost(&self) -> BindResult<f64> {
        Ok(self.lock()?.first().options().lost_hop_cost)
    }

    #[getter]
    fn residual_scale(&self) -> BindResult<f64> {
        Ok(self.lock()?.first().options().residual_scale)
    }

    #[getter]
    fn residual_base(&self) -> BindResult<Option<String>> {
        Ok(self.lock()?.first().residual_base().map(str::to_string))
    }

    /// The base policy's setting at sub-environment `index`'s apex, m (0 outside the
    /// residual mode or a running episode).
    fn base_action(&self, index: &Bound<'_, PyAny>) -> BindResult<f64> {
        let inner = self.lock()?;
        Ok(slot(&inner, index)?.env.base_action())
    }

    fn scenario_json(&self) -> BindResult<String> {
        Ok(self.lock()?.first().scenario().to_json())
    }

    fn config_json(&self) -> BindResult<String> {
        Ok(serde_json::to_string(self.lock()?.first().config()).expect("configuration serialises"))
    }

    fn get_state(&self, index: &Bound<'_, PyAny>) -> BindResult<String> {
        let inner = self.lock()?;
        Ok(HopperEnv::state_to_json(
            &slot(&inner, index)?.env.snapshot(),
        ))
    }

    /// Sets one sub-environment's state (a `get_state()` of the same scenario, whose
    /// targets must be the ones that scenario and the snapshot's seed give); a
    /// snapshot of an ended episode is autoreset on the next step.
    fn set_state(&self, index: &Bound<'_, PyAny>, state_json: &str) -> BindResult<()> {
        let mut inner = self.lock()?;
        let i = extract_index(index, inner.len())?;
        let state = HopperEnv::state_from_json(state_json)?;
        Ok(inner.restore(i, &state)?)
    }

    /// The whole vector environment (scenario, action mode, every sub-environment's
    /// state and pending autoreset) as JSON, bit exact; recorded paths are not kept.
    fn to_json(&self) -> BindResult<String> {
        Ok(self.lock()?.to_json())
    }

    #[staticmethod]
    fn from_json(text: &str) -> BindResult<Self> {
        Ok(Self {
            cell: Mutex::new(baselines::vec_env_from_json(text)?),
        })
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> BindResult<(Bound<'py, PyAny>, (String,))> {
        let ctor = py.get_type::<VecEnv>().getattr("from_json")?;
        Ok((ctor, (self.lock()?.to_json(),)))
    }

    fn __repr__(&self) -> BindResult<String> {
        let inner = self.lock()?;
        Ok(format!(
            "VecEnv(scenario={:?}, num_envs={}, action_mode={:?}, num_threads={})",
            inner.first().scenario().name,
            inner.len(),
            mode_name(inner.first().action_mode()),
            inner.threads()
        ))
    }
}
