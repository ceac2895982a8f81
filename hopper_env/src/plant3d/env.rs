//! The per-hop environment on the 3-D plant (docs/environment3d.md): the planar
//! environment's episode, actions and reward, with a commanded velocity vector per hop
//! (speed and heading), lateral pushes, and the observation of [`Observation3d`].

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::dynamics::{get3, put3, State3d, FOOT_VEL, QUAT, STATE3D_NAMES, VEL};
use super::observation::{extra, Frame, Observation3d, OBS3D_FIELDS};
use super::params::Sim3dConfig;
use super::sim::{HopRecord3d, SimState3d, Simulator3d, StepObserver3d};
use crate::action::{map_action, no_base, ActionMode, BaseFactory, BasePolicy};
use crate::env::{
    actuate, add_sensor_noise, check_running, draw_episode, drop_observation, gaussian, uniform,
    StepInfo,
};
use crate::error::HopperError;
use crate::options::EnvOptions;
use crate::reward::reward;
use crate::scenario::Scenario;
use crate::sim::NOMINAL_STANCE_TIME;
use crate::snapshot::{check_targets, Origin, Status};
use crate::strict_json::from_str_named;

/// The target of one hop: apex height (m), commanded speed (m/s) and heading (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target3d {
    /// Target apex height, m.
    pub y_d: f64,
    /// Commanded speed along the heading, m/s.
    pub v_d: f64,
    /// Heading of the commanded velocity, rad (docs/model3d.md, Frames).
    pub heading: f64,
}

/// What one hop of the 3-D environment returns.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult3d {
    /// Observation at the new apex (with sensor noise).
    pub obs: Observation3d,
    /// Reward of the hop.
    pub reward: f64,
    /// The episode ended by a failure.
    pub terminated: bool,
    /// The episode reached its hop limit.
    pub truncated: bool,
    /// The planar info entries, read in the hop's commanded frame.
    pub info: StepInfo,
    /// Lateral speed at the apex (at the failure after one), m/s.
    pub lateral_speed: f64,
    /// Velocity change of the push at this apex along e_l, m/s (0 without one).
    pub push: f64,
}

/// The whole mutable state of a 3-D environment (its snapshot).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvState3d {
    /// [`Scenario::hash`] of the scenario it belongs to.
    pub scenario_hash: String,
    /// The simulator's state.
    pub sim: SimState3d,
    /// Noise, random-target and push stream.
    #[serde(with = "crate::snapshot::rng_serde")]
    pub rng: ChaCha8Rng,
    /// Where the episode's draws began: the targets must be what it and the scenario
    /// give.
    pub origin: Origin,
    /// Targets of every hop.
    pub targets: Vec<Target3d>,
    /// Index of the coming hop.
    pub hop: u32,
    /// Where the episode stands.
    pub status: Status,
    /// Noise-free observation at the current apex.
    pub obs_true: Observation3d,
    /// Observation as returned.
    pub obs: Observation3d,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Env3dJson {
    scenario: Scenario,
    options: EnvOptions,
    residual_base: Option<String>,
    state: EnvState3d,
}

/// The per-hop environment on the 3-D plant.
#[derive(Clone)]
pub struct HopperEnv3d {
    scenario: Scenario,
    cfg: Sim3dConfig,
    options: EnvOptions,
    base: Option<Box<dyn BasePolicy>>,
    sim: Simulator3d,
    st: EnvState3d,
    base_action: f64,
}

/// The targets of every hop from the (height, speed) pairs and the headings (rad).
fn targets3d(pairs: Vec<(f64, f64)>, headings: Vec<f64>) -> Vec<Target3d> {
    pairs
        .into_iter()
        .zip(headings)
        .map(|((y_d, v_d), heading)| Target3d { y_d, v_d, heading })
        .collect()
}

impl HopperEnv3d {
    /// An environment for `scenario` (planar or 3-D) with `options`; the residual mode
    /// needs its `base` policy (a planar controller, given the planar entries).
    pub fn new(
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
        let cfg = scenario.sim3d_config()?;
        let targets = targets3d(scenario.targets(), scenario.headings());
        let t0 = targets[0];
        let sim = Simulator3d::new(
            cfg.clone(),
            scenario.initial.y0,
            Frame::of(t0.heading).e_f * scenario.initial.xdot0,
            t0.heading,
            NOMINAL_STANCE_TIME,
        );
        let st = EnvState3d {
            scenario_hash: scenario.hash(),
            sim: sim.st.clone(),
            rng: ChaCha8Rng::seed_from_u64(0),
            origin: Origin::default(),
            targets,
            hop: 0,
            status: Status::NotReset,
            obs_true: Observation3d::default(),
            obs: Observation3d::default(),
        };
        Ok(Self {
            scenario,
            cfg,
            options,
            base,
            sim,
            st,
            base_action: 0.0,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The 3-D simulator configuration with the overrides applied.
    pub fn config(&self) -> &Sim3dConfig {
        &self.cfg
    }
    /// Version, action mode, reward and residual settings.
    pub fn options(&self) -> &EnvOptions {
        &self.options
    }
    /// Name of the residual mode's base policy (None in the other modes).
    pub fn residual_base(&self) -> Option<&str> {
        self.base.as_deref().map(|b| b.name())
    }
    /// The base policy's setting at the current apex, m (0 unless residual and running).
    pub fn base_action(&self) -> f64 {
        self.base_action
    }
    /// Where the episode stands.
    pub fn status(&self) -> &Status {
        &self.st.status
    }
    /// Index of the coming hop.
    pub fn hop_index(&self) -> u32 {
        self.st.hop
    }
    /// Hops of the episode.
    pub fn max_hops(&self) -> u32 {
        self.st.targets.len() as u32
    }
    /// Targets of every hop of the episode.
    pub fn targets(&self) -> &[Target3d] {
        &self.st.targets
    }
    /// The observation as returned (with noise).
    pub fn observation(&self) -> Observation3d {
        self.st.obs
    }
    /// The noise-free observation.
    pub fn true_observation(&self) -> Observation3d {
        self.st.obs_true
    }
    /// The simulator (its state is the environment's).
    pub fn simulator(&self) -> &Simulator3d {
        &self.sim
    }
    /// Action bounds in metres, whatever the action mode.
    pub fn setting_bounds(&self) -> (f64, f64) {
        (self.scenario.action_low, self.scenario.action_high)
    }
    /// Action bounds in the current action mode.
    pub fn action_bounds(&self) -> (f64, f64) {
        match self.options.action_mode {
            ActionMode::Metres => self.setting_bounds(),
            ActionMode::Normalized | ActionMode::Residual => (-1.0, 1.0),
        }
    }

    /// Starts an episode; `seed` re-seeds the RNG, `None` continues its stream. The
    /// draws are the planar environment's (drop jitter, random levels), then the 3-D
    /// random speeds and headings per level.
    pub fn reset(&mut self, seed: Option<u64>) -> Observation3d {
        if let Some(seed) = seed {
            self.st.rng = ChaCha8Rng::seed_from_u64(seed);
            self.st.origin.seed = seed;
        }
        self.st.origin.reset_at = self.st.rng.get_word_pos();
        let (y0, pairs, headings) = draw_episode(&self.scenario, &self.cfg.plant, &mut self.st.rng);
        self.st.targets = targets3d(pairs, headings);
        let t0 = self.st.targets[0];
        let frame = Frame::of(t0.heading);
        let xdot0 = self.scenario.initial.xdot0;
        self.sim = Simulator3d::new(
            self.cfg.clone(),
            y0,
            frame.e_f * xdot0,
            t0.heading,
            NOMINAL_STANCE_TIME,
        );
        self.sim.st.inputs.v_d = t0.v_d;
        let planar = drop_observation(&self.cfg.plant, y0, xdot0, (t0.y_d, t0.v_d));
        self.st.obs_true = Observation3d {
            planar,
            extra: extra([0.0; 5], t0.v_d, t0.heading),
        };
        self.st.hop = 0;
        self.st.status = Status::Running;
        self.finish_observation();
        self.st.obs
    }

    /// Noise on the true observation, then the base policy's setting for it.
    fn finish_observation(&mut self) {
        let mut a = self.st.obs_true.to_array();
        add_sensor_noise(
            &self.scenario.noise,
            &mut self.st.rng,
            &mut a,
            &OBS3D_FIELDS,
        );
        self.st.obs = Observation3d::from_array(a);
        self.base_action = match (&mut self.base, &self.st.status) {
            (Some(b), Status::Running) => b.setting(&self.st.obs.planar_as_agent_sees()),
            _ => 0.0,
        };
    }

    /// Maps an action to the leg setting at the current apex (the planar map).
    pub fn action_to_setting(&self, action: f64) -> Result<(f64, bool), HopperError> {
        let o = &self.options;
        map_action(
            o.action_mode,
            o.version,
            action,
            self.setting_bounds(),
            self.base_action,
            o.residual_scale,
        )
    }

    /// Applies `action` at the current apex and simulates one hop to the next.
    pub fn step(&mut self, action: f64) -> Result<StepResult3d, HopperError> {
        self.step_observed(action, &mut ())
    }

    /// `step` that reports every accepted integrator step to `observer`.
    pub fn step_observed<O: StepObserver3d>(
        &mut self,
        action: f64,
        observer: &mut O,
    ) -> Result<StepResult3d, HopperError> {
        check_running(&self.st.status)?;
        let (setting, clipped) = self.action_to_setting(action)?;
        let k = self.st.hop as usize;
        let target = self.st.targets[k];
        let applied = actuate(&self.scenario, &mut self.st.rng, setting);
        self.sim.st.inputs.v_d = target.v_d;
        self.sim.st.inputs.heading = target.heading;
        let frame = Frame::of(target.heading);
        let mut rec = HopRecord3d::default();
        let outcome = self.sim.hop(applied, &mut rec, observer);
        let planar_rec = frame.record(&self.cfg, &rec);
        let n_hops = self.max_hops();
        let (fall_penalty, lost) = (self.scenario.fall_penalty, self.options.lost_hop_cost);
        self.st.hop += 1;
        let mut info = StepInfo {
            target_height: target.y_d,
            target_speed: target.v_d,
            action_raw: action,
            action_applied: applied,
            action_clipped: clipped,
            setting,
            base_action: self.base_action,
            ..StepInfo::from_record(k, self.sim.st.t, &planar_rec)
        };
        let mut push = 0.0;
        let r = match outcome {
            Ok(apex) => {
                push = self.push(k + 1, &frame);
                let next = self.st.targets.get(k + 1).copied().unwrap_or(target);
                let mut planar_rec = planar_rec;
                planar_rec.apex = frame.transition(&self.cfg, self.sim.st.t, &self.sim.st.s);
                self.st.obs_true = Observation3d {
                    planar: crate::observation::Observation::at_apex(
                        &planar_rec,
                        (next.y_d, next.v_d),
                    ),
                    extra: extra(frame.lateral(&self.sim.st.s), next.v_d, next.heading),
                };
                let err = apex.height - target.y_d;
                info.apex_height = apex.height;
                info.error = err;
                info.speed = apex.velocity.dot(&frame.e_f);
                info.t_ascent = rec.t_ascent;
                reward(Some(err), k as u32, n_hops, fall_penalty, lost)
            }
            Err(fail) => {
                self.observe_failure(&frame, target);
                info.apex_height = f64::NAN;
                info.error = f64::NAN;
                info.speed = get3(&self.sim.st.s, VEL).dot(&frame.e_f);
                info.failure = Some(fail.reason.as_str().to_string());
                info.failure_detail = Some(fail.detail);
                self.st.status = Status::Terminated(fail.reason.as_str().to_string());
                reward(None, k as u32, n_hops, fall_penalty, lost)
            }
        };
        info.reward_tracking = r.tracking;
        info.reward_fall = r.fall;
        info.reward_lost_hops = r.lost_hops;
        let terminated = matches!(self.st.status, Status::Terminated(_));
        let truncated = !terminated && self.st.hop as usize >= self.st.targets.len();
        if truncated {
            self.st.status = Status::Truncated;
        }
        self.finish_observation();
        Ok(StepResult3d {
            obs: self.st.obs,
            reward: r.total,
            terminated,
            truncated,
            info,
            lateral_speed: get3(&self.sim.st.s, VEL).dot(&frame.e_l),
            push,
        })
    }

    /// The push at apex `k` (docs/environment3d.md, Pushes): one uniform draw at every
    /// apex from `skip_hops` on, and a normal one when it pushes; the body and the
    /// foot get the same velocity change along e_l. Returns the change, m/s.
    fn push(&mut self, k: usize, frame: &Frame) -> f64 {
        let Some(p) = &self.scenario.pushes else {
            return 0.0;
        };
        if k < self.scenario.skip_hops as usize || k >= self.st.targets.len() {
            return 0.0;
        }
        if uniform(&mut self.st.rng) >= p.probability {
            return 0.0;
        }
        let dv = p.speed_sd * gaussian(&mut self.st.rng);
        let s = &mut self.sim.st.s;
        for i in [VEL, FOOT_VEL] {
            let v = get3(s, i) + frame.e_l * dv;
            put3(s, i, &v);
        }
        dv
    }

    /// The observation at a failure: the state where it happened, in the hop's frame
    /// (the previous hop's touch-down and lift-off entries stay).
    fn observe_failure(&mut self, frame: &Frame, target: Target3d) {
        let s = &self.sim.st.s;
        let tr = frame.transition(&self.cfg, self.sim.st.t, s);
        let o = &mut self.st.obs_true.planar;
        o.y_max = tr.y;
        o.xdot = tr.xdot;
        o.phi = tr.phi;
        o.phidot = tr.phidot;
        o.theta = tr.theta;
        self.st.obs_true.extra = extra(frame.lateral(s), target.v_d, target.heading);
    }

    /// Target of the coming hop (None once the episode is over).
    pub fn next_target(&self) -> Option<Target3d> {
        self.st.targets.get(self.st.hop as usize).copied()
    }

    /// Apex height that the setting `setting_m` (m, unclipped) would reach on a copy of
    /// the simulator, without noise and without touching this environment; `None` when
    /// the hop would fail or the episode is not running (the planar
    /// `HopperEnv::preview_apex`, for the oracle). Pushes come after the apex, so the
    /// preview is exact.
    pub fn preview_apex(&self, setting_m: f64) -> Option<f64> {
        check_running(&self.st.status).ok()?;
        let t = self.next_target()?;
        let mut sim = self.sim.clone();
        sim.st.inputs.v_d = t.v_d;
        sim.st.inputs.heading = t.heading;
        let mut rec = HopRecord3d::default();
        sim.hop(setting_m, &mut rec, &mut ()).ok().map(|a| a.height)
    }

    /// The whole mutable state.
    pub fn snapshot(&self) -> EnvState3d {
        EnvState3d {
            sim: self.sim.st.clone(),
            ..self.st.clone()
        }
    }

    /// Continues from a snapshot of an environment of the same scenario; a bad
    /// snapshot changes nothing.
    pub fn restore(&mut self, state: &EnvState3d) -> Result<(), HopperError> {
        self.validate_state(state)?;
        self.sim.st = state.sim.clone();
        self.st = state.clone();
        // The noise was drawn when the observation was made: only the base is redone.
        self.base_action = match (&mut self.base, &self.st.status) {
            (Some(b), Status::Running) => b.setting(&self.st.obs.planar_as_agent_sees()),
            _ => 0.0,
        };
        Ok(())
    }

    fn validate_state(&self, state: &EnvState3d) -> Result<(), HopperError> {
        let bad = |m: String| Err(HopperError::BadSnapshot(m));
        let hash = self.scenario.hash();
        if state.scenario_hash != hash {
            return bad(format!(
                "snapshot of scenario hash {}, but this environment's scenario '{}' has hash {hash}",
                state.scenario_hash, self.scenario.name
            ));
        }
        let n = self.scenario.hops() as usize;
        if state.targets.len() != n {
            return bad(format!(
                "snapshot has {} targets, scenario '{}' has {n} hops",
                state.targets.len(),
                self.scenario.name
            ));
        }
        let floor = self.cfg.plant.l_max + self.cfg.plant.d_hip;
        for (i, t) in state.targets.iter().enumerate() {
            let checks = [
                ("y_d", t.y_d, floor, 5.0),
                ("v_d", t.v_d, -5.0, 5.0),
                ("heading", t.heading, -70.0, 70.0),
            ];
            for (name, v, lo, hi) in checks {
                if !(lo..=hi).contains(&v) {
                    return bad(format!(
                        "targets[{i}].{name} = {v} is out of range; allowed [{lo}, {hi}]"
                    ));
                }
            }
        }
        crate::snapshot::validate_counters(&state.status, state.hop, n as u32)?;
        let (pairs, headings) =
            state
                .origin
                .derive(&self.scenario, &self.cfg.plant, &state.rng, &state.status)?;
        check_targets(
            &self.scenario,
            state.origin.seed,
            ["y_d", "v_d", "heading"],
            state.targets.iter().map(|t| [t.y_d, t.v_d, t.heading]),
            targets3d(pairs, headings)
                .iter()
                .map(|t| [t.y_d, t.v_d, t.heading]),
        )?;
        validate_sim_state(&self.cfg, &state.sim)?;
        for (name, o) in [("obs_true", &state.obs_true), ("obs", &state.obs)] {
            for (v, f) in o.to_array().iter().zip(&OBS3D_FIELDS) {
                if !v.is_finite() {
                    return bad(format!("{name}.{} must be finite, got {v}", f.name));
                }
            }
        }
        Ok(())
    }

    /// Serialised scenario, options, base policy name and snapshot (for pickling).
    pub fn to_json(&self) -> String {
        serde_json::to_string(&Env3dJson {
            scenario: self.scenario.clone(),
            options: self.options,
            residual_base: self.residual_base().map(str::to_string),
            state: self.snapshot(),
        })
        .expect("environment serialises")
    }

    /// An environment from [`HopperEnv3d::to_json`] (not the residual mode: see
    /// [`HopperEnv3d::from_json_with`]).
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        Self::from_json_with(text, &no_base)
    }

    /// An environment from [`HopperEnv3d::to_json`], its base policy built by
    /// `make_base`.
    pub fn from_json_with(text: &str, make_base: BaseFactory<'_>) -> Result<Self, HopperError> {
        let v: Env3dJson = from_str_named(text).map_err(HopperError::BadSnapshot)?;
        let base = v.residual_base.as_deref().map(make_base).transpose()?;
        let mut env = Self::new(v.scenario, v.options, base)?;
        env.restore(&v.state)?;
        Ok(env)
    }

    /// A snapshot as JSON.
    pub fn state_to_json(state: &EnvState3d) -> String {
        serde_json::to_string(state).expect("state serialises")
    }

    /// A snapshot from [`HopperEnv3d::state_to_json`].
    pub fn state_from_json(text: &str) -> Result<EnvState3d, HopperError> {
        from_str_named(text).map_err(HopperError::BadSnapshot)
    }
}

/// The simulator part of a snapshot: finite, time in range, the quaternion of unit
/// norm, the integrator's method and tolerances the configuration's.
fn validate_sim_state(cfg: &Sim3dConfig, sim: &SimState3d) -> Result<(), HopperError> {
    let bad = |m: String| Err(HopperError::BadSnapshot(m));
    if !(0.0..=crate::snapshot::MAX_SNAPSHOT_TIME).contains(&sim.t) {
        return bad(format!(
            "sim.t = {} is out of range; allowed [0, {}]",
            sim.t,
            crate::snapshot::MAX_SNAPSHOT_TIME
        ));
    }
    for (v, name) in sim.s.iter().zip(STATE3D_NAMES) {
        if !v.is_finite() {
            return bad(format!("sim.s.{name} must be finite, got {v}"));
        }
    }
    let q: State3d = sim.s;
    let norm = q.fixed_rows::<4>(QUAT).norm();
    if (norm - 1.0).abs() > 1e-9 {
        return bad(format!(
            "sim.s quaternion norm = {norm}; allowed 1 within 1e-9"
        ));
    }
    let i = &sim.inputs;
    for (name, v) in [
        ("sim.inputs.l_set", i.l_set),
        ("sim.inputs.v_d", i.v_d),
        ("sim.inputs.heading", i.heading),
        ("sim.inputs.t_stance_prev", i.t_stance_prev),
        ("sim.inputs.err_sum[0]", i.err_sum[0]),
        ("sim.inputs.err_sum[1]", i.err_sum[1]),
    ] {
        if !v.is_finite() {
            return bad(format!("{name} must be finite, got {v}"));
        }
    }
    if sim.integrator.method() != cfg.integrator.method
        || sim.integrator.options()
            != cfg
                .integrator
                .stepper_options(&super::dynamics::FAST_COMPONENTS_3D)
    {
        return bad("sim.integrator: method or tolerances differ from the scenario's".into());
    }
    let h = sim.integrator.proposed_step();
    if !(h.is_finite() && h > 0.0) {
        return bad(format!(
            "sim.integrator.h = {h} must be positive and finite"
        ));
    }
    Ok(())
}
