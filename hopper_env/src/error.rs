//! The one error type of the core. Variants carry the offending numbers so that the
//! Python layer can turn them into precise `ValueError`s.

use thiserror::Error;

/// Every error of the core; the message names the field and, for numbers, the allowed
/// range.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HopperError {
    /// A number outside its allowed range.
    #[error("{field} = {value} is out of range; allowed [{lo}, {hi}]")]
    OutOfRange {
        /// Dotted name of the field, e.g. `plant.m_s`.
        field: String,
        /// The value given.
        value: f64,
        /// Lowest allowed value.
        lo: f64,
        /// Highest allowed value.
        hi: f64,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NonFinite {
        /// Name of the field.
        field: String,
        /// The value given.
        value: f64,
    },
    /// Any other bad input.
    #[error("{field}: {message}")]
    Invalid {
        /// Name of the field.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Scenario JSON that does not parse.
    #[error("invalid scenario JSON: {0}")]
    Json(String),
    /// A scenario file that cannot be read.
    #[error("cannot read scenario file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A scenario name that is not built in.
    #[error("unknown scenario '{name}'; known: {known}")]
    UnknownScenario {
        /// The name given.
        name: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// `step` before `reset`.
    #[error("step() called before reset()")]
    NotReset,
    /// `step` after the episode ended.
    #[error("the episode has ended ({reason}); call reset()")]
    EpisodeOver {
        /// The failure reason, or the hop limit.
        reason: String,
    },
    /// A scenario whose profile adds up to more hops than an episode may hold.
    #[error(
        "profile: the segments add up to {total} hops; allowed at most {max} (MAX_TOTAL_HOPS)"
    )]
    TooManyHops {
        /// The hops the profile adds up to.
        total: u64,
        /// [`crate::scenario::MAX_TOTAL_HOPS`].
        max: u32,
    },
    /// A state snapshot that does not parse or does not fit the environment.
    #[error("invalid state snapshot: {0}")]
    BadSnapshot(String),
    /// A state snapshot whose targets are not the ones the environment's scenario and
    /// the snapshot's seed give (restoring it would move the goalposts; see
    /// docs/environment.md, Snapshots).
    #[error(
        "state: {field} differ from what scenario '{scenario}' with seed {seed} gives: \
         {field}[{hop}].{part} = {given}, expected {expected}"
    )]
    NotFromScenario {
        /// The snapshot's field, e.g. `targets`.
        field: String,
        /// The environment's scenario.
        scenario: String,
        /// The seed the snapshot names (`origin.seed`).
        seed: u64,
        /// The first hop that differs.
        hop: usize,
        /// The part of that hop's entry, e.g. `y_d`.
        part: String,
        /// The snapshot's value.
        given: f64,
        /// What the scenario and the seed give.
        expected: f64,
    },
    /// A state snapshot whose noise stream is not one its seed starts: the stream's key
    /// and number come from the seed, only its position advances during an episode.
    #[error(
        "state: rng differs from what seed {seed} gives: its key (rng.seed) and stream \
         (rng.stream = {stream}, expected {expected_stream}) come from the seed; only \
         rng.word_pos advances in an episode"
    )]
    NotFromSeed {
        /// The seed the snapshot names (`origin.seed`).
        seed: u64,
        /// The snapshot's stream number.
        stream: u64,
        /// The seed's stream number.
        expected_stream: u64,
    },
}

/// Checks `lo <= value <= hi` (and finiteness), naming `field` in the error.
pub(crate) fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), HopperError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(HopperError::OutOfRange {
            field: field.to_string(),
            value,
            lo,
            hi,
        })
    }
}

/// Checks `lo <= value <= hi` for a count, naming `field` in the error.
pub(crate) fn check_count(field: &str, value: u32, lo: u32, hi: u32) -> Result<(), HopperError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(HopperError::OutOfRange {
            field: field.to_string(),
            value: value as f64,
            lo: lo as f64,
            hi: hi as f64,
        })
    }
}
