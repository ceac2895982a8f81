//! The per-hop environment (SPEC sec. 2): reset to the first apex, step one hop with a
//! leg-length setting, observe at the next apex.

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

use crate::error::HopperError;
use crate::observation::{NoiseKind, Observation, OBS_FIELDS};
use crate::params::SimConfig;
use crate::scenario::Scenario;
use crate::sim::{HopRecord, Phase, Simulator, StepObserver, NOMINAL_STANCE_TIME};

/// How the action is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// The leg setting in metres, within [action_low, action_high].
    Metres,
    /// [-1, 1] mapped linearly onto [action_low, action_high].
    Normalized,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Status {
    NotReset,
    Running,
    Terminated(String),
    Truncated,
}

pub use crate::info::StepInfo;

#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    pub obs: Observation,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
}

/// Everything that changes during an episode: restoring it continues bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    pub sim: crate::sim::SimState,
    pub rng: ChaCha8Rng,
    pub targets: Vec<(f64, f64)>,
    pub hop: u32,
    pub status: Status,
    /// Noise-free observation at the current apex.
    pub obs_true: Observation,
    /// Observation as returned (with sensor noise).
    pub obs: Observation,
}

#[derive(Clone)]
pub struct HopperEnv {
    scenario: Scenario,
    cfg: SimConfig,
    action_mode: ActionMode,
    sim: Simulator,
    state: EnvState,
}

/// Standard normal draw by Box-Muller (rand_distr is not among the project's
/// dependencies, and two lines do not justify one).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
    let u2 = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl HopperEnv {
    pub fn new(scenario: Scenario, action_mode: ActionMode) -> Result<Self, HopperError> {
        scenario.validate()?;
        let cfg = scenario.sim_config()?;
        let sim = Simulator::new(
            cfg.clone(),
            scenario.initial.y0,
            scenario.initial.xdot0,
            NOMINAL_STANCE_TIME,
        );
        let state = EnvState {
            sim: sim.st.clone(),
            rng: ChaCha8Rng::seed_from_u64(0),
            targets: scenario.targets(),
            hop: 0,
            status: Status::NotReset,
            obs_true: Observation::default(),
            obs: Observation::default(),
        };
        Ok(Self {
            scenario,
            cfg,
            action_mode,
            sim,
            state,
        })
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    pub fn action_mode(&self) -> ActionMode {
        self.action_mode
    }
    pub fn status(&self) -> &Status {
        &self.state.status
    }
    pub fn hop_index(&self) -> u32 {
        self.state.hop
    }
    pub fn max_hops(&self) -> u32 {
        self.state.targets.len() as u32
    }
    /// Targets (apex height, speed) of every hop of the episode.
    pub fn targets(&self) -> &[(f64, f64)] {
        &self.state.targets
    }
    pub fn observation(&self) -> Observation {
        self.state.obs
    }
    /// The noise-free observation (what a perfect sensor would give).
    pub fn true_observation(&self) -> Observation {
        self.state.obs_true
    }
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// Action bounds in the current action mode.
    pub fn action_bounds(&self) -> (f64, f64) {
        match self.action_mode {
            ActionMode::Metres => (self.scenario.action_low, self.scenario.action_high),
            ActionMode::Normalized => (-1.0, 1.0),
        }
    }

    /// Starts an episode; `seed` re-seeds the RNG, `None` continues its stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Observation {
        if let Some(seed) = seed {
            self.state.rng = ChaCha8Rng::seed_from_u64(seed);
        }
        let rng = &mut self.state.rng;
        let ini = &self.scenario.initial;
        let y0 = if ini.y0_jitter > 0.0 {
            (ini.y0 + ini.y0_jitter * (2.0 * uniform(rng) - 1.0))
                .max(self.cfg.plant.l_max + self.cfg.plant.d_hip + 1e-3)
        } else {
            ini.y0
        };
        let mut targets = self.scenario.targets();
        if let Some(r) = &self.scenario.random_targets {
            let mut i = 0;
            while i < targets.len() {
                let level = r.y_min + (r.y_max - r.y_min) * uniform(rng);
                let span = (r.hold_max - r.hold_min + 1) as f64;
                let hold = r.hold_min + ((uniform(rng) * span) as u32).min(r.hold_max - r.hold_min);
                for t in targets.iter_mut().skip(i).take(hold as usize) {
                    t.0 = level;
                }
                i += hold as usize;
            }
        }
        self.sim = Simulator::new(self.cfg.clone(), y0, ini.xdot0, NOMINAL_STANCE_TIME);
        self.sim.st.inputs.xdot_d = targets[0].1;
        let p = &self.cfg.plant;
        let y_lo = p.l_max + p.d_hip;
        let ydot_lo_plus = (2.0 * p.g * (y0 - y_lo)).max(0.0).sqrt();
        self.state.obs_true = Observation {
            y_max: y0,
            xdot: ini.xdot0,
            phi: 0.0,
            phidot: 0.0,
            y_d_next: targets[0].0,
            xdot_d_next: targets[0].1,
            l_td: p.l_max,
            theta_td: FRAC_PI_2,
            theta_lo: FRAC_PI_2,
            ydot_lo_minus: ydot_lo_plus * p.total_mass() / p.m_s,
            xdot_lo_minus: ini.xdot0,
            t_stance: NOMINAL_STANCE_TIME,
            y_td: y_lo,
            ydot_td: -ydot_lo_plus,
            y_lo,
            theta: FRAC_PI_2,
        };
        self.state.targets = targets;
        self.state.hop = 0;
        self.state.status = Status::Running;
        self.state.obs = self.sense();
        self.state.sim = self.sim.st.clone();
        self.state.obs
    }

    /// Sensor noise on the true observation (targets are exact), drawn in index order
    /// with the standard deviation that `OBS_FIELDS` names for each entry.
    fn sense(&mut self) -> Observation {
        let n = &self.scenario.noise;
        if n.is_zero() {
            return self.state.obs_true;
        }
        let rng = &mut self.state.rng;
        let mut a = self.state.obs_true.to_array();
        for (v, field) in a.iter_mut().zip(&OBS_FIELDS) {
            let sd = match field.noise {
                NoiseKind::Height => n.height,
                NoiseKind::Speed => n.speed,
                NoiseKind::Angle => n.angle,
                NoiseKind::Rate => n.rate,
                NoiseKind::Length => n.length,
                NoiseKind::Time => n.time,
                NoiseKind::Exact => 0.0,
            };
            if sd > 0.0 {
                *v += sd * gaussian(rng);
            }
        }
        Observation::from_array(a)
    }

    /// Maps an action to the leg setting, clipped to the bounds.
    pub fn action_to_setting(&self, action: f64) -> Result<(f64, bool), HopperError> {
        if !action.is_finite() {
            return Err(HopperError::NonFinite {
                field: "action".into(),
                value: action,
            });
        }
        let (lo, hi) = (self.scenario.action_low, self.scenario.action_high);
        Ok(match self.action_mode {
            ActionMode::Metres => (action.clamp(lo, hi), !(lo..=hi).contains(&action)),
            ActionMode::Normalized => {
                let a = action.clamp(-1.0, 1.0);
                (lo + (a + 1.0) * 0.5 * (hi - lo), a != action)
            }
        })
    }

    pub fn step(&mut self, action: f64) -> Result<StepResult, HopperError> {
        self.step_observed(action, &mut ())
    }

    /// `step` that reports every accepted integrator step to `observer` (for drawing).
    pub fn step_observed<O: StepObserver>(
        &mut self,
        action: f64,
        observer: &mut O,
    ) -> Result<StepResult, HopperError> {
        match &self.state.status {
            Status::NotReset => return Err(HopperError::NotReset),
            Status::Terminated(r) => return Err(HopperError::EpisodeOver { reason: r.clone() }),
            Status::Truncated => {
                return Err(HopperError::EpisodeOver {
                    reason: "hop limit reached".into(),
                })
            }
            Status::Running => {}
        }
        let (setting, clipped) = self.action_to_setting(action)?;
        let k = self.state.hop as usize;
        let (y_d, xdot_d) = self.state.targets[k];
        let mut applied = setting;
        if self.scenario.noise.action > 0.0 {
            applied = (applied + self.scenario.noise.action * gaussian(&mut self.state.rng))
                .clamp(self.scenario.action_low, self.scenario.action_high);
        }
        self.sim.st.inputs.xdot_d = xdot_d;
        let mut rec = HopRecord::default();
        let outcome = self.sim.hop(applied, &mut rec, observer);
        self.state.hop += 1;
        let nan = f64::NAN;
        let stance_done = rec.stances > 0 && rec.liftoff_minus.t > 0.0;
        // Entries of a phase that did not happen are NaN.
        let td = |v: f64| if rec.stances > 0 { v } else { nan };
        let lo = |v: f64| if stance_done { v } else { nan };
        let mut info = StepInfo {
            hop: k as f64,
            time: self.sim.st.t,
            target_height: y_d,
            target_speed: xdot_d,
            action_raw: action,
            action_applied: applied,
            action_clipped: clipped,
            y_td: td(rec.touchdown.y),
            ydot_td: td(rec.touchdown.ydot),
            xdot_td: td(rec.touchdown.xdot),
            l_td: td(rec.touchdown.l),
            theta_td: td(rec.touchdown.theta),
            y_lo: lo(rec.liftoff_minus.y),
            ydot_lo_minus: lo(rec.liftoff_minus.ydot),
            ydot_lo_plus: lo(rec.liftoff_plus.ydot),
            xdot_lo_minus: lo(rec.liftoff_minus.xdot),
            theta_lo: lo(rec.liftoff_minus.theta),
            t_descent: td(rec.t_descent),
            t_stance: lo(rec.t_stance),
            t_ascent: nan,
            touchdown_energy_loss: rec.touchdown_energy_loss,
            unloaded: rec.unloaded,
            integrator_steps: (rec.accepted_steps + rec.rejected_steps) as f64,
            ..Default::default()
        };
        let (reward, terminated) = match outcome {
            Ok(()) => {
                let y_max = rec.apex.y;
                let err = y_max - y_d;
                let (y_next, v_next) = self
                    .state
                    .targets
                    .get(k + 1)
                    .copied()
                    .unwrap_or((y_d, xdot_d));
                self.state.obs_true = Observation {
                    y_max,
                    xdot: rec.apex.xdot,
                    phi: rec.apex.phi,
                    phidot: rec.apex.phidot,
                    y_d_next: y_next,
                    xdot_d_next: v_next,
                    l_td: rec.touchdown.l,
                    theta_td: rec.touchdown.theta,
                    theta_lo: rec.liftoff_minus.theta,
                    ydot_lo_minus: rec.liftoff_minus.ydot,
                    xdot_lo_minus: rec.liftoff_minus.xdot,
                    t_stance: rec.t_stance,
                    y_td: rec.touchdown.y,
                    ydot_td: rec.touchdown.ydot,
                    y_lo: rec.liftoff_minus.y,
                    theta: rec.apex.theta,
                };
                info.apex_height = y_max;
                info.error = err;
                info.speed = rec.apex.xdot;
                info.t_ascent = rec.t_ascent;
                info.reward_tracking = -err.abs();
                (-err.abs(), false)
            }
            Err(fail) => {
                let s = &self.sim.st.s;
                // The observation at a failure is the state where it happened.
                self.state.obs_true.y_max = s[crate::dynamics::Y];
                self.state.obs_true.xdot = s[crate::dynamics::XD];
                self.state.obs_true.phi = s[crate::dynamics::PHI];
                self.state.obs_true.phidot = s[crate::dynamics::PHID];
                self.state.obs_true.theta = self.sim.theta();
                info.apex_height = nan;
                info.error = nan;
                info.speed = s[crate::dynamics::XD];
                info.reward_fall = -self.scenario.fall_penalty;
                info.failure = Some(fail.reason.as_str().to_string());
                info.failure_detail = Some(fail.detail.clone());
                self.state.status = Status::Terminated(fail.reason.as_str().to_string());
                (-self.scenario.fall_penalty, true)
            }
        };
        let truncated = !terminated && self.state.hop as usize >= self.state.targets.len();
        if truncated {
            self.state.status = Status::Truncated;
        }
        self.state.obs = self.sense();
        self.state.sim = self.sim.st.clone();
        Ok(StepResult {
            obs: self.state.obs,
            reward,
            terminated,
            truncated,
            info,
        })
    }

    /// Apex height that the leg setting `setting_m` (metres, unclipped) would reach on
    /// a copy of the simulator, without noise and without touching this environment;
    /// `None` when the hop would fail or the episode is not running. For search and
    /// MPC controllers (the oracle baseline).
    pub fn preview_apex(&self, setting_m: f64) -> Option<f64> {
        if self.state.status != Status::Running || !setting_m.is_finite() {
            return None;
        }
        let xdot_d = self.state.targets[self.state.hop as usize].1;
        let mut sim = self.sim.clone();
        sim.st.inputs.xdot_d = xdot_d;
        let mut rec = HopRecord::default();
        sim.hop(setting_m, &mut rec, &mut ())
            .ok()
            .map(|_| rec.apex.y)
    }

    /// Action bounds in metres, whatever the action mode.
    pub fn setting_bounds(&self) -> (f64, f64) {
        (self.scenario.action_low, self.scenario.action_high)
    }

    /// Target apex height of the coming hop, m (the true one, without noise).
    pub fn next_target(&self) -> Option<(f64, f64)> {
        self.state.targets.get(self.state.hop as usize).copied()
    }

    /// The whole mutable state (simulator, RNG, targets, counters).
    pub fn snapshot(&self) -> EnvState {
        self.state.clone()
    }

    /// Continues from a snapshot taken from an environment of the same scenario.
    pub fn restore(&mut self, state: &EnvState) -> Result<(), HopperError> {
        if state.targets.len() != self.scenario.hops() as usize {
            return Err(HopperError::BadSnapshot(format!(
                "snapshot has {} hops, scenario '{}' has {}",
                state.targets.len(),
                self.scenario.name,
                self.scenario.hops()
            )));
        }
        if !state.sim.s.iter().all(|v| v.is_finite()) || state.sim.phase == Phase::Stance {
            return Err(HopperError::BadSnapshot(
                "the state must be a finite apex state".into(),
            ));
        }
        // step() indexes the targets with the hop counter.
        if state.status == Status::Running && state.hop as usize >= state.targets.len() {
            return Err(HopperError::BadSnapshot(format!(
                "hop {} of a running episode is past its {} targets",
                state.hop,
                state.targets.len()
            )));
        }
        self.state = state.clone();
        self.sim.st = state.sim.clone();
        Ok(())
    }

    /// Serialised snapshot + scenario + action mode (for pickling).
    pub fn to_json(&self) -> String {
        serde_json::to_string(&(&self.scenario, self.action_mode, &self.state))
            .expect("environment serialises")
    }

    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        let (scenario, mode, state): (Scenario, ActionMode, EnvState) =
            serde_json::from_str(text).map_err(|e| HopperError::BadSnapshot(e.to_string()))?;
        let mut env = Self::new(scenario, mode)?;
        env.restore(&state)?;
        Ok(env)
    }

    pub fn state_to_json(state: &EnvState) -> String {
        serde_json::to_string(state).expect("state serialises")
    }

    pub fn state_from_json(text: &str) -> Result<EnvState, HopperError> {
        serde_json::from_str(text).map_err(|e| HopperError::BadSnapshot(e.to_string()))
    }
}
