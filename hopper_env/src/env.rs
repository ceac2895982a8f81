//! The per-hop environment (docs/environment.md): reset to the first apex, step one hop with a
//! leg-length setting, observe at the next apex.

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

use crate::action::{map_action, no_base, BaseFactory};
pub(crate) use crate::draws::{draw_episode, gaussian, uniform};
use crate::dynamics::{PHI, PHID, XD, Y};
use crate::error::HopperError;
use crate::observation::{NoiseKind, ObsField, Observation, OBS_FIELDS};
use crate::params::{PlantParams, SimConfig};
use crate::planner::Planner;
use crate::scenario::{Model, Noise, Scenario};
use crate::sim::{HopRecord, Simulator, StepObserver, NOMINAL_STANCE_TIME};
use crate::strict_json::from_str_named;

pub use crate::action::{ActionMode, BasePolicy, EnvVersion};
pub use crate::options::EnvOptions;
pub use crate::reward::{reward, Reward};

pub use crate::info::StepInfo;

/// What one hop returns.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// Observation at the new apex (with sensor noise).
    pub obs: Observation,
    /// Reward of the hop.
    pub reward: f64,
    /// The episode ended by a failure.
    pub terminated: bool,
    /// The episode reached its hop limit.
    pub truncated: bool,
    /// Per-hop information.
    pub info: StepInfo,
}

/// What changes during an episode besides the simulator (held by the environment).
#[derive(Clone, Debug, PartialEq)]
struct EpisodeState {
    /// Noise and random-target stream.
    rng: ChaCha8Rng,
    /// Where the episode's draws began.
    origin: Origin,
    /// Targets (apex height m, forward speed m/s) of every hop.
    targets: Vec<(f64, f64)>,
    /// Index of the coming hop.
    hop: u32,
    /// Where the episode stands.
    status: Status,
    /// Noise-free observation at the current apex.
    obs_true: Observation,
    /// Observation as returned (with sensor noise).
    obs: Observation,
    /// The base policy's setting for `obs`, m (residual mode, running episode; 0
    /// otherwise: a finite number keeps infos comparable). Derived from `obs`, so
    /// snapshots recompute it.
    base_action: f64,
}

pub use crate::snapshot::{EnvState, Origin, Status};

/// The per-hop environment: one [`HopperEnv::step`] is one hop from apex to apex.
#[derive(Clone)]
pub struct HopperEnv {
    scenario: Scenario,
    cfg: SimConfig,
    options: EnvOptions,
    /// The residual mode's base policy (None in the other modes).
    base: Option<Box<dyn BasePolicy>>,
    sim: Simulator,
    state: EpisodeState,
}

/// What [`HopperEnv::to_json`] writes.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvJson {
    scenario: Scenario,
    options: EnvOptions,
    residual_base: Option<String>,
    state: EnvState,
}

/// Sensor noise on the entries `a`, drawn in index order with the standard deviation
/// that `fields` names for each (none drawn when the scenario has no noise).
pub(crate) fn add_sensor_noise(
    n: &Noise,
    rng: &mut ChaCha8Rng,
    a: &mut [f64],
    fields: &[ObsField],
) {
    if n.is_zero() {
        return;
    }
    for (v, field) in a.iter_mut().zip(fields) {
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
}

/// The setting the leg receives: `setting` with the actuator noise, kept in the action
/// box of `sc`.
pub(crate) fn actuate(sc: &Scenario, rng: &mut ChaCha8Rng, setting: f64) -> f64 {
    let sd = sc.noise.action;
    if sd > 0.0 {
        (setting + sd * gaussian(rng)).clamp(sc.action_low, sc.action_high)
    } else {
        setting
    }
}

/// An error unless the episode is running.
pub(crate) fn check_running(status: &Status) -> Result<(), HopperError> {
    match status {
        Status::NotReset => Err(HopperError::NotReset),
        Status::Terminated(r) => Err(HopperError::EpisodeOver { reason: r.clone() }),
        Status::Truncated => Err(HopperError::EpisodeOver {
            reason: "hop limit reached".into(),
        }),
        Status::Running => Ok(()),
    }
}

/// The observation before the first hop: the drop from rest at `y0` (m) with speed
/// `xdot0` (m/s) reads as a virtual vertical lift-off at L_max that would reach `y0`,
/// after a stance of the nominal duration; `target` is the first hop's.
pub(crate) fn drop_observation(
    p: &PlantParams,
    y0: f64,
    xdot0: f64,
    target: (f64, f64),
) -> Observation {
    let y_lo = p.l_max + p.d_hip;
    let ydot_lo_plus = (2.0 * p.g * (y0 - y_lo)).max(0.0).sqrt();
    Observation {
        y_max: y0,
        xdot: xdot0,
        phi: 0.0,
        phidot: 0.0,
        y_d_next: target.0,
        xdot_d_next: target.1,
        l_td: p.l_max,
        theta_td: FRAC_PI_2,
        theta_lo: FRAC_PI_2,
        ydot_lo_minus: ydot_lo_plus * p.total_mass() / p.m_s,
        xdot_lo_minus: xdot0,
        t_stance: NOMINAL_STANCE_TIME,
        y_td: y_lo,
        ydot_td: -ydot_lo_plus,
        y_lo,
        theta: FRAC_PI_2,
    }
}

impl HopperEnv {
    /// A v0 environment for `scenario` (validated); call `reset` before stepping.
    pub fn new(scenario: Scenario, action_mode: ActionMode) -> Result<Self, HopperError> {
        Self::with_options(scenario, EnvOptions::new(EnvVersion::V0, action_mode), None)
    }

    /// An environment with `options`; the residual mode needs its `base` policy, the
    /// other modes ignore it.
    pub fn with_options(
        scenario: Scenario,
        options: EnvOptions,
        base: Option<Box<dyn BasePolicy>>,
    ) -> Result<Self, HopperError> {
        options.validate()?;
        let base = match (options.action_mode, base) {
            (ActionMode::Residual, None) => {
                return Err(HopperError::Invalid {
                    field: "residual_base".into(),
                    message: "the residual action mode needs a base policy".into(),
                })
            }
            (ActionMode::Residual, b) => b,
            _ => None,
        };
        scenario.validate()?;
        if scenario.model == Model::Spatial {
            return Err(HopperError::Invalid {
                field: "model".into(),
                message: format!(
                    "scenario '{}' is written for the 3-D plant: run it on hopper_env/PneumaticHopper3D-v1",
                    scenario.name
                ),
            });
        }
        let cfg = scenario.sim_config()?;
        let sim = Simulator::new(
            cfg.clone(),
            scenario.initial.y0,
            scenario.initial.xdot0,
            NOMINAL_STANCE_TIME,
        );
        let state = EpisodeState {
            rng: ChaCha8Rng::seed_from_u64(0),
            origin: Origin::default(),
            targets: scenario.targets(),
            hop: 0,
            status: Status::NotReset,
            obs_true: Observation::default(),
            obs: Observation::default(),
            base_action: 0.0,
        };
        Ok(Self {
            scenario,
            cfg,
            options,
            base,
            sim,
            state,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The simulator configuration with the overrides applied.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// How actions are read.
    pub fn action_mode(&self) -> ActionMode {
        self.options.action_mode
    }
    /// Version, action mode, reward and residual settings.
    pub fn options(&self) -> &EnvOptions {
        &self.options
    }
    /// Name of the residual mode's base policy (None in the other modes).
    pub fn residual_base(&self) -> Option<&str> {
        self.base.as_deref().map(|b| b.name())
    }
    /// The base policy's setting at the current apex, m (0 unless the residual mode and
    /// a running episode).
    pub fn base_action(&self) -> f64 {
        self.state.base_action
    }
    /// Where the episode stands.
    pub fn status(&self) -> &Status {
        &self.state.status
    }
    /// Index of the coming hop.
    pub fn hop_index(&self) -> u32 {
        self.state.hop
    }
    /// Hops of the episode.
    pub fn max_hops(&self) -> u32 {
        self.state.targets.len() as u32
    }
    /// Targets (apex height, speed) of every hop of the episode.
    pub fn targets(&self) -> &[(f64, f64)] {
        &self.state.targets
    }
    /// The observation as returned (with noise).
    pub fn observation(&self) -> Observation {
        self.state.obs
    }
    /// The noise-free observation (what a perfect sensor would give).
    pub fn true_observation(&self) -> Observation {
        self.state.obs_true
    }
    /// The simulator (its state is the environment's).
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// Action bounds in the current action mode.
    pub fn action_bounds(&self) -> (f64, f64) {
        match self.options.action_mode {
            ActionMode::Metres => (self.scenario.action_low, self.scenario.action_high),
            ActionMode::Normalized | ActionMode::Residual => (-1.0, 1.0),
        }
    }

    /// Starts an episode; `seed` re-seeds the RNG, `None` continues its stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Observation {
        if let Some(seed) = seed {
            self.state.rng = ChaCha8Rng::seed_from_u64(seed);
            self.state.origin.seed = seed;
        }
        self.state.origin.reset_at = self.state.rng.get_word_pos();
        let ini = &self.scenario.initial;
        let (y0, targets, _) = draw_episode(&self.scenario, &self.cfg.plant, &mut self.state.rng);
        self.sim = Simulator::new(self.cfg.clone(), y0, ini.xdot0, NOMINAL_STANCE_TIME);
        self.sim.st.inputs.xdot_d = targets[0].1;
        self.state.obs_true = drop_observation(&self.cfg.plant, y0, ini.xdot0, targets[0]);
        self.state.targets = targets;
        self.state.hop = 0;
        self.state.status = Status::Running;
        self.state.obs = self.sense();
        self.update_base();
        self.state.obs
    }

    /// The base policy's setting for the observation just made.
    fn update_base(&mut self) {
        self.state.base_action = match (&mut self.base, &self.state.status) {
            (Some(b), Status::Running) => b.setting(&self.state.obs.as_agent_sees()),
            _ => 0.0,
        };
    }

    /// Sensor noise on the true observation (targets are exact).
    fn sense(&mut self) -> Observation {
        let mut a = self.state.obs_true.to_array();
        add_sensor_noise(
            &self.scenario.noise,
            &mut self.state.rng,
            &mut a,
            &OBS_FIELDS,
        );
        Observation::from_array(a)
    }

    /// Maps an action to the leg setting at the current apex, clipped to the bounds,
    /// and whether anything was clipped (see docs/environment.md, Action).
    pub fn action_to_setting(&self, action: f64) -> Result<(f64, bool), HopperError> {
        let o = &self.options;
        map_action(
            o.action_mode,
            o.version,
            action,
            self.setting_bounds(),
            self.state.base_action,
            o.residual_scale,
        )
    }

    /// Applies `action` at the current apex and simulates one hop to the next.
    pub fn step(&mut self, action: f64) -> Result<StepResult, HopperError> {
        self.step_observed(action, &mut ())
    }

    /// `step` that reports every accepted integrator step to `observer` (for drawing).
    pub fn step_observed<O: StepObserver>(
        &mut self,
        action: f64,
        observer: &mut O,
    ) -> Result<StepResult, HopperError> {
        self.check_running()?;
        let (setting, clipped) = self.action_to_setting(action)?;
        let k = self.state.hop as usize;
        let (y_d, xdot_d) = self.state.targets[k];
        let applied = actuate(&self.scenario, &mut self.state.rng, setting);
        self.sim.st.inputs.xdot_d = xdot_d;
        let mut rec = HopRecord::default();
        let outcome = self.sim.hop(applied, &mut rec, observer);
        let n_hops = self.max_hops();
        let (fall_penalty, lost_hop_cost) =
            (self.scenario.fall_penalty, self.options.lost_hop_cost);
        self.state.hop += 1;
        let mut info = StepInfo {
            target_height: y_d,
            target_speed: xdot_d,
            action_raw: action,
            action_applied: applied,
            action_clipped: clipped,
            setting,
            base_action: self.state.base_action,
            ..StepInfo::from_record(k, self.sim.st.t, &rec)
        };
        let r = match outcome {
            Ok(()) => {
                let next = self.state.targets.get(k + 1).copied();
                self.state.obs_true = Observation::at_apex(&rec, next.unwrap_or((y_d, xdot_d)));
                let err = rec.apex.y - y_d;
                info.apex_height = rec.apex.y;
                info.error = err;
                info.speed = rec.apex.xdot;
                info.t_ascent = rec.t_ascent;
                reward(Some(err), k as u32, n_hops, fall_penalty, lost_hop_cost)
            }
            Err(fail) => {
                self.observe_failure();
                info.apex_height = f64::NAN;
                info.error = f64::NAN;
                info.speed = self.sim.st.s[XD];
                info.failure = Some(fail.reason.as_str().to_string());
                info.failure_detail = Some(fail.detail);
                self.state.status = Status::Terminated(fail.reason.as_str().to_string());
                reward(None, k as u32, n_hops, fall_penalty, lost_hop_cost)
            }
        };
        info.reward_tracking = r.tracking;
        info.reward_fall = r.fall;
        info.reward_lost_hops = r.lost_hops;
        let terminated = matches!(self.state.status, Status::Terminated(_));
        let truncated = !terminated && self.state.hop as usize >= self.state.targets.len();
        if truncated {
            self.state.status = Status::Truncated;
        }
        self.state.obs = self.sense();
        self.update_base();
        Ok(StepResult {
            obs: self.state.obs,
            reward: r.total,
            terminated,
            truncated,
            info,
        })
    }

    /// An error unless the episode is running.
    fn check_running(&self) -> Result<(), HopperError> {
        check_running(&self.state.status)
    }

    /// The observation at a failure is the state where it happened (the previous
    /// hop's touch-down and lift-off entries stay).
    fn observe_failure(&mut self) {
        let s = &self.sim.st.s;
        let o = &mut self.state.obs_true;
        o.y_max = s[Y];
        o.xdot = s[XD];
        o.phi = s[PHI];
        o.phidot = s[PHID];
        o.theta = self.sim.theta();
    }

    /// Apex height that the leg setting `setting_m` (metres, unclipped) would reach on
    /// a copy of the simulator, without noise and without touching this environment;
    /// `None` when the hop would fail or the episode is not running. For search and
    /// MPC controllers (the oracle baseline).
    pub fn preview_apex(&self, setting_m: f64) -> Option<f64> {
        self.planner().ok()?.apex(setting_m)
    }

    /// A noise-free preview of the coming hops from the current apex (the simulator,
    /// the targets and the hop index, borrowed): for search controllers over several
    /// hops (docs/baselines.md, oracle_lookahead). An error unless the episode is
    /// running.
    pub fn planner(&self) -> Result<Planner<'_>, HopperError> {
        self.check_running()?;
        Ok(Planner::new(
            &self.sim,
            &self.state.targets,
            self.state.hop as usize,
            self.setting_bounds(),
        ))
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
        let ep = self.state.clone();
        EnvState {
            scenario_hash: self.scenario.hash(),
            sim: self.sim.st.clone(),
            rng: ep.rng,
            origin: ep.origin,
            targets: ep.targets,
            hop: ep.hop,
            status: ep.status,
            obs_true: ep.obs_true,
            obs: ep.obs,
        }
    }

    /// Continues from a snapshot taken from an environment of the same scenario, in
    /// any phase (see docs/environment.md, Snapshots); a bad snapshot changes nothing.
    pub fn restore(&mut self, state: &EnvState) -> Result<(), HopperError> {
        state.validate(&self.scenario, &self.cfg)?;
        let state = state.clone();
        self.sim.st = state.sim;
        self.state = EpisodeState {
            rng: state.rng,
            origin: state.origin,
            targets: state.targets,
            hop: state.hop,
            status: state.status,
            obs_true: state.obs_true,
            obs: state.obs,
            base_action: 0.0,
        };
        self.update_base();
        Ok(())
    }

    /// Serialised scenario, options, base policy name and snapshot (for pickling).
    pub fn to_json(&self) -> String {
        serde_json::to_string(&EnvJson {
            scenario: self.scenario.clone(),
            options: self.options,
            residual_base: self.residual_base().map(str::to_string),
            state: self.snapshot(),
        })
        .expect("environment serialises")
    }

    /// An environment from [`HopperEnv::to_json`] (not the residual mode, whose base
    /// the core cannot build: see [`HopperEnv::from_json_with`]).
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        Self::from_json_with(text, &no_base)
    }

    /// An environment from [`HopperEnv::to_json`], its base policy built by `make_base`.
    pub fn from_json_with(text: &str, make_base: BaseFactory<'_>) -> Result<Self, HopperError> {
        let v: EnvJson = from_str_named(text).map_err(HopperError::BadSnapshot)?;
        let base = v.residual_base.as_deref().map(make_base).transpose()?;
        let mut env = Self::with_options(v.scenario, v.options, base)?;
        env.restore(&v.state)?;
        Ok(env)
    }

    /// A snapshot as JSON.
    pub fn state_to_json(state: &EnvState) -> String {
        serde_json::to_string(state).expect("state serialises")
    }

    /// A snapshot from [`HopperEnv::state_to_json`].
    pub fn state_from_json(text: &str) -> Result<EnvState, HopperError> {
        from_str_named(text).map_err(HopperError::BadSnapshot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A base that holds a constant setting (the core cannot build the baselines).
    #[derive(Clone)]
    struct Constant(f64);
    impl BasePolicy for Constant {
        fn name(&self) -> &str {
            "constant"
        }
        fn setting(&mut self, _obs: &Observation) -> f64 {
            self.0
        }
        fn clone_box(&self) -> Box<dyn BasePolicy> {
            Box::new(self.clone())
        }
    }

    fn env(options: EnvOptions, base: Option<f64>) -> HopperEnv {
        let b = base.map(|s| Box::new(Constant(s)) as Box<dyn BasePolicy>);
        HopperEnv::with_options(Scenario::builtin("vertical_short").unwrap(), options, b).unwrap()
    }

    #[test]
    fn residual_zero_is_the_base_and_survives_a_round_trip() {
        let mut opts = EnvOptions::new(EnvVersion::V1, ActionMode::Residual);
        opts.residual_scale = 0.005;
        let mut res = env(opts, Some(0.27));
        let mut met = env(EnvOptions::new(EnvVersion::V1, ActionMode::Metres), None);
        res.reset(Some(3));
        met.reset(Some(3));
        assert_eq!(res.base_action(), 0.27);
        for _ in 0..4 {
            let a = res.step(0.0).unwrap();
            let b = met.step(0.27).unwrap();
            assert_eq!(a.obs, b.obs);
            assert_eq!(a.reward.to_bits(), b.reward.to_bits());
            assert_eq!((a.info.base_action, a.info.setting), (0.27, 0.27));
        }
        let r = res.step(-1.0).unwrap();
        assert_eq!(r.info.setting, 0.265);
        let factory = |name: &str| -> Result<Box<dyn BasePolicy>, HopperError> {
            assert_eq!(name, "constant");
            Ok(Box::new(Constant(0.27)))
        };
        let mut copy = HopperEnv::from_json_with(&res.to_json(), &factory).unwrap();
        assert_eq!(copy.to_json(), res.to_json());
        assert_eq!(copy.step(0.5).unwrap(), res.step(0.5).unwrap());
        assert!(HopperEnv::from_json(&res.to_json()).is_err());
        let no_base = HopperEnv::with_options(Scenario::builtin("vertical").unwrap(), opts, None);
        assert!(no_base.err().unwrap().to_string().contains("residual_base"));
    }

    #[test]
    fn a_v1_failure_costs_the_penalty_and_every_hop_not_flown() {
        let mut e = env(EnvOptions::new(EnvVersion::V1, ActionMode::Metres), None);
        e.reset(Some(0));
        let r = loop {
            let r = e.step(0.15).unwrap();
            if r.terminated || r.truncated {
                break r;
            }
            assert!(r.reward >= -0.1, "a hop's cost is capped at lost_hop_cost");
        };
        assert!(r.terminated, "0.15 m ends in a failure");
        // vertical_short has 20 hops: hop k fails and 20 - k are lost at 0.1 m.
        let lost = 20.0 - r.info.hop;
        assert_eq!(r.info.reward_fall, -1.0);
        assert!((r.info.reward_lost_hops + 0.1 * lost).abs() < 1e-12);
        assert_eq!(r.reward, r.info.reward_fall + r.info.reward_lost_hops);
    }
}
