//! Conversions between Python values and the core's types: arguments in (modes, seeds,
//! numbers, counts, indices), numpy arrays and dicts out.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyFixedUnicode};
use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};

use hopper_env::dynamics::State;
use hopper_env::env::{ActionMode, HopperEnv, Status, StepInfo};
use hopper_env::info::{InfoKind, INFO_FIELDS};
use hopper_env::observation::{Observation, OBS_DIM};
use hopper_env::sim::{PathRecorder, PATH_DIM};

use crate::error::{BindError, BindResult};

/// Width of the fixed-width unicode `failure` array of the vector environment.
pub const REASON_WIDTH: usize = 16;

// Every failure reason fits the fixed-width array.
const _: () = {
    let mut i = 0;
    while i < hopper_env::sim::FailureReason::ALL.len() {
        assert!(hopper_env::sim::FailureReason::ALL[i].as_str().len() <= REASON_WIDTH);
        i += 1;
    }
};

pub fn parse_mode(mode: &str) -> BindResult<ActionMode> {
    match mode {
        "metres" | "meters" => Ok(ActionMode::Metres),
        "normalized" | "normalised" => Ok(ActionMode::Normalized),
        "residual" => Ok(ActionMode::Residual),
        _ => Err(BindError::Value(format!(
            "action_mode must be 'metres', 'normalized' or 'residual', got {mode:?}"
        ))),
    }
}

pub fn mode_name(mode: ActionMode) -> &'static str {
    match mode {
        ActionMode::Metres => "metres",
        ActionMode::Normalized => "normalized",
        ActionMode::Residual => "residual",
    }
}

pub fn status_name(status: &Status) -> &'static str {
    match status {
        Status::NotReset => "not_reset",
        Status::Running => "running",
        Status::Terminated(_) => "terminated",
        Status::Truncated => "truncated",
    }
}

/// A seed argument: None, or a Python int in [0, 2**64); a bool is refused, though
/// Python counts it an int (docs/harness.md, Guarantees).
pub fn extract_seed(seed: Option<&Bound<'_, PyAny>>) -> BindResult<Option<u64>> {
    match seed {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => {
            if !s.is_instance_of::<PyInt>() || s.is_instance_of::<PyBool>() {
                return Err(BindError::Type(format!(
                    "seed must be an int or None, got {}",
                    type_name(s)
                )));
            }
            s.extract::<u64>()
                .map(Some)
                .map_err(|_| BindError::Value(format!("seed must be in [0, 2**64), got {s}")))
        }
    }
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// A float argument; an int too large for float64 is a `ValueError` (Python's own
/// conversion raises `OverflowError`), anything not a number a `TypeError`, a bool
/// included (Python would read `True` as 1.0).
pub fn extract_float(v: &Bound<'_, PyAny>, field: &str) -> BindResult<f64> {
    if v.is_instance_of::<PyBool>() {
        return Err(BindError::Type(format!(
            "{field} must be a number, got bool"
        )));
    }
    v.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(v.py()) {
            BindError::Value(format!(
                "{field} must be a finite number with magnitude below 1.8e308, got an int of {} bits",
                v.call_method0("bit_length")
                    .map_or_else(|_| "?".into(), |b| b.to_string())
            ))
        } else {
            BindError::Type(format!("{field} must be a number, got {}", type_name(v)))
        }
    })
}

/// A non-negative count argument within `[lo, hi]` (the core validates its own
/// ranges; this catches ints that do not even fit a `usize`).
pub fn extract_count(v: &Bound<'_, PyAny>, field: &str, lo: usize, hi: usize) -> BindResult<usize> {
    if !v.is_instance_of::<PyInt>() {
        return Err(BindError::Type(format!(
            "{field} must be an int, got {}",
            type_name(v)
        )));
    }
    match v.extract::<usize>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(BindError::Value(format!(
            "{field} = {v} is out of range; allowed [{lo}, {hi}]"
        ))),
    }
}

/// A sub-environment index in `[0, len)`; negative and huge ints are an `IndexError`.
pub fn extract_index(v: &Bound<'_, PyAny>, len: usize) -> BindResult<usize> {
    if !v.is_instance_of::<PyInt>() {
        return Err(BindError::Type(format!(
            "index must be an int, got {}",
            type_name(v)
        )));
    }
    match v.extract::<usize>() {
        Ok(i) if i < len => Ok(i),
        _ => Err(BindError::Index {
            index: v.to_string(),
            len,
        }),
    }
}

/// The observation as the observation space holds it (see `Observation::to_f32`).
pub fn obs_f32(o: &Observation) -> [f32; OBS_DIM] {
    o.to_f32()
}

pub fn obs_array<'py>(py: Python<'py>, o: &Observation) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &o.to_array())
}

pub fn obs32_array<'py>(py: Python<'py>, o: &Observation) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, &obs_f32(o))
}

/// Float32 observations, one row each, shape (rows, OBS_DIM).
pub fn obs_matrix<'py>(
    py: Python<'py>,
    obs: impl Iterator<Item = Observation>,
) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = obs.flat_map(|o| obs_f32(&o)).collect();
    let rows = flat.len() / OBS_DIM;
    Array2::from_shape_vec((rows, OBS_DIM), flat)
        .expect("observation shape matches its data")
        .into_pyarray(py)
}

/// Keys of the info dict as Python strings, the numeric keys in the order of
/// `StepInfo::numeric` then `failure` and `failure_detail`, and a dict with every key
/// (values None). Made once: a step copies the dict, which comes presized with the keys'
/// hashes, and overwrites the values, instead of building a string a key and growing
/// the dict (about half of the binding's own cost of a step; results/perf/perf.md).
static INFO_TEMPLATE: PyOnceLock<(Vec<Py<PyString>>, Py<PyDict>)> = PyOnceLock::new();

fn info_template(py: Python<'_>) -> PyResult<&(Vec<Py<PyString>>, Py<PyDict>)> {
    INFO_TEMPLATE.get_or_try_init(py, || {
        let keys: Vec<Py<PyString>> = StepInfo::default()
            .numeric()
            .iter()
            .map(|(name, _)| *name)
            .chain(["failure", "failure_detail"])
            .map(|name| PyString::intern(py, name).unbind())
            .collect();
        let d = PyDict::new(py);
        for k in &keys {
            d.set_item(k.bind(py), py.None())?;
        }
        Ok((keys, d.unbind()))
    })
}

/// The info dict of one step: floats, flags as bool, counts as int, text as str or None.
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let (keys, template) = info_template(py)?;
    let d = template.bind(py).copy()?;
    let numeric = info.numeric();
    for ((field, (_, v)), key) in INFO_FIELDS.iter().zip(numeric).zip(keys) {
        match field.kind {
            InfoKind::Flag => d.set_item(key.bind(py), v != 0.0)?,
            InfoKind::Count => d.set_item(key.bind(py), v as u64)?,
            _ => d.set_item(key.bind(py), v)?,
        }
    }
    let n = numeric.len();
    d.set_item(keys[n].bind(py), info.failure.as_deref())?;
    d.set_item(keys[n + 1].bind(py), info.failure_detail.as_deref())?;
    Ok(d)
}

/// The info of a vector step: one array a numeric key (bool for flags), each with its
/// gymnasium `_key` mask `valid`, and `failure` as fixed-width unicode.
pub fn info_arrays<'py>(
    py: Python<'py>,
    infos: &[&StepInfo],
    valid: &[bool],
) -> PyResult<Bound<'py, PyDict>> {
    let numeric: Vec<_> = infos.iter().map(|i| i.numeric()).collect();
    let mask = || PyArray1::from_slice(py, valid);
    let d = PyDict::new(py);
    for (k, field) in INFO_FIELDS.iter().enumerate() {
        match field.kind {
            InfoKind::Flag => d.set_item(
                field.name,
                PyArray1::from_iter(py, numeric.iter().map(|v| v[k].1 != 0.0)),
            )?,
            InfoKind::Float => d.set_item(
                field.name,
                PyArray1::from_iter(py, numeric.iter().map(|v| v[k].1)),
            )?,
            InfoKind::Count => d.set_item(
                field.name,
                PyArray1::from_iter(py, numeric.iter().map(|v| v[k].1 as i64)),
            )?,
            // Only `failure` is exported, below; `failure_detail` is too long for a
            // fixed-width array.
            InfoKind::Text => continue,
        }
        d.set_item(format!("_{}", field.name), mask())?;
    }
    d.set_item(
        "failure",
        PyArray1::from_iter(
            py,
            infos
                .iter()
                .map(|i| fixed_unicode(i.failure.as_deref().unwrap_or(""))),
        ),
    )?;
    d.set_item("_failure", mask())?;
    Ok(d)
}

fn fixed_unicode(s: &str) -> PyFixedUnicode<REASON_WIDTH> {
    let mut chars = [0u32; REASON_WIDTH];
    for (dst, c) in chars.iter_mut().zip(s.chars()) {
        *dst = c as u32;
    }
    PyFixedUnicode(chars)
}

/// A recorded path, shape (points, PATH_DIM), columns `PATH_COLUMNS`.
pub fn path_array<'py>(py: Python<'py>, path: &PathRecorder) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((path.points.len(), PATH_DIM), path.rows())
        .expect("path shape matches its data")
        .into_pyarray(py)
}

pub fn state_array<'py>(py: Python<'py>, s: &State) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, s.as_slice())
}

pub fn targets_array<'py>(py: Python<'py>, env: &HopperEnv) -> Bound<'py, PyArray2<f64>> {
    let t = env.targets();
    let flat: Vec<f64> = t.iter().flat_map(|(y, v)| [*y, *v]).collect();
    Array2::from_shape_vec((t.len(), 2), flat)
        .expect("targets shape matches its data")
        .into_pyarray(py)
}
