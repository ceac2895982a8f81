//! The environment's snapshot ([`EnvState`]) and its validation: a snapshot is
//! checked as strictly as a scenario (unknown keys rejected, every number in its
//! range) and must come from the same scenario, so that restoring one can neither hang
//! a step nor change the configuration, and its targets must be the ones that scenario
//! and its seed give, so that it cannot move the goalposts (see docs/environment.md,
//! Snapshots).

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::draws::draw_episode;
use crate::dynamics::{FAST_COMPONENTS, STATE_NAMES};
use crate::error::check_range;
use crate::error::HopperError;
use crate::integrator::{ERR_OLD_INITIAL, H_FLOOR};
use crate::observation::{Observation, OBS_FIELDS};
use crate::params::{PlantParams, SimConfig};
use crate::scenario::Scenario;
use crate::sim::{FailureReason, Phase, SimState};

/// Largest simulated time a snapshot may hold, s: far beyond any episode of
/// [`crate::scenario::MAX_TOTAL_HOPS`] hops, well before steps stop advancing time.
pub const MAX_SNAPSHOT_TIME: f64 = 1e9;

/// Where an episode stands (part of its snapshot, [`EnvState::status`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Status {
    /// `reset` not called yet.
    NotReset,
    /// Hops remain.
    Running,
    /// Ended by a failure (its reason).
    Terminated(String),
    /// Ended at the hop limit.
    Truncated,
}

/// Where an episode's draws began (part of its snapshot, [`EnvState::origin`]): with
/// the scenario, it gives the episode's targets, which a snapshot therefore cannot
/// rewrite.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// Seed of the last seeded reset (0 before any: a new environment's stream).
    pub seed: u64,
    /// Word position of the noise stream when the episode's reset began drawing (0
    /// after a seeded reset; where the last episode left it after an unseeded one).
    pub reset_at: u128,
}

/// The scenario-derived part of an episode: targets (apex height m, forward speed m/s)
/// and headings (rad) of every hop.
pub(crate) type Derived = (Vec<(f64, f64)>, Vec<f64>);

impl Origin {
    /// The targets and headings that the reset this origin names drew for `scenario`
    /// (the scenario's own before any reset), after checking that `rng` is the stream
    /// of `self.seed`, past the reset's draws.
    pub(crate) fn derive(
        &self,
        scenario: &Scenario,
        plant: &PlantParams,
        rng: &ChaCha8Rng,
        status: &Status,
    ) -> Result<Derived, HopperError> {
        let mut start = ChaCha8Rng::seed_from_u64(self.seed);
        if rng.get_seed() != start.get_seed() || rng.get_stream() != start.get_stream() {
            return Err(HopperError::NotFromSeed {
                seed: self.seed,
                stream: rng.get_stream(),
                expected_stream: start.get_stream(),
            });
        }
        let pos = rng.get_word_pos();
        if self.reset_at > pos {
            return Err(bad(format!(
                "origin.reset_at = {} is past rng.word_pos; allowed [0, {pos}]",
                self.reset_at
            )));
        }
        if *status == Status::NotReset {
            return Ok((scenario.targets(), scenario.headings()));
        }
        start.set_word_pos(self.reset_at);
        let (_, targets, headings) = draw_episode(scenario, plant, &mut start);
        let drawn = start.get_word_pos();
        if drawn > pos {
            return Err(bad(format!(
                "origin.reset_at = {}: the reset's draws end at word {drawn}, past \
                 rng.word_pos = {pos}",
                self.reset_at
            )));
        }
        Ok((targets, headings))
    }
}

/// Checks a snapshot's targets against the `expected` ones, entry by entry in bits
/// (both as long as the scenario's hops); the error names the first that differs.
pub(crate) fn check_targets<const N: usize>(
    scenario: &Scenario,
    seed: u64,
    parts: [&str; N],
    given: impl IntoIterator<Item = [f64; N]>,
    expected: impl IntoIterator<Item = [f64; N]>,
) -> Result<(), HopperError> {
    for (hop, (g, e)) in given.into_iter().zip(expected).enumerate() {
        for ((part, a), b) in parts.iter().zip(g).zip(e) {
            if a.to_bits() != b.to_bits() {
                return Err(HopperError::NotFromScenario {
                    field: "targets".into(),
                    scenario: scenario.name.clone(),
                    seed,
                    hop,
                    part: (*part).into(),
                    given: a,
                    expected: b,
                });
            }
        }
    }
    Ok(())
}

/// Everything that changes during an episode: restoring it continues bit for bit. This
/// is the snapshot's (serialised) form; the environment keeps the simulator state in
/// its simulator only, and [`crate::HopperEnv::snapshot`] copies it in here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvState {
    /// [`Scenario::hash`] of the scenario the snapshot was taken from.
    pub scenario_hash: String,
    /// The simulator's state (time, state vector, phase, loop inputs, step size).
    pub sim: SimState,
    /// Noise and random-target stream.
    #[serde(with = "rng_serde")]
    pub rng: ChaCha8Rng,
    /// Where the episode's draws began: the targets must be what it and the scenario
    /// give.
    pub origin: Origin,
    /// Targets (apex height m, forward speed m/s) of every hop.
    pub targets: Vec<(f64, f64)>,
    /// Index of the coming hop.
    pub hop: u32,
    /// Where the episode stands.
    pub status: Status,
    /// Noise-free observation at the current apex.
    pub obs_true: Observation,
    /// Observation as returned (with sensor noise).
    pub obs: Observation,
}

/// The RNG in rand_chacha's own serialised layout, with unknown keys rejected.
pub(crate) mod rng_serde {
    use rand_chacha::rand_core::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct RngState {
        seed: [u8; 32],
        stream: u64,
        word_pos: u128,
    }

    pub fn serialize<S: Serializer>(rng: &ChaCha8Rng, s: S) -> Result<S::Ok, S::Error> {
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos(),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ChaCha8Rng, D::Error> {
        let r = RngState::deserialize(d)?;
        let mut rng = ChaCha8Rng::from_seed(r.seed);
        rng.set_stream(r.stream);
        rng.set_word_pos(r.word_pos);
        Ok(rng)
    }
}

fn bad(msg: String) -> HopperError {
    HopperError::BadSnapshot(msg)
}

/// `check_range` with the field named as a snapshot's.
fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), HopperError> {
    check_range(field, value, lo, hi).map_err(|e| bad(e.to_string()))
}

fn finite_obs(field: &str, o: &Observation) -> Result<(), HopperError> {
    for (v, f) in o.to_array().iter().zip(&OBS_FIELDS) {
        if !v.is_finite() {
            return Err(bad(format!("{field}.{} must be finite, got {v}", f.name)));
        }
    }
    Ok(())
}

/// The hop counter `hop` against the status of an episode of `n` hops (also the 3-D
/// environment's snapshot check).
pub(crate) fn validate_counters(status: &Status, hop: u32, n: u32) -> Result<(), HopperError> {
    let (lo, hi) = match status {
        Status::NotReset => (0, 0),
        Status::Running => (0, n.saturating_sub(1)),
        Status::Terminated(reason) => {
            if !FailureReason::ALL.iter().any(|r| r.as_str() == reason) {
                let known: Vec<_> = FailureReason::ALL.iter().map(|r| r.as_str()).collect();
                return Err(bad(format!(
                    "status: unknown failure reason '{reason}'; known: {}",
                    known.join(", ")
                )));
            }
            (1, n)
        }
        Status::Truncated => (n, n),
    };
    if !(lo..=hi).contains(&hop) {
        return Err(bad(format!(
            "hop = {hop} is out of range for status {status:?}; allowed [{lo}, {hi}]"
        )));
    }
    Ok(())
}

impl EnvState {
    /// Checks that the snapshot fits an environment of `scenario` (validated) with the
    /// configuration `cfg`; the error names the field and its allowed range.
    pub fn validate(&self, scenario: &Scenario, cfg: &SimConfig) -> Result<(), HopperError> {
        let hash = scenario.hash();
        if self.scenario_hash != hash {
            return Err(bad(format!(
                "snapshot of scenario hash {}, but this environment's scenario '{}' has hash {hash}",
                self.scenario_hash, scenario.name
            )));
        }
        let hops = scenario.hops() as usize;
        if self.targets.len() != hops {
            return Err(bad(format!(
                "snapshot has {} targets, scenario '{}' has {hops} hops",
                self.targets.len(),
                scenario.name
            )));
        }
        let floor = cfg.plant.l_max + cfg.plant.d_hip;
        for (i, (y, v)) in self.targets.iter().enumerate() {
            in_range(&format!("targets[{i}].y_d"), *y, floor, 5.0)?;
            in_range(&format!("targets[{i}].xdot_d"), *v, -5.0, 5.0)?;
        }
        self.validate_counters()?;
        let (expected, _) = self
            .origin
            .derive(scenario, &cfg.plant, &self.rng, &self.status)?;
        check_targets(
            scenario,
            self.origin.seed,
            ["y_d", "xdot_d"],
            self.targets.iter().map(|&(y, v)| [y, v]),
            expected.iter().map(|&(y, v)| [y, v]),
        )?;
        self.validate_sim(scenario, cfg)?;
        finite_obs("obs_true", &self.obs_true)?;
        finite_obs("obs", &self.obs)
    }

    fn validate_counters(&self) -> Result<(), HopperError> {
        validate_counters(&self.status, self.hop, self.targets.len() as u32)
    }

    fn validate_sim(&self, scenario: &Scenario, cfg: &SimConfig) -> Result<(), HopperError> {
        let sim = &self.sim;
        in_range("sim.t", sim.t, 0.0, MAX_SNAPSHOT_TIME)?;
        for (v, name) in sim.s.iter().zip(STATE_NAMES) {
            if !v.is_finite() {
                return Err(bad(format!("sim.s.{name} must be finite, got {v}")));
            }
        }
        // Only an ended episode may stand elsewhere than at an apex (its failure).
        let at_apex = sim.phase == Phase::Ascent;
        if !at_apex && !matches!(self.status, Status::Terminated(_)) {
            return Err(bad(format!(
                "sim.phase = {:?} with status {:?}: only an ended episode stands outside an apex",
                sim.phase, self.status
            )));
        }
        let p = &cfg.plant;
        let l_lo = scenario.action_low.min(p.l_max);
        in_range("sim.inputs.l_set", sim.inputs.l_set, l_lo, p.l_max)?;
        in_range("sim.inputs.xdot_d", sim.inputs.xdot_d, -5.0, 5.0)?;
        let t_max = cfg
            .integrator
            .max_phase_time
            .max(crate::sim::NOMINAL_STANCE_TIME);
        in_range(
            "sim.inputs.t_stance_prev",
            sim.inputs.t_stance_prev,
            0.0,
            t_max,
        )?;
        // The method and tolerances are the scenario's: a snapshot cannot replace them.
        let (theirs_m, mine_m) = (sim.integrator.method(), cfg.integrator.method);
        if theirs_m != mine_m {
            return Err(bad(format!(
                "sim.integrator.method = {} differs from this environment's {} \
                 (the integrator options come from the scenario)",
                theirs_m.as_str(),
                mine_m.as_str()
            )));
        }
        let mine = cfg.integrator.stepper_options(&FAST_COMPONENTS);
        let theirs = sim.integrator.options();
        for (field, a, b) in [
            ("rtol", theirs.rtol, mine.rtol),
            ("atol", theirs.atol, mine.atol),
            ("atol_fast", theirs.atol_fast, mine.atol_fast),
            ("h_max", theirs.h_max, mine.h_max),
            ("h_min", theirs.h_min, mine.h_min),
            (
                "fast_mask",
                f64::from(theirs.fast_mask),
                f64::from(mine.fast_mask),
            ),
        ] {
            if a.to_bits() != b.to_bits() {
                return Err(bad(format!(
                    "sim.integrator.{field} = {a} differs from this environment's {b} \
                     (the integrator options come from the scenario)"
                )));
            }
        }
        in_range(
            "sim.integrator.h",
            sim.integrator.proposed_step(),
            H_FLOOR,
            mine.h_max,
        )?;
        in_range(
            "sim.integrator.err_old",
            sim.integrator.remembered_error(),
            ERR_OLD_INITIAL,
            1.0,
        )
    }
}
