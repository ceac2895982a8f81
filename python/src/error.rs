//! Every error of the binding, and the one conversion of them into Python exceptions.

use baselines::BaselineError;
use hopper_env::HopperError;
use pyo3::create_exception;
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::PyErr;

create_exception!(
    _core,
    HopperEnvError,
    PyValueError,
    "An error reported by the hopper simulator (bad scenario, parameter, action or state)."
);

/// What can go wrong in a call of the binding.
#[derive(Debug)]
pub enum BindError {
    /// Rejected by the core (scenario, parameter, action, state): `HopperEnvError`.
    Core(HopperError),
    /// Rejected by a baseline constructor: `HopperEnvError`.
    Baseline(BaselineError),
    /// A bad argument value: `ValueError`.
    Value(String),
    /// A wrong argument type: `TypeError`.
    Type(String),
    /// An index outside the sub-environments: `IndexError`.
    Index { index: String, len: usize },
    /// The object is in use by another thread: `RuntimeError`.
    Busy {
        what: &'static str,
        remedy: &'static str,
    },
    /// A call on the object panicked earlier (a bug): `RuntimeError`.
    Poisoned { what: &'static str },
    /// An exception raised by Python itself (building the result), passed through.
    Python(PyErr),
}

impl From<PyErr> for BindError {
    fn from(e: PyErr) -> Self {
        Self::Python(e)
    }
}

impl From<HopperError> for BindError {
    fn from(e: HopperError) -> Self {
        Self::Core(e)
    }
}

impl From<BaselineError> for BindError {
    fn from(e: BaselineError) -> Self {
        Self::Baseline(e)
    }
}

impl From<BindError> for PyErr {
    fn from(e: BindError) -> Self {
        match e {
            BindError::Core(e) => HopperEnvError::new_err(e.to_string()),
            BindError::Baseline(e) => HopperEnvError::new_err(e.to_string()),
            BindError::Value(m) => PyValueError::new_err(m),
            BindError::Type(m) => PyTypeError::new_err(m),
            BindError::Index { index, len } => PyIndexError::new_err(format!(
                "sub-environment index {index} out of range; allowed [0, {}] for {len} environments",
                len.saturating_sub(1)
            )),
            BindError::Busy { what, remedy } => PyRuntimeError::new_err(format!(
                "this {what} is in use by another thread: {what}s are not thread-safe; {remedy}"
            )),
            BindError::Poisoned { what } => PyRuntimeError::new_err(format!(
                "this {what} is unusable: an earlier call on it panicked"
            )),
            BindError::Python(e) => e,
        }
    }
}

pub type BindResult<T> = Result<T, BindError>;

/// Exclusive access to an object's state, or `Busy` at once when another thread holds
/// it (waiting could deadlock on the GIL, and a shared environment is a bug anyway).
pub fn exclusive<'a, T>(
    m: &'a std::sync::Mutex<T>,
    what: &'static str,
    remedy: &'static str,
) -> BindResult<std::sync::MutexGuard<'a, T>> {
    m.try_lock().map_err(|e| match e {
        std::sync::TryLockError::WouldBlock => BindError::Busy { what, remedy },
        std::sync::TryLockError::Poisoned(_) => BindError::Poisoned { what },
    })
}
