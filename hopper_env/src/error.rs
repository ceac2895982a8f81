//! The one error type of the core. Variants carry the offending numbers so that the
//! Python layer can turn them into precise `ValueError`s.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum HopperError {
    #[error("{field} = {value} is out of range; allowed [{lo}, {hi}]")]
    OutOfRange {
        field: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("{field} must be finite, got {value}")]
    NonFinite { field: String, value: f64 },
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
    #[error("invalid scenario JSON: {0}")]
    Json(String),
    #[error("cannot read scenario file {path}: {message}")]
    Io { path: String, message: String },
    #[error("unknown scenario '{name}'; known: {known}")]
    UnknownScenario { name: String, known: String },
    #[error("step() called before reset()")]
    NotReset,
    #[error("the episode has ended ({reason}); call reset()")]
    EpisodeOver { reason: String },
    #[error("invalid state snapshot: {0}")]
    BadSnapshot(String),
}
